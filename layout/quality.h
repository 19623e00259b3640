// Quality figures of a layout (paper 3.2's guidelines made measurable):
// overlaps, closeups outside the image, anchor distances, how much of the
// overview's foreground the closeups hide, crossing fans, coherence.
#pragma once

#include <cstdint>
#include <vector>

#include "layout/layout.h"

namespace closeup::layout {

struct Quality {
  double overlap_area_px2 = 0.0;     // summed pairwise intersection area, px^2 (0 for a valid layout)
  double min_gap_px = 0.0;           // smallest border-to-border gap of any pair, px (< 0: overlap); +inf below 2 closeups
  int outside_image = 0;             // closeups not entirely inside the image (1e-9 px tolerance)
  double mean_anchor_distance_px = 0.0;  // mean |anchor - centre|, px
  double max_anchor_distance_px = 0.0;   // max |anchor - centre|, px
  // Of the pixels whose centre lies in a closeup, the fraction whose overview
  // alpha exceeds the threshold; NaN without a mask or without closeup pixels.
  double foreground_fraction = 0.0;
  int crossing_fans = 0;             // pairs of fans that cross as drawn (layout/fan.h fans_cross: leader edges)
  double layout_ms = 0.0;            // Result::ms: wall-clock time of the layout, ms
  // Salient pixels (layout/saliency.h: displayed intensity above
  // kSalientLevel, outside what the closeups show) that closeups hide; 0
  // without an intensity map.
  long salient_hidden_px = 0;
};

// Figures for a laid-out set of items in a width x height image. alpha:
// optional overview alpha, row-major width*height bytes, row 0 at the top.
// saliency: optional displayed intensity, width*height bytes (Input::saliency).
Quality measure(const std::vector<Item>& items, int width, int height,
                const std::uint8_t* alpha = nullptr, int alpha_threshold = 0,
                const std::vector<std::uint8_t>& saliency = {});
Quality measure(const Result& r, int width, int height, const std::uint8_t* alpha = nullptr,
                int alpha_threshold = 0, const std::vector<std::uint8_t>& saliency = {});

// Coherence: mean distance (px) that the closeups present in both layouts
// moved between `before` and `after`, matched by id where both ids are >= 0,
// else by index. 0 when none match.
double mean_displacement(const std::vector<Item>& before, const std::vector<Item>& after);

}  // namespace closeup::layout
