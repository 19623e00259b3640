#include "host/app/cli_args.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "host/core/error.h"

namespace closeup {

double parse_number(const std::string& text, const std::string& what) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v))
    throw Error(what + ": '" + text + "' is not a number");
  return v;
}

namespace {
std::vector<double> numbers(const std::string& text, char sep, size_t count, const std::string& what,
                            const std::string& form) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, sep)) out.push_back(parse_number(item, what));
  if (out.size() != count) throw Error(what + ": '" + text + "' must be " + form);
  return out;
}
}  // namespace

CliArgs::CliArgs(int argc, char** argv, int first, const std::vector<std::string>& valued,
                 const std::vector<std::string>& flags, const std::vector<std::string>& repeatable) {
  auto in = [](const std::vector<std::string>& v, const std::string& s) {
    return std::find(v.begin(), v.end(), s) != v.end();
  };
  for (int i = first; i < argc; ++i) {
    std::string a = argv[i];
    if (a.rfind("--", 0) != 0 || a == "--") {
      positional_.push_back(a);
      continue;
    }
    std::string name = a.substr(2), value;
    const auto eq = name.find('=');
    bool inline_value = false;
    if (eq != std::string::npos && !in(flags, name.substr(0, eq))) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      inline_value = true;
    }
    if (in(flags, name)) {
      values_.emplace(name, "1");
      continue;
    }
    if (!in(valued, name)) throw Error("unknown option --" + name + " (see 'closeup help')");
    if (!inline_value) {
      if (i + 1 >= argc) throw Error("--" + name + " needs a value");
      value = argv[++i];
    }
    if (values_.count(name) && !in(repeatable, name)) throw Error("--" + name + " given twice");
    values_.emplace(name, value);
  }
}

std::optional<std::string> CliArgs::get(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) return std::nullopt;
  return it->second;
}

std::vector<std::string> CliArgs::all(const std::string& name) const {
  std::vector<std::string> out;
  auto [a, b] = values_.equal_range(name);
  for (auto it = a; it != b; ++it) out.push_back(it->second);
  return out;
}

std::optional<double> CliArgs::number(const std::string& name) const {
  auto v = get(name);
  if (!v) return std::nullopt;
  return parse_number(*v, "--" + name);
}

std::optional<glm::dvec2> CliArgs::pair(const std::string& name) const {
  auto v = get(name);
  if (!v) return std::nullopt;
  auto n = numbers(*v, ',', 2, "--" + name, "two numbers LO,HI");
  return glm::dvec2(n[0], n[1]);
}

std::optional<glm::dvec3> CliArgs::triple(const std::string& name) const {
  auto v = get(name);
  if (!v) return std::nullopt;
  auto n = numbers(*v, ',', 3, "--" + name, "three numbers X,Y,Z");
  return glm::dvec3(n[0], n[1], n[2]);
}

std::optional<glm::ivec2> CliArgs::size(const std::string& name) const {
  auto v = get(name);
  if (!v) return std::nullopt;
  auto n = numbers(*v, 'x', 2, "--" + name, "WIDTHxHEIGHT");
  if (n[0] != std::floor(n[0]) || n[1] != std::floor(n[1]) || n[0] < 0 || n[1] < 0 || n[0] > 1e6 || n[1] > 1e6)
    throw Error("--" + name + ": '" + *v + "' must be two whole numbers WIDTHxHEIGHT");
  return glm::ivec2(int(n[0]), int(n[1]));
}

}  // namespace closeup
