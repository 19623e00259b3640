#include "layout/quality.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "layout/fan.h"
#include "layout/saliency.h"

namespace closeup::layout {

Quality measure(const std::vector<Item>& items, int width, int height, const std::uint8_t* alpha,
                int alpha_threshold, const std::vector<std::uint8_t>& saliency) {
  Quality q;
  const std::size_t n = items.size();
  std::vector<Outline> o(n);
  for (std::size_t i = 0; i < n; ++i) o[i] = outline_of(items[i]);
  q.min_gap_px = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      q.min_gap_px = std::min(q.min_gap_px, gap_between(o[i], o[j]).distance_px);
      q.overlap_area_px2 += overlap_area(o[i], o[j]);
    }
  for (std::size_t i = 0; i < n; ++i) {
    if (gap_to_image(o[i], width, height).distance_px < -1e-9) ++q.outside_image;
    const double d = glm::distance(items[i].anchor_px, items[i].center_px);
    q.mean_anchor_distance_px += d;
    q.max_anchor_distance_px = std::max(q.max_anchor_distance_px, d);
  }
  if (n > 0) q.mean_anchor_distance_px /= double(n);
  std::vector<Fan> fans(n);
  for (std::size_t i = 0; i < n; ++i) fans[i] = fan_for(o[i], items[i].anchor_px);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) q.crossing_fans += fans_cross(fans[i], fans[j]) ? 1 : 0;

  q.foreground_fraction = std::numeric_limits<double>::quiet_NaN();
  if (alpha) {
    if (width <= 0 || height <= 0) throw std::invalid_argument("layout: measure: empty alpha mask");
    std::size_t inside = 0, fg = 0;
    for (std::size_t i = 0; i < n; ++i) {
      // Closeups do not overlap, so counting per closeup counts each pixel once.
      const glm::dvec2 h = half_extent(o[i]);
      const int x0 = std::max(0, int(std::floor(o[i].center_px.x - h.x)));
      const int x1 = std::min(width - 1, int(std::ceil(o[i].center_px.x + h.x)));
      const int y0 = std::max(0, int(std::floor(o[i].center_px.y - h.y)));
      const int y1 = std::min(height - 1, int(std::ceil(o[i].center_px.y + h.y)));
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x)
          if (signed_distance(o[i], {x + 0.5, y + 0.5}) < 0.0) {
            ++inside;
            if (alpha[std::size_t(y) * width + x] > alpha_threshold) ++fg;
          }
    }
    if (inside > 0) q.foreground_fraction = double(fg) / double(inside);
  }
  const SaliencyCost cost(saliency, width, height, shown_discs(items));
  for (std::size_t i = 0; i < n; ++i) q.salient_hidden_px += cost.hidden_pixels(o[i]);
  return q;
}

Quality measure(const Result& r, int width, int height, const std::uint8_t* alpha, int alpha_threshold,
                const std::vector<std::uint8_t>& saliency) {
  Quality q = measure(r.items, width, height, alpha, alpha_threshold, saliency);
  q.layout_ms = r.ms;
  return q;
}

double mean_displacement(const std::vector<Item>& before, const std::vector<Item>& after) {
  double sum = 0.0;
  int count = 0;
  for (std::size_t a = 0; a < after.size(); ++a) {
    const Item* match = nullptr;
    if (after[a].id >= 0) {
      for (const Item& b : before)
        if (b.id == after[a].id) match = &b;
    } else if (a < before.size() && before[a].id < 0) {
      match = &before[a];
    }
    if (!match) continue;
    sum += glm::distance(match->center_px, after[a].center_px);
    ++count;
  }
  return count > 0 ? sum / count : 0.0;
}

}  // namespace closeup::layout
