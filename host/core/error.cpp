#include "host/core/error.h"

#include <cstdio>

namespace closeup {

namespace {
WarningSink g_sink = nullptr;
}

void fail(ErrorKind kind, const std::string& location, const std::string& why) { throw Error(kind, location, why); }

std::string printable_snippet(const std::string& s, size_t n) {
  std::string out = s.substr(0, n);
  for (char& c : out)
    if ((unsigned char)c < 0x20 || (unsigned char)c > 0x7e) c = '?';
  return out;
}

void warn(const std::string& message) {
  if (g_sink) {
    g_sink(message);
    return;
  }
  std::fprintf(stderr, "closeup: warning: %s\n", message.c_str());
}

WarningSink set_warning_sink(WarningSink sink) {
  WarningSink old = g_sink;
  g_sink = sink;
  return old;
}

}  // namespace closeup
