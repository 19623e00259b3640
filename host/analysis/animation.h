// An animated GIF of RGBA8 frames through OpenImageIO (the cine's output),
// written to a temporary and renamed; looping forever.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace closeup {

// Throws Error unless `path` names a file type OpenImageIO writes as an
// animation (checked before any frame is rendered).
void check_animation_path(const std::string& path);

void write_animated_gif(const std::string& path, int width, int height,
                        const std::vector<std::vector<uint8_t>>& frames_rgba, int fps);

}  // namespace closeup
