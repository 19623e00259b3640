// Image export through OpenImageIO. Every writer writes a temporary file in
// the destination folder and renames it, so no file is ever half-written.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace closeup {

// 8-bit RGBA (rows top to bottom). The format follows the extension (.png,
// .tif, .jpg (RGB), ...). Throws Error naming the file.
void write_rgba8(const std::string& path, int width, int height, const uint8_t* rgba);

// Float image with `channels` channels per pixel (rows top to bottom),
// usually OpenEXR. NaN stays NaN.
void write_float_image(const std::string& path, int width, int height, int channels, const float* data);

// Reads any float image back (tests, tools): fills width/height/channels.
std::vector<float> read_float_image(const std::string& path, int& width, int& height, int& channels);

// Creates the folder (and parents) if missing; throws Error if impossible.
void ensure_directory(const std::string& dir);

}  // namespace closeup
