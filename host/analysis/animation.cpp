#include "host/analysis/animation.h"

#include <OpenImageIO/imageio.h>

#include "host/core/error.h"
#include "host/io/file_io.h"

namespace closeup {

void check_animation_path(const std::string& path) {
  auto out = OIIO::ImageOutput::create(path);
  if (!out) throw Error(path + ": no image writer for this file type (" + OIIO::geterror() + ")");
  if (!out->supports("multiimage")) throw Error(path + ": this file type holds one image, not an animation (use .gif)");
}

void write_animated_gif(const std::string& path, int width, int height,
                        const std::vector<std::vector<uint8_t>>& frames, int fps) {
  if (frames.empty() || width <= 0 || height <= 0) throw Error(path + ": no frames to write");
  if (!(fps >= 1 && fps <= 100)) throw Error(path + ": frames per second must be in 1..100");
  AtomicPath tmp(path);  // the temporary keeps the extension OIIO picks the format by
  auto out = OIIO::ImageOutput::create(path);
  if (!out) throw Error(path + ": no image writer for this file type (" + OIIO::geterror() + ")");
  if (!out->supports("multiimage")) throw Error(path + ": this file type holds one image, not an animation");
  // RGB: the frame is composited opaque, and GIF's one-bit alpha would only cost colours.
  OIIO::ImageSpec spec(width, height, 3, OIIO::TypeDesc::UINT8);
  const int rate[2] = {fps, 1};
  spec.attribute("FramesPerSecond", OIIO::TypeRational, rate);
  spec.attribute("oiio:LoopCount", 0);
  std::vector<OIIO::ImageSpec> specs(frames.size(), spec);
  std::vector<uint8_t> rgb(size_t(width) * height * 3);
  for (size_t f = 0; f < frames.size(); ++f) {
    const bool opened = f == 0 ? out->open(tmp.temp(), int(specs.size()), specs.data())
                               : out->open(tmp.temp(), spec, OIIO::ImageOutput::AppendSubimage);
    if (!opened) throw Error(path + ": cannot write: " + out->geterror());
    for (size_t i = 0; i < size_t(width) * height; ++i)
      for (int c = 0; c < 3; ++c) rgb[3 * i + c] = frames[f][4 * i + c];
    if (!out->write_image(OIIO::TypeDesc::UINT8, rgb.data()))
      throw Error(ErrorKind::File, path, "write failed: " + out->geterror());
  }
  if (!out->close()) throw Error(ErrorKind::File, path, "write failed: " + out->geterror());
  tmp.commit();
}

}  // namespace closeup
