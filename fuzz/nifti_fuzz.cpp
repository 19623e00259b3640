// NIfTI loader (host/io/nifti_io.h) on arbitrary bytes. It
// reads from a path, so each input goes to a per-process temporary file;
// the first byte picks plain .nii or gzip'd .nii.gz.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "fuzz/fuzz_common.h"
#include "host/io/nifti_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const bool gz = size > 0 && (data[0] & 1);
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("closeup_fuzz_nifti_" + std::to_string(::getpid()) + (gz ? ".nii.gz" : ".nii")))
                               .string();
  {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    if (size > 1) f.write(reinterpret_cast<const char*>(data + 1), std::streamsize(size - 1));
  }
  try {
    const closeup::Volume v = closeup::load_nifti(path, "fuzz");
    if (v.stored.size() != v.voxel_count()) __builtin_trap();
  } catch (const closeup::Error&) {
  }
  std::remove(path.c_str());
  return 0;
}
