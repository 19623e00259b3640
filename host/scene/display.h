// Display defaults derived from the data, for volumes whose style leaves
// the window empty (DESIGN.md: PET windows depend on the SUV factor, which
// belongs to the data).
#pragma once

#include <glm/glm.hpp>

#include "host/core/volume.h"

namespace closeup {

// Physical value below which `fraction` of the voxels lie (histogram of the
// 16-bit stored values: exact to one storage step).
double value_percentile(const Volume& v, double fraction);

// PT with a known SUV factor: SUV 0..7 (tumours and the bladder saturate,
// background stays light: the usual PET MIP reading window); PT without:
// 0 .. the 99.9th percentile; CT: -160..240 HU (soft tissue); MR and other:
// 1st to 99.5th percentile.
glm::dvec2 data_window(const Volume& v);

}  // namespace closeup
