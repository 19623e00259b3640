// A small command-line reader: options are "--name value" or "--flag";
// every value is checked and a bad one names the option.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace closeup {

class CliArgs {
 public:
  // `flags` take no value; every other "--name" takes one. `repeatable`
  // options may appear several times. Unknown options are errors.
  CliArgs(int argc, char** argv, int first, const std::vector<std::string>& valued,
          const std::vector<std::string>& flags, const std::vector<std::string>& repeatable = {});
  bool has(const std::string& name) const { return values_.count(name) > 0; }
  std::optional<std::string> get(const std::string& name) const;
  std::vector<std::string> all(const std::string& name) const;
  const std::vector<std::string>& positional() const { return positional_; }

  std::optional<double> number(const std::string& name) const;
  std::optional<glm::dvec2> pair(const std::string& name) const;      // "a,b"
  std::optional<glm::dvec3> triple(const std::string& name) const;    // "x,y,z"
  std::optional<glm::ivec2> size(const std::string& name) const;      // "WxH"

 private:
  std::multimap<std::string, std::string> values_;
  std::vector<std::string> positional_;
};

// Parses a finite number or throws Error("--what: ...").
double parse_number(const std::string& text, const std::string& what);

}  // namespace closeup
