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

// Moves closeups whose fans cross others to the nearest spot (a
// golden-angle spiral out to `reach_radii` of their own size) where their
// fan crosses fewer, free of the image border, of `hull` (convex; empty:
// none) and of every other closeup by `margin_px`. Closeups with
// movable[i] false stay. Most crossings first, ties by index; rounds until
// no move helps, max_rounds, or max_tests candidate spots had their
// crossings counted (the work bound for large sets). Returns the moves made.
int move_off_crossings(std::vector<Outline>& o, const std::vector<glm::dvec2>& anchors,
                       const std::vector<bool>& movable, const std::vector<glm::dvec2>& hull, int w, int h,
                       double margin_px, double reach_radii, int max_rounds, long max_tests);

// Pairs (i, j) of movable closeups whose fans cross trade places where that
// lowers the crossings of the two: each goes to the first free spot (of the
// image border, `hull` and every other closeup by margin_px) near the
// other's centre, at 100/85/70/55% of its size, largest first. Where no
// trade helps, the two are placed again together: one (either first) at
// each of the nearest free spots, out to eight of its sizes, where it
// crosses fewer than the two did, the other then where it crosses least
// (a bounded number of spots is counted). What the crossing moves cannot
// do alone: two closeups in each other's way, with no free spot for either
// while the other stays. Ascending pair order, rounds until nothing helps
// or max_swaps changes were made; returns the changes.
int swap_crossing_places(std::vector<Outline>& o, const std::vector<glm::dvec2>& anchors,
                         const std::vector<bool>& movable, const std::vector<glm::dvec2>& hull, int w, int h,
                         double margin_px, int max_swaps);

}  // namespace closeup::layout::detail
