#include "host/io/volume_io.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "host/io/dicom/series.h"
#include "host/core/error.h"
#include "host/io/nifti_io.h"
#include "host/io/nrrd_io.h"

namespace closeup {

namespace fs = std::filesystem;

namespace {

std::atomic<size_t> g_memory_limit{0};

size_t default_memory_limit() {
  const long pages = sysconf(_SC_PHYS_PAGES);
  const long page = sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page <= 0) return size_t(8) << 30;  // unknown: 8 GiB
  return size_t(double(pages) * double(page) * 0.75);
}

std::string gib(double bytes) {
  char buf[64];
  if (bytes >= double(1 << 30))
    std::snprintf(buf, sizeof buf, "%.1f GiB", bytes / double(1 << 30));
  else
    std::snprintf(buf, sizeof buf, "%.1f MiB", bytes / double(1 << 20));
  return buf;
}

bool ends_with_icase(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  return std::equal(suffix.rbegin(), suffix.rend(), s.rbegin(),
                    [](char a, char b) { return std::tolower((unsigned char)a) == std::tolower((unsigned char)b); });
}

bool has_dicm_magic(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  char buf[132];
  if (!f.read(buf, sizeof buf)) return false;
  return std::string(buf + 128, 4) == "DICM";
}

}  // namespace

double volume_bytes_needed(glm::ivec3 dims, double source_bytes_per_voxel) {
  const double n = double(std::max(dims.x, 1)) * std::max(dims.y, 1) * std::max(dims.z, 1);
  const double bricks = n / double(kBrickSize * kBrickSize * kBrickSize) * 4.0 + 64.0;
  return n * (source_bytes_per_voxel + sizeof(uint16_t)) + bricks;
}

size_t volume_memory_limit() {
  const size_t l = g_memory_limit.load();
  return l ? l : default_memory_limit();
}

void set_volume_memory_limit(size_t bytes) { g_memory_limit.store(bytes); }

void check_volume_memory(const std::string& what, glm::ivec3 dims, double source_bytes_per_voxel) {
  if (dims.x < 1 || dims.y < 1 || dims.z < 1)
    throw Error(what + ": dimensions " + std::to_string(dims.x) + "x" + std::to_string(dims.y) + "x" +
                std::to_string(dims.z) + " must all be >= 1");
  const double need = volume_bytes_needed(dims, source_bytes_per_voxel);
  const double limit = double(volume_memory_limit());
  if (need > limit)
    throw Error(what + ": a " + std::to_string(dims.x) + "x" + std::to_string(dims.y) + "x" +
                std::to_string(dims.z) + " volume needs " + gib(need) + " of memory, more than the limit of " +
                gib(limit));
}

Volume load_volume(const std::string& spec, const std::string& name, std::optional<Modality> modality) {
  std::error_code ec;
  // DIR#UID names one series of a folder; a '#' inside an existing path is
  // just part of the name.
  std::string path = spec;
  if (!fs::exists(path, ec)) {
    const size_t hash = spec.rfind('#');
    if (hash != std::string::npos && fs::is_directory(spec.substr(0, hash), ec)) {
      Volume v = load_dicom_series(spec, name);
      if (modality) v.modality = *modality;
      return v;
    }
    throw Error(spec + ": no such file or directory");
  }
  Volume v;
  if (fs::is_directory(path, ec)) {
    v = load_dicom_series(path, name);
  } else if (ends_with_icase(path, ".nrrd") || ends_with_icase(path, ".nhdr")) {
    return load_nrrd(path, name, modality);
  } else if (ends_with_icase(path, ".nii") || ends_with_icase(path, ".nii.gz")) {
    return load_nifti(path, name, modality);
  } else if (ends_with_icase(path, ".dcm") || has_dicm_magic(path)) {
    v = load_dicom_series(path, name);
  } else {
    throw Error(spec + ": unknown volume format (expected a DICOM folder, .dcm, .nrrd, .nhdr, .nii or .nii.gz)");
  }
  if (modality) v.modality = *modality;
  return v;
}

}  // namespace closeup
