// Collects closeup::warn() messages while in scope (tests that check a
// warning was given, or that none was).
#pragma once

#include <string>
#include <vector>

#include "host/core/error.h"

namespace closeup {

inline std::vector<std::string> g_warnings;

struct WarningCapture {
  WarningSink old;
  WarningCapture() : old(set_warning_sink([](const std::string& m) { g_warnings.push_back(m); })) {
    g_warnings.clear();
  }
  ~WarningCapture() { set_warning_sink(old); }
  bool has(const std::string& s) const {
    for (const std::string& w : g_warnings)
      if (w.find(s) != std::string::npos) return true;
    return false;
  }
  std::string all() const {
    std::string a;
    for (const std::string& w : g_warnings) a += w + "\n";
    return a;
  }
};

}  // namespace closeup
