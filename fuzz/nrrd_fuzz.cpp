// NRRD reader on arbitrary bytes held in memory (attached data only: an
// empty base_dir refuses detached data files, so nothing touches the disk).
#include "fuzz/fuzz_common.h"
#include "host/io/nrrd_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
    const closeup::Volume v = closeup::parse_nrrd(bytes, "fuzz.nrrd", "fuzz", "");
    // A loaded volume must be internally consistent.
    if (v.stored.size() != v.voxel_count()) __builtin_trap();
  } catch (const closeup::Error&) {
  }
  return 0;
}
