// An animated GIF of RGBA8 frames through giflib: every frame whole (no
// deltas, disposal "none" over an opaque frame, so nothing of an earlier
// frame shows through), one global palette of 256 colours shared by all
// frames (median cut over pixels sampled from every frame, so a colour
// keeps its index from frame to frame and nothing flickers), looping
// forever. Written to a temporary and renamed.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace closeup {

void write_gif(const std::string& path, int width, int height, const std::vector<std::vector<uint8_t>>& frames_rgba,
               int fps);

// The shared palette: at most 256 RGB colours by median cut of the sampled
// pixels (exposed for tests).
std::vector<std::array<uint8_t, 3>> median_cut_palette(const std::vector<std::vector<uint8_t>>& frames_rgba,
                                                       size_t max_samples = size_t(1) << 20);

}  // namespace closeup
