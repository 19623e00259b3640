#include "host/scene/window_preset.h"

#include "host/core/error.h"

namespace closeup {

namespace {

// Width and level (centre) as radiologists write them, to [lo, hi].
WindowPreset wl(const char* name, double width, double level) {
  return {name, Modality::CT, {level - 0.5 * width, level + 0.5 * width}, false};
}

}  // namespace

const std::vector<WindowPreset>& window_presets() {
  static const std::vector<WindowPreset> presets = {
      wl("soft-tissue", 400, 40),
      wl("lung", 1500, -600),
      wl("bone", 1800, 400),
      wl("brain", 80, 40),
      wl("liver", 150, 30),
      {"suv-0-5", Modality::PT, {0, 5}, false},
      {"suv-0-10", Modality::PT, {0, 10}, false},
      {"suv-0-15", Modality::PT, {0, 15}, false},
      {kAutoWindow, Modality::Other, {0, 1}, true},
  };
  return presets;
}

std::string window_preset_list() {
  std::string s;
  for (const WindowPreset& p : window_presets()) {
    if (!s.empty()) s += ", ";
    s += p.name + " (" + (p.from_data ? "any" : modality_name(p.modality)) + ")";
  }
  return s;
}

const WindowPreset& window_preset(const std::string& name, Modality m) {
  for (const WindowPreset& p : window_presets()) {
    if (p.name != name) continue;
    if (!p.from_data && m != Modality::Other && m != p.modality)
      throw Error(ErrorKind::Option, "", "window preset '" + name + "' is for " + modality_name(p.modality) +
                                             ", not " + modality_name(m) + " (presets: " + window_preset_list() + ")");
    return p;
  }
  throw Error(ErrorKind::Option, "", "unknown window preset '" + name + "' (presets: " + window_preset_list() + ")");
}

}  // namespace closeup
