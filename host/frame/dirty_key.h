// A pass's dirty key (docs/design.md "Skip what a scene doesn't need"): the bytes
// of every input of the pass, so that a pass re-runs exactly when one of
// them changed. Inputs are plain values (no pointers, no padding-dependent
// structs other than the kernels' parameter structs, which are zero-filled
// before they are set).
#pragma once

#include <optional>
#include <sstream>
#include <string>
#include <type_traits>

namespace closeup {

class DirtyKey {
 public:
  template <class T>
  DirtyKey& add(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    s_.write(reinterpret_cast<const char*>(&v), sizeof v);
    return *this;
  }
  // Whether it is set, then its value (an unset optional's bytes are not its value).
  template <class T>
  DirtyKey& add(const std::optional<T>& v) {
    add(v.has_value());
    if (v) add(*v);
    return *this;
  }
  DirtyKey& add(const std::string& text) {
    add(text.size());
    s_ << text;
    return *this;
  }
  std::string str() const { return s_.str(); }

 private:
  std::ostringstream s_;
};

}  // namespace closeup
