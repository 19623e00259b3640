// An animated GIF of RGBA8 frames through OpenImageIO (the cine's output),
// written to a temporary and renamed; looping forever.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace closeup {

void write_animated_gif(const std::string& path, int width, int height,
                        const std::vector<std::vector<uint8_t>>& frames_rgba, int fps);

}  // namespace closeup
