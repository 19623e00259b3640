// Saliency-aware placement: closeups keep off the overview's bright
// structures, not just its silhouette. The cost map is the overview's own
// displayed intensity (0..255, from its window); a pixel is salient above
// kSalientLevel, and what a closeup hides of it costs (value - level) per
// pixel. A bright structure that a closeup shows (within what the closeup's
// domain projects to around its anchor) is not hidden by covering it in
// the overview: it costs nothing.
//
// Units: px, x right, y down (docs/design.md).
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "layout/geometry.h"
#include "layout/layout.h"

namespace closeup::layout {

// Displayed intensity above this (of 255) is a bright structure.
inline constexpr int kSalientLevel = 128;

// A shown region: what one closeup magnifies, a disc about its anchor.
struct ShownDisc {
  glm::dvec2 center_px{0.0};
  double radius_px = 0.0;
};

// The cost of hiding each pixel, as row prefix sums so that an outline's
// cost is O(its height). `intensity`: width*height bytes, row-major, row 0
// at the top (empty: no cost anywhere). Pixels inside a shown disc cost 0.
class SaliencyCost {
 public:
  SaliencyCost() = default;
  SaliencyCost(const std::vector<std::uint8_t>& intensity, int width, int height, const std::vector<ShownDisc>& shown);
  bool empty() const { return rows_.empty(); }
  // Summed cost of the pixels whose centres lie inside `o`.
  double hidden(const Outline& o) const;
  // Salient pixels (cost > 0) whose centres lie inside `o`.
  long hidden_pixels(const Outline& o) const;

 private:
  template <class F>
  void rows_of(const Outline& o, F&& f) const;
  int w_ = 0, h_ = 0;
  std::vector<double> rows_;   // h x (w + 1) prefix sums of the cost
  std::vector<long> counts_;   // h x (w + 1) prefix counts of salient pixels
};

// The discs the items show (Item::shows_radius_px about each anchor).
std::vector<ShownDisc> shown_discs(const std::vector<Item>& items);

}  // namespace closeup::layout

namespace closeup::layout::detail {

// Moves closeups that hide salient pixels (cost.hidden > 0) to the nearest
// spot (a golden-angle spiral out to `reach_radii` of their own size, at
// full size, then 85/70/55%) that hides less, free of the image border and
// of every other closeup by `margin_px`, whose fan crosses no more fans
// than before. Closeups with movable[i] false stay. Most hidden first, ties
// by index; one pass. Returns the moves made.
int move_off_salient(std::vector<Outline>& o, const std::vector<glm::dvec2>& anchors,
                     const std::vector<bool>& movable, const SaliencyCost& cost, int w, int h, double margin_px,
                     double reach_radii);

}  // namespace closeup::layout::detail
