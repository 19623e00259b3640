// One error type for everything the user can get wrong (files, options,
// sessions) and for device failures. main() prints what() as one line on
// stderr and exits non-zero; nothing below main() prints errors itself.
#pragma once

#include <stdexcept>
#include <string>

namespace closeup {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

// At most n characters of file text for a message, control and non-ASCII
// bytes shown as '?', so an Error quoting a file stays one printable line.
std::string printable_snippet(const std::string& s, size_t n = 40);

// Non-fatal notes for the user (for example "12 NaN voxels ignored"). They
// go to stderr prefixed with "closeup: warning: "; tests can capture them.
void warn(const std::string& message);
// Installs a sink for warnings (nullptr restores stderr). Returns the old one.
using WarningSink = void (*)(const std::string&);
WarningSink set_warning_sink(WarningSink sink);

}  // namespace closeup
