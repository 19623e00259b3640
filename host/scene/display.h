// Display defaults derived from the data, for volumes whose style leaves
// the window empty (docs/design.md: PET windows depend on the SUV factor, which
// belongs to the data).
#pragma once

#include <glm/glm.hpp>

#include <optional>
#include <vector>

#include "host/core/volume.h"
#include "host/scene/scene.h"
#include "host/scene/transfer_function.h"

namespace closeup {

// How one volume is shown in a view: its window, LUTs, transfer function
// and shading, resolved from its style, a closeup's display overrides and
// the data (host/frame/displays.h).
struct ShownVolume {
  Modality modality = Modality::Other;
  glm::dvec2 window{0, 1};
  Lut lut = Lut::Gray, fused_lut = Lut::Gray;
  TfTable tf;
  // 3D closeups' shading (kernels/shared/shading.h); empty: shading_defaults(modality).
  std::optional<ShadingParams> shading;
};

// Physical value below which `fraction` of the voxels lie (histogram of the
// 16-bit stored values: exact to one storage step).
double value_percentile(const Volume& v, double fraction);

// PT with a known SUV factor: SUV 0..7 (tumours and the bladder saturate,
// background stays light: the usual PET MIP reading window); PT without:
// 0 .. the 99.9th percentile; CT: -160..240 HU (soft tissue); MR and other:
// 1st to 99.5th percentile.
glm::dvec2 data_window(const Volume& v);

// Window from the values a view shows (window_preset.h "auto"): the
// kAutoLowFraction and kAutoHighFraction quantiles of `stored` values (any
// order), in physical units; nullopt when there are none or they are all
// one value.
std::optional<glm::dvec2> quantile_window(const Volume& v, const std::vector<uint16_t>& stored);

// The overview MIP's values at voxel resolution: the max along the volume's
// index axis nearest `forward`, one per column of the other two (exact for
// the named views of an axis-aligned volume, a close estimate otherwise),
// as stored values.
std::vector<uint16_t> axis_mip(const Volume& v, const glm::dvec3& forward);
// The index axis (0, 1, 2) whose world direction is nearest +-forward.
int nearest_index_axis(const Volume& v, const glm::dvec3& forward);

// Stored values of the voxels whose centres lie in a closeup's volume
// domain: 3D the sphere of diameter size_mm; 2D the shown section (size_mm
// wide, `aspect` = height / width) and its slab (at least one voxel thick).
std::vector<uint16_t> region_values(const Volume& v, const Closeup& c, double aspect);

}  // namespace closeup
