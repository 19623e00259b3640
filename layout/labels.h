// Text placement (DESIGN.md gives it to layout/): where each closeup's label
// box goes. The rule (docs/design-notes.md, Frame): below its closeup, else
// above, right or left of it, at the first of these places that lies inside
// the image and covers neither a closeup nor an earlier label; where none
// is free, below, moved into the image. Plain geometry: the caller measures
// the text, this only places boxes.
//
// Units: px, x right, y down (DESIGN.md); a label box is the axis-aligned
// rectangle [origin, origin + size).
#pragma once

#include <vector>

#include <glm/glm.hpp>

#include "layout/geometry.h"

namespace closeup::layout {

// Distances of the rule. No defaults here: the frame's decoration style owns
// the values (host/frame/decoration_style.h).
struct LabelSpacing {
  double below_above_px;  // gap between the closeup's box and a label below or above it
  double side_px;         // gap between the closeup's box and a label right or left of it
  double image_margin_px; // a label keeps this far from the image border
};

// The place a label took, in the order of preference.
enum class LabelSide { Below, Above, Right, Left, Clamped };

struct PlacedLabel {
  glm::dvec2 origin_px{0.0};  // top-left corner of the label box, px
  LabelSide side = LabelSide::Below;
};

// Places label i (box size `sizes[i]`, px, >= 0) next to closeup i
// (`closeups[i]`, its screen domain) in index order, so that earlier labels
// take their places first. Closeups and labels are compared by their
// bounding boxes (half_extent). A label that cannot sit anywhere free is
// put below its closeup and moved into the image (Clamped); it stays inside
// the image whenever it fits. `sizes` and `closeups` have the same length
// (asserted). Nothing here throws: any input gives positions.
std::vector<PlacedLabel> place_labels(const std::vector<glm::dvec2>& sizes, const std::vector<Outline>& closeups,
                                      int width_px, int height_px, const LabelSpacing& spacing);

}  // namespace closeup::layout
