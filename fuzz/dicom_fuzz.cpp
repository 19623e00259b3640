// DICOM series from files held in memory: the input is one or more files
// separated by the line "--closeup-next-file--\n" (at most 8), parsed by
// GDCM behind our structure check, assembled into a series and decoded.
#include <vector>

#include "fuzz/fuzz_common.h"
#include "host/io/dicom/series.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string sep = "--closeup-next-file--\n";
  const std::string all(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> files;
  size_t start = 0;
  while (files.size() < 8) {
    const size_t at = all.find(sep, start);
    files.push_back(all.substr(start, at == std::string::npos ? std::string::npos : at - start));
    if (at == std::string::npos) break;
    start = at + sep.size();
  }
  try {
    const closeup::Volume v = closeup::load_dicom_memory(files, "", "fuzz", "fuzz");
    if (v.stored.size() != v.voxel_count()) __builtin_trap();
  } catch (const closeup::Error&) {
  }
  return 0;
}
