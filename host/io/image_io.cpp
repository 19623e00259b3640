#include "host/io/image_io.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <system_error>
#include <vector>

#include "host/core/error.h"
#include "host/io/file_io.h"

namespace closeup {

namespace fs = std::filesystem;

namespace {

// OpenImageIO, through the module image_oiio.cpp builds, loaded at the first
// image read or written: from the executable's folder, else from the build
// folder (tests and benchmarks run from folders of their own).
struct OiioModule {
  int (*write)(const char*, const char*, int, int, int, int, const void*, char*, size_t);
  int (*read_float)(const char*, int*, int*, int*, float**, char*, size_t);
};

const OiioModule& oiio() {
  static const OiioModule module = [] {
    std::vector<std::string> dirs;
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) dirs.push_back(exe.parent_path().string());
    dirs.push_back(CLOSEUP_MODULE_DIR);
    void* h = nullptr;
    std::string why;
    for (const std::string& d : dirs) {
      h = dlopen((d + "/closeup_image_oiio.so").c_str(), RTLD_NOW | RTLD_LOCAL);
      if (h) break;
      const char* e = dlerror();
      if (why.empty() && e) why = e;
    }
    if (!h) throw Error("cannot load the image module closeup_image_oiio.so (OpenImageIO): " + why);
    OiioModule m{};
    m.write = reinterpret_cast<decltype(m.write)>(dlsym(h, "closeup_oiio_write"));
    m.read_float = reinterpret_cast<decltype(m.read_float)>(dlsym(h, "closeup_oiio_read_float"));
    if (!m.write || !m.read_float) throw Error("the image module closeup_image_oiio.so lacks its functions");
    return m;
  }();
  return module;
}

void write_image(const std::string& path, int w, int h, int ch, bool is_float, const void* data) {
  if (w <= 0 || h <= 0) throw Error(path + ": cannot write an empty image");
  AtomicPath tmp(path);  // OIIO picks the format from the extension, which the temporary keeps
  char error[1024] = {};
  const int kind = oiio().write(path.c_str(), tmp.temp().c_str(), w, h, ch, is_float ? 1 : 0, data, error, sizeof error);
  if (kind == 2) throw Error(ErrorKind::File, path, error);
  if (kind != 0) throw Error(error);
  tmp.commit();
}

}  // namespace

void write_rgba8(const std::string& path, int width, int height, const uint8_t* rgba) {
  const std::string ext = fs::path(path).extension().string();
  if (ext == ".jpg" || ext == ".jpeg") {  // no alpha in JPEG
    std::vector<uint8_t> rgb(size_t(width) * height * 3);
    for (size_t i = 0; i < size_t(width) * height; ++i)
      for (int c = 0; c < 3; ++c) rgb[3 * i + c] = rgba[4 * i + c];
    write_image(path, width, height, 3, false, rgb.data());
    return;
  }
  write_image(path, width, height, 4, false, rgba);
}

void write_float_image(const std::string& path, int width, int height, int channels, const float* data) {
  write_image(path, width, height, channels, true, data);
}

std::vector<float> read_float_image(const std::string& path, int& width, int& height, int& channels) {
  char error[1024] = {};
  float* pixels = nullptr;
  if (oiio().read_float(path.c_str(), &width, &height, &channels, &pixels, error, sizeof error) != 0) throw Error(error);
  const std::unique_ptr<float, void (*)(void*)> owned(pixels, std::free);
  return std::vector<float>(pixels, pixels + size_t(width) * height * channels);
}

void ensure_directory(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throw Error(dir + ": cannot create folder" + (ec ? ": " + ec.message() : ""));
}

}  // namespace closeup
