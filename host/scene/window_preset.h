// Named windows a user can type instead of numbers, in the session
// (`"window": "lung"`), on the overview and in `--window lung`: the reading
// windows of a PET/CT workstation.
//
//   CT  soft-tissue W400/L40   lung W1500/L-600   bone W1800/L400
//       brain W80/L40          liver W150/L30        (HU)
//   PT  suv-0-5  suv-0-10  suv-0-15: fixed SUV scales, so that studies
//       compare (SUVbw; a PET without an SUV factor has no SUV scale)
//   any auto: from the values shown: a closeup's region (its 1st to 99.5th
//       percentile), the overview's MIP
#pragma once

#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "host/core/volume.h"

namespace closeup {

struct WindowPreset {
  std::string name;
  Modality modality;          // the modality it is for (auto: any)
  glm::dvec2 range;           // [lo, hi] in data units; unused for auto
  bool from_data = false;     // auto: derived from the values shown
};

constexpr const char* kAutoWindow = "auto";

const std::vector<WindowPreset>& window_presets();
// "soft-tissue (CT), lung (CT), ..., auto (any)": for error messages.
std::string window_preset_list();
// The preset called `name`; throws Error "unknown window preset 'x'
// (presets: ...)" for another name, and Error "window preset 'lung' is for
// CT, not PT" when it is for another modality than `m` (Other takes any).
const WindowPreset& window_preset(const std::string& name, Modality m);

// The fraction of values below which the window starts and ends when it
// comes from the values shown (auto; default MR and CT overview windows).
constexpr double kAutoLowFraction = 0.01;
constexpr double kAutoHighFraction = 0.995;

}  // namespace closeup
