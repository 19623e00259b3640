// Registration transform files (plain 4x4 and ITK text) on arbitrary text.
#include <cmath>

#include "fuzz/fuzz_common.h"
#include "host/io/transform_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const glm::dmat4 m = closeup::parse_transform(text, "fuzz.tfm");
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r)
        if (!std::isfinite(m[c][r])) __builtin_trap();  // a returned matrix is always usable
  } catch (const closeup::Error&) {
  }
  return 0;
}
