// Private to layout/: the layout run with hand moves in flight, used by
// LayoutSession. Not part of the public API.
#pragma once

#include <vector>

#include "layout/layout.h"

namespace closeup::layout::detail {

// Like run_layout, but a pinned item i whose sweep_from[i] is finite starts
// there and is driven (as a kinematic body) to its center_px over the first
// steps, pushing the others aside instead of jumping into them. sweep_from
// is empty or has one entry per item (NaN = no sweep).
Result run_layout(const Input& in, const std::vector<glm::dvec2>& sweep_from);

}  // namespace closeup::layout::detail
