// Shared set-up of the libFuzzer targets: warnings are dropped (they are
// expected on hostile input) and the host memory limit is lowered to 2 MiB so
// that a header claiming a large-but-valid volume is refused instead of
// exhausting the fuzzer's RSS limit, and so that one valid seed volume (a
// 91x109x91 template) cannot make every run decode a million voxels.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "host/core/error.h"
#include "host/io/volume_io.h"

namespace closeup::fuzz {

inline void drop_warning(const std::string&) {}

inline void init() {
  set_warning_sink(drop_warning);
  set_volume_memory_limit(size_t(2) << 20);
}

}  // namespace closeup::fuzz

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  closeup::fuzz::init();
  return 0;
}
