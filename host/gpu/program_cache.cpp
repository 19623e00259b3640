#include "host/gpu/program_cache.h"

#include "host/core/error.h"
#include "host/io/file_io.h"

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace closeup {

namespace {

// FNV-1a, 64 bits: a file name per key (the key itself is stored in the
// file and compared, so a collision is a miss, never a wrong program).
uint64_t fnv1a(const std::string& s) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace

std::string program_cache_dir() {
  if (const char* p = std::getenv("CLOSEUP_KERNEL_CACHE"); p && *p) return std::string(p) == "off" ? "" : p;
  if (const char* p = std::getenv("POCL_CACHE_DIR"); p && *p) return std::string(p) + "/closeup-binaries";
  if (const char* p = std::getenv("XDG_CACHE_HOME"); p && *p) return std::string(p) + "/closeup/kernels";
  if (const char* p = std::getenv("HOME"); p && *p) return std::string(p) + "/.cache/closeup/kernels";
  return "";
}

std::string ProgramCache::path_of(const std::string& key) const {
  char name[32];
  std::snprintf(name, sizeof name, "%016llx.bin", static_cast<unsigned long long>(fnv1a(key)));
  return dir_ + "/" + name;
}

// A file: the key's length (8 bytes), the key, then the binary.
std::optional<std::vector<unsigned char>> ProgramCache::load(const std::string& key) const {
  if (!enabled()) return std::nullopt;
  std::ifstream in(path_of(key), std::ios::binary);
  if (!in) return std::nullopt;
  uint64_t n = 0;
  if (!in.read(reinterpret_cast<char*>(&n), sizeof n) || n != key.size()) return std::nullopt;
  std::string stored(n, '\0');
  if (!in.read(stored.data(), std::streamsize(n)) || stored != key) return std::nullopt;
  std::vector<unsigned char> binary((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (binary.empty()) return std::nullopt;
  return binary;
}

// Best effort: a cache that cannot be written is only slower next time.
void ProgramCache::store(const std::string& key, const std::vector<unsigned char>& binary) const {
  if (!enabled() || binary.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  const uint64_t n = key.size();
  std::string bytes(reinterpret_cast<const char*>(&n), sizeof n);
  bytes += key;
  bytes.append(reinterpret_cast<const char*>(binary.data()), binary.size());
  try {
    write_file_atomic(path_of(key), bytes);
  } catch (const Error&) {
  }
}

}  // namespace closeup
