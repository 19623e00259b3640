// Double-precision CPU reference of the closeup pass: the same conventions
// (docs/design.md "3D closeup", "2D closeup") and style definitions as
// kernels/closeups.cl, without any skipping or early termination shortcut
// other than the style's own opacity cut-off (the ray ends where its
// accumulated opacity reaches it, docs/design.md "Accuracy"). Its closeup
// axes, slice bases and mm per pixel are derived here from docs/design.md,
// not taken from host/scene/closeup_geometry.h, so a mistake there cannot
// cancel out.
#pragma once

#include <vector>

#include <glm/glm.hpp>

#include "host/gpu/closeup_pass.h"
#include "host/scene/scene.h"
#include "host/core/volume.h"

namespace closeup::reference {

// Colour (rgb, opaque) of closeup `c` at pixel (px, py); `vols` and `shown`
// are the closeup's volumes, primary first. Returns alpha 0 when the pixel
// lies outside its screen domain.
glm::dvec4 closeup_pixel(const Closeup& c, const std::vector<const Volume*>& vols,
                         const std::vector<const ShownVolume*>& shown, double step, int px, int py,
                         glm::dvec3 background);

// Picking inside closeup `c` at pixel (px, py) (CloseupPass::position_at):
// the world point and ray parameter w of what the pixel shows, from the
// primary volume; NaN where it shows nothing. 2D: the slice point, w = 0.
glm::dvec4 closeup_position(const Closeup& c, const std::vector<const Volume*>& vols,
                            const std::vector<const ShownVolume*>& shown, double step, int px, int py);

// Which closeup covers the pixel (last wins), -1 for none.
int closeup_id(const std::vector<Closeup>& cs, int px, int py);

}  // namespace closeup::reference
