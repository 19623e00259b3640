// The one-line message of the closeup::Error that `f` throws, or
// "(no error)" when it throws none (so an expectation on the text fails
// with a readable message).
#pragma once

#include <functional>
#include <string>

#include "host/core/error.h"

namespace closeup {

inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace closeup
