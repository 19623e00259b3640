// The cine's output file, chosen by its extension: an MP4 (H.264, for
// presentation software; host/analysis/mp4_writer.h) or an animated GIF with
// one shared palette (host/io/gif_writer.h). Full frames either way,
// so nothing of a closeup's earlier position stays behind; written to a
// temporary and renamed.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace closeup {

// Throws Error unless `path` ends in .mp4 or .gif (any case), or when an MP4
// is asked for and this libavcodec has no H.264 encoder: checked before any
// frame is rendered.
void check_animation_path(const std::string& path);

// RGBA8 frames (the alpha is ignored: frames are composited opaque).
void write_animation(const std::string& path, int width, int height, const std::vector<std::vector<uint8_t>>& frames_rgba,
                     int fps);

}  // namespace closeup
