// Volume-domain and screen-domain geometry of closeups (docs/design.md "3D
// closeup", "2D closeup"), shared by the closeup pass, the layout glue, the
// viewer and the CPU reference.
#pragma once

#include <glm/glm.hpp>

#include "host/scene/camera.h"
#include "host/scene/scene.h"

namespace closeup {

struct CloseupAxes {
  glm::dvec3 right, up, forward;  // 3D: camera axes; 2D: plane axes and the normal
};

// 3D: q maps camera (+X right, +Y up, -Z forward) to world.
CloseupAxes rotation_axes(const glm::dvec4& q_wxyz);
// 2D: docs/design.md's table for axial, coronal and sagittal; oblique: the preset
// whose normal axis is nearest n, turned by the smallest rotation onto n.
CloseupAxes slice_axes(Alignment a, const glm::dvec3& normal);
CloseupAxes closeup_axes(const Closeup& c);

// Quaternion (w, x, y, z) of an orthonormal right/up/forward frame.
glm::dvec4 axes_rotation(const CloseupAxes& a);

// A 2D closeup's screen rectangle, height over width (1 before the layout
// gave it one): its slab's height in mm is size_mm times this.
double slice_aspect(const Closeup& c);
// mm per screen pixel: 3D d / (2 r), 2D d / w.
double closeup_mm_per_px(const Closeup& c);
// Magnification shown in the text overlay: overview mm per px / closeup's.
double closeup_magnification(const Closeup& c, const OverviewCamera& cam);

// Gives closeups without a screen domain one at their anchor's projection,
// sized `size_px` (3D: diameter; 2D: width, height from the same square).
void place_at_anchors(std::vector<Closeup>& closeups, const OverviewCamera& cam, double size_px);

}  // namespace closeup
