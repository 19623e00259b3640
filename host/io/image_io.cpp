#include "host/io/image_io.h"

#include <filesystem>
#include <memory>
#include <system_error>

#include <OpenImageIO/imageio.h>

#include "host/core/error.h"
#include "host/io/file_io.h"

namespace closeup {

namespace fs = std::filesystem;

namespace {

void write_image(const std::string& path, int w, int h, int ch, OIIO::TypeDesc type, const void* data) {
  if (w <= 0 || h <= 0) throw Error(path + ": cannot write an empty image");
  AtomicPath tmp(path);  // OIIO picks the format from the extension, which the temporary keeps
  auto out = OIIO::ImageOutput::create(path);
  if (!out) throw Error(path + ": no image writer for this file type (" + OIIO::geterror() + ")");
  OIIO::ImageSpec spec(w, h, ch, type);
  if (ch == 4) spec.alpha_channel = 3;
  if (!out->open(tmp.temp(), spec)) throw Error(path + ": cannot write: " + out->geterror());
  const bool ok = out->write_image(type, data);
  const bool closed = out->close();
  if (!ok || !closed) throw Error(ErrorKind::File, path, "write failed: " + out->geterror());
  tmp.commit();
}

}  // namespace

void write_rgba8(const std::string& path, int width, int height, const uint8_t* rgba) {
  const std::string ext = fs::path(path).extension().string();
  if (ext == ".jpg" || ext == ".jpeg") {  // no alpha in JPEG
    std::vector<uint8_t> rgb(size_t(width) * height * 3);
    for (size_t i = 0; i < size_t(width) * height; ++i)
      for (int c = 0; c < 3; ++c) rgb[3 * i + c] = rgba[4 * i + c];
    write_image(path, width, height, 3, OIIO::TypeDesc::UINT8, rgb.data());
    return;
  }
  write_image(path, width, height, 4, OIIO::TypeDesc::UINT8, rgba);
}

void write_float_image(const std::string& path, int width, int height, int channels, const float* data) {
  write_image(path, width, height, channels, OIIO::TypeDesc::FLOAT, data);
}

std::vector<float> read_float_image(const std::string& path, int& width, int& height, int& channels) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) throw Error(path + ": cannot read image (" + OIIO::geterror() + ")");
  const OIIO::ImageSpec& spec = in->spec();
  width = spec.width;
  height = spec.height;
  channels = spec.nchannels;
  std::vector<float> data(size_t(width) * height * channels);
  if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, data.data()))
    throw Error(path + ": cannot read pixels: " + in->geterror());
  in->close();
  return data;
}

void ensure_directory(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throw Error(dir + ": cannot create folder" + (ec ? ": " + ec.message() : ""));
}

}  // namespace closeup
