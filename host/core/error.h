// One error type for everything the user can get wrong (files, options,
// sessions) and for device failures. main() prints what() as one line on
// stderr and exits non-zero; nothing below main() prints errors itself.
#pragma once

#include <stdexcept>
#include <string>

namespace closeup {

// What the user got wrong (or what failed), for callers that react to it;
// the message says the same in words.
enum class ErrorKind {
  Other,    // the plain Error(message) constructor
  File,     // a file cannot be found, read or written
  Format,   // a file's content is malformed (header, field, data)
  Option,   // a command-line option or its value
  Session,  // a session file's content (the location is its key path)
  Device,   // OpenCL: no device, a failed call or build
  Limit,    // something is larger than a limit allows (memory, size)
};

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
  // what() is "<location>: <why>" (just <why> without a location), one line.
  // The location is a file path, a key path in a session or "file: byte N".
  Error(ErrorKind kind, const std::string& location, const std::string& why)
      : std::runtime_error(one_line(location.empty() ? why : location + ": " + why)), kind_(kind), location_(location) {}

  ErrorKind kind() const { return kind_; }
  const std::string& location() const { return location_; }

 private:
  static std::string one_line(std::string s) {
    for (char& c : s)
      if (c == '\n' || c == '\r') c = ' ';
    return s;
  }
  ErrorKind kind_ = ErrorKind::Other;
  std::string location_;
};

// Throws Error(kind, location, why): how code below main() reports what
// the user got wrong or what failed.
[[noreturn]] void fail(ErrorKind kind, const std::string& location, const std::string& why);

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
