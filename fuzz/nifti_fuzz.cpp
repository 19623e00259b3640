// NIfTI loader (host/io/nifti_io.h) on arbitrary bytes held in memory, plain
// or gzip (inflated as they are read when they start with its magic): the
// same header checks and reads as from a file, with no file on disk.
#include <string_view>

#include "fuzz/fuzz_common.h"
#include "host/io/nifti_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const closeup::Volume v =
        closeup::load_nifti_memory(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz", "fuzz");
    if (v.stored.size() != v.voxel_count()) __builtin_trap();
  } catch (const closeup::Error&) {
  }
  return 0;
}
