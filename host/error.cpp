#include "host/error.h"

#include <cstdio>

namespace closeup {

namespace {
WarningSink g_sink = nullptr;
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
