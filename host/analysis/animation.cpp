#include "host/analysis/animation.h"

#include <algorithm>
#include <cctype>

#include "host/io/gif_writer.h"
#include "host/analysis/mp4_writer.h"
#include "host/core/error.h"

namespace closeup {

namespace {

std::string extension(const std::string& path) {
  const size_t dot = path.rfind('.');
  const size_t slash = path.find_last_of("/\\");
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string e = path.substr(dot + 1);
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return e;
}

}  // namespace

void check_animation_path(const std::string& path) {
  const std::string e = extension(path);
  if (e == "gif") return;
  if (e == "mp4") {
    check_h264_encoder(path);
    return;
  }
  throw Error(path + ": a cine is written as .mp4 (H.264) or .gif, not " + (e.empty() ? "a file without extension" : "." + e));
}

void write_animation(const std::string& path, int width, int height, const std::vector<std::vector<uint8_t>>& frames,
                     int fps) {
  if (frames.empty() || width <= 0 || height <= 0) throw Error(path + ": no frames to write");
  if (!(fps >= 1 && fps <= 100)) throw Error(path + ": frames per second must be in 1..100");
  for (const std::vector<uint8_t>& f : frames)
    if (f.size() != size_t(width) * size_t(height) * 4) throw Error(path + ": a frame is not " + std::to_string(width) + "x" + std::to_string(height));
  check_animation_path(path);
  if (extension(path) == "mp4") write_mp4(path, width, height, frames, fps);
  else write_gif(path, width, height, frames, fps);
}

}  // namespace closeup
