// Frame pixels -> the GL texture the window shows: the one seam between the
// OpenCL frame and OpenGL. Where the device shares with GL
// (cl_khr_gl_sharing) the composite writes this texture itself: the
// renderer gets an OpenCL image made from texture() (FrameRenderer::
// share_output) and nothing is uploaded. Elsewhere (PoCL) the composite's
// image is read back and upload() copies it through a pixel-buffer object
// into the texture (glTexSubImage2D).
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
  unsigned texture() const { return texture_; }  // the GL_TEXTURE_2D name (GL_RGBA8)
  // Uploads width x height RGBA8 pixels, rows top to bottom.
  void upload(const uint8_t* rgba);
  // Draws the texture over the whole viewport, image row 0 at the top.
  void draw() const;

 private:
  int width_, height_;
  unsigned texture_ = 0, pbo_ = 0, vao_ = 0, program_ = 0;
};

}  // namespace closeup::ui
