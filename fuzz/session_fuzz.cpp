// Session files (host/scene/session.h) on arbitrary text,
// without checking that volume paths exist.
#include "fuzz/fuzz_common.h"
#include "host/scene/session.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    closeup::parse_session(text, "", "fuzz.json", false);
  } catch (const closeup::Error&) {
  }
  return 0;
}
