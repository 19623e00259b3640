// Boundary order (boundary labelling): closeups placed around the overview in
// the same angular order as their anchors, so that their leaders do not
// cross. The ring is the curve halfway between the overview silhouette and
// the image border, seen from the silhouette's centre; each closeup wants
// the ring point on the ray through its anchor, and the closeups are spread
// along the ring, in that order, so that neighbours do not overlap and the
// weighted squared distances to the wanted points are least (isotonic
// regression, pool-adjacent-violators). Private to layout/.
#pragma once

#include <vector>

#include <glm/glm.hpp>

#include "layout/geometry.h"

namespace closeup::layout::detail {

// Start centres for the closeups `which` (indices into o, anchors and
// weights), each keeping its size: in anchor order along the ring around
// `hull` (convex, positive area, not empty) in a w x h image, `gap_px`
// apart where the ring is long enough (else closer, in the same order).
// Writes o[i].center_px for i in which (clamped into the image); the other
// outlines are not read. Returns the closeups of `which` (in its order) that
// it left alone: those whose anchor lies within 2% of the image diagonal of
// the silhouette's centre (no clear direction). Deterministic.
std::vector<std::size_t> boundary_order_starts(std::vector<Outline>& o, const std::vector<glm::dvec2>& anchors,
                                               const std::vector<double>& weights,
                                               const std::vector<std::size_t>& which,
                                               const std::vector<glm::dvec2>& hull, int w, int h, double gap_px);

}  // namespace closeup::layout::detail
