// The OpenImageIO side of image_io, built as a module of its own that
// image_io loads at its first use: OpenImageIO brings some 260 shared
// libraries (OpenVDB, GDAL, DCMTK, OpenCV, poppler ...), and their
// relocation was most of what a start cost before main(), also for
// commands that never read or write an image (the viewer's start). A C
// interface, so that nothing but these two functions crosses the boundary.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <OpenImageIO/imageio.h>

namespace {

// Copies `what` into the caller's buffer and returns `kind` (1: the whole
// message, 2: a write failure's reason).
int report(int kind, const std::string& what, char* error, size_t error_size) {
  std::snprintf(error, error_size, "%s", what.c_str());
  return kind;
}

}  // namespace

extern "C" {

// Writes w x h pixels of `channels` channels (uint8, or float when
// `is_float`) to `temp`, in the format `path`'s extension names. 0 on
// success, else a kind and a message in `error` (image_io.cpp).
__attribute__((visibility("default"))) int closeup_oiio_write(const char* path, const char* temp, int w, int h,
                                                              int channels, int is_float, const void* data,
                                                              char* error, size_t error_size) {
  const std::string p(path);
  const OIIO::TypeDesc type = is_float ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8;
  auto out = OIIO::ImageOutput::create(p);
  if (!out) return report(1, p + ": no image writer for this file type (" + OIIO::geterror() + ")", error, error_size);
  OIIO::ImageSpec spec(w, h, channels, type);
  if (channels == 4) spec.alpha_channel = 3;
  if (!out->open(temp, spec)) return report(1, p + ": cannot write: " + out->geterror(), error, error_size);
  const bool ok = out->write_image(type, data);
  const bool closed = out->close();
  if (!ok || !closed) return report(2, "write failed: " + out->geterror(), error, error_size);
  return 0;
}

// Reads an image as float: its size and channel count, and its pixels in
// a malloc'd buffer the caller frees. 0 on success, else 1 and a message.
__attribute__((visibility("default"))) int closeup_oiio_read_float(const char* path, int* w, int* h, int* channels,
                                                                   float** data, char* error, size_t error_size) {
  const std::string p(path);
  auto in = OIIO::ImageInput::open(p);
  if (!in) return report(1, p + ": cannot read image (" + OIIO::geterror() + ")", error, error_size);
  const OIIO::ImageSpec& spec = in->spec();
  *w = spec.width;
  *h = spec.height;
  *channels = spec.nchannels;
  const size_t n = size_t(spec.width) * size_t(spec.height) * size_t(spec.nchannels);
  *data = static_cast<float*>(std::malloc(std::max<size_t>(n, 1) * sizeof(float)));
  if (!*data) return report(1, p + ": out of memory for its pixels", error, error_size);
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, *data)) {
    std::free(*data);
    *data = nullptr;
    return report(1, p + ": cannot read pixels: " + in->geterror(), error, error_size);
  }
  in->close();
  return 0;
}

}  // extern "C"
