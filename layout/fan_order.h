// Fan order (boundary labelling): leaders that cross make a layout hard to
// read, and two closeups whose fans cross usually sit in each other's place.
// Swapping their positions uncrosses them; repeated greedily, each swap
// lowering the number of crossing pairs, the closeups end in an order around
// the overview that follows their anchors'. Private to layout/.
#pragma once

#include <vector>

#include <glm/glm.hpp>

#include "layout/geometry.h"

namespace closeup::layout::detail {

// Pairs of fans that cross as drawn (fans_cross), for closeups with these
// outlines and anchors.
int crossing_pairs(const std::vector<Outline>& o, const std::vector<glm::dvec2>& anchors);

// Swaps the centres of pairs (i, j) with swappable[i] and swappable[j] whose
// fans cross, whenever the swap lowers the number of crossing pairs, in
// ascending pair order, until no swap helps or max_swaps were made. Returns
// the number of swaps; o's centres change, sizes stay with their closeups.
int uncross_fans(std::vector<Outline>& o, const std::vector<glm::dvec2>& anchors,
                 const std::vector<bool>& swappable, int max_swaps);

}  // namespace closeup::layout::detail
