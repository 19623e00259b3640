// Frame pixels -> the GL texture the window shows: the one seam between the
// OpenCL frame and OpenGL. Today the RGBA8 frame is read back to the host
// and uploaded through a pixel-buffer object with glTexSubImage2D (PoCL has
// no cl_khr_gl_sharing). Where a device shares with GL, this class is what
// changes: the composite would write an image2d_t created from this texture
// (clCreateFromGLTexture) and upload() would become acquire/release.
#pragma once

#include <cstdint>

namespace closeup::ui {

class FrameTexture {
 public:
  // Needs a current OpenGL 3.3 core context; width, height > 0.
  FrameTexture(int width, int height);
  ~FrameTexture();
  FrameTexture(const FrameTexture&) = delete;
  FrameTexture& operator=(const FrameTexture&) = delete;

  int width() const { return width_; }
  int height() const { return height_; }
  // Uploads width x height RGBA8 pixels, rows top to bottom.
  void upload(const uint8_t* rgba);
  // Draws the texture over the whole viewport, image row 0 at the top.
  void draw() const;

 private:
  int width_, height_;
  unsigned texture_ = 0, pbo_ = 0, vao_ = 0, program_ = 0;
};

}  // namespace closeup::ui
