// An MP4 of RGBA8 frames, H.264 (yuv420p, constant quality) through FFmpeg's
// libavcodec/libavformat/libswscale as Debian builds them (its libavcodec
// links libx264; another H.264 encoder it offers is used when libx264 is
// not there, and without any the cine names the problem and asks for .gif).
// The index (moov) is written first so that presentation software starts
// playing at once. H.264 in 4:2:0 needs even sizes: an odd last column or
// row is left out. Written to a temporary and renamed; libav's own log is
// silenced, its errors become one Error line.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace closeup {

// Throws Error naming `path` when this libavcodec has no H.264 encoder.
void check_h264_encoder(const std::string& path);

void write_mp4(const std::string& path, int width, int height, const std::vector<std::vector<uint8_t>>& frames_rgba,
               int fps);

}  // namespace closeup
