#include "layout/saliency.h"

#include <algorithm>
#include <cmath>

#include "layout/fan.h"

namespace closeup::layout {

SaliencyCost::SaliencyCost(const std::vector<std::uint8_t>& intensity, int width, int height,
                           const std::vector<ShownDisc>& shown) {
  if (width <= 0 || height <= 0 || intensity.size() != std::size_t(width) * std::size_t(height)) return;
  w_ = width;
  h_ = height;
  std::vector<int> cost(intensity.size());
  for (std::size_t i = 0; i < cost.size(); ++i) cost[i] = std::max(0, int(intensity[i]) - kSalientLevel);
  for (const ShownDisc& d : shown) {
    const int y0 = std::max(0, int(std::floor(d.center_px.y - d.radius_px))),
              y1 = std::min(h_ - 1, int(std::ceil(d.center_px.y + d.radius_px)));
    const int x0 = std::max(0, int(std::floor(d.center_px.x - d.radius_px))),
              x1 = std::min(w_ - 1, int(std::ceil(d.center_px.x + d.radius_px)));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x)
        if (glm::distance(glm::dvec2(x + 0.5, y + 0.5), d.center_px) < d.radius_px) cost[std::size_t(y) * w_ + x] = 0;
  }
  rows_.assign(std::size_t(h_) * (w_ + 1), 0.0);
  counts_.assign(std::size_t(h_) * (w_ + 1), 0);
  for (int y = 0; y < h_; ++y) {
    const std::size_t row = std::size_t(y) * (w_ + 1);
    for (int x = 0; x < w_; ++x) {
      const int c = cost[std::size_t(y) * w_ + x];
      rows_[row + x + 1] = rows_[row + x] + c;
      counts_[row + x + 1] = counts_[row + x] + (c > 0 ? 1 : 0);
    }
  }
}

// Calls f(row offset, x0, x1) for each image row the outline covers, with
// [x0, x1) the pixels of that row whose centres lie inside it.
template <class F>
void SaliencyCost::rows_of(const Outline& o, F&& f) const {
  const glm::dvec2 he = half_extent(o), m = o.center_px;
  const int y0 = std::max(0, int(std::ceil(m.y - he.y - 0.5))), y1 = std::min(h_, int(std::ceil(m.y + he.y - 0.5)));
  for (int y = y0; y < y1; ++y) {
    const double half = row_half_width(o, y + 0.5);
    if (half < 0.0) continue;
    const int x0 = std::clamp(int(std::ceil(m.x - half - 0.5)), 0, w_);
    const int x1 = std::clamp(int(std::ceil(m.x + half - 0.5)), 0, w_);
    if (x1 > x0) f(std::size_t(y) * (w_ + 1), x0, x1);
  }
}

double SaliencyCost::hidden(const Outline& o) const {
  double sum = 0.0;
  if (!empty()) rows_of(o, [&](std::size_t row, int x0, int x1) { sum += rows_[row + x1] - rows_[row + x0]; });
  return sum;
}

long SaliencyCost::hidden_pixels(const Outline& o) const {
  long n = 0;
  if (!empty()) rows_of(o, [&](std::size_t row, int x0, int x1) { n += counts_[row + x1] - counts_[row + x0]; });
  return n;
}

std::vector<ShownDisc> shown_discs(const std::vector<Item>& items) {
  std::vector<ShownDisc> d;
  for (const Item& it : items)
    if (it.shows_radius_px > 0.0) d.push_back({it.anchor_px, it.shows_radius_px});
  return d;
}

}  // namespace closeup::layout

namespace closeup::layout::detail {

namespace {
constexpr int kCandidates = 240;                       // spiral points per size
constexpr double kScales[] = {1.0, 0.85, 0.7, 0.55};   // sizes tried, largest first
}  // namespace

int move_off_salient(std::vector<Outline>& o, const std::vector<glm::dvec2>& anchors,
                     const std::vector<bool>& movable, const SaliencyCost& cost, int w, int h, double margin_px,
                     double reach_radii) {
  const std::size_t n = o.size();
  if (cost.empty()) return 0;
  std::vector<Fan> fans(n);
  for (std::size_t i = 0; i < n; ++i) fans[i] = fan_for(o[i], anchors[i]);
  auto crossings_of = [&](std::size_t i, const Fan& f) {
    int c = 0;
    for (std::size_t k = 0; k < n; ++k) c += k != i && fans_cross(f, fans[k]) ? 1 : 0;
    return c;
  };
  std::vector<double> hidden(n, 0.0);
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < n; ++i) {
    hidden[i] = cost.hidden(o[i]);
    if (movable[i] && hidden[i] > 0.0) order.push_back(i);
  }
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return hidden[a] > hidden[b]; });
  int moves = 0;
  for (const std::size_t i : order) {
    const int crossings = crossings_of(i, fans[i]);
    const glm::dvec2 he = half_extent(o[i]);
    const double size = std::max({he.x, he.y, 1.0});
    const double step = reach_radii * size / std::sqrt(double(kCandidates));
    double best = hidden[i];
    Outline best_at = o[i];
    for (const double s : kScales) {
      for (int k = s < 1.0 ? 0 : 1; k <= kCandidates && best > 0.0; ++k) {
        const double rad = step * std::sqrt(double(k));
        Outline cand = o[i];
        scale(cand, s);
        cand.center_px += rad * golden_direction(k);
        if (gap_to_image(cand, w, h).distance_px < 0.0) continue;
        const double c = cost.hidden(cand);
        if (c >= best) continue;
        bool free = true;
        for (std::size_t j = 0; j < n && free; ++j) free = j == i || gap_between(cand, o[j]).distance_px >= margin_px;
        if (!free || crossings_of(i, fan_for(cand, anchors[i])) > crossings) continue;
        best = c;
        best_at = cand;
      }
      if (best <= 0.0) break;
    }
    if (best < hidden[i]) {
      o[i] = best_at;
      fans[i] = fan_for(o[i], anchors[i]);
      ++moves;
    }
  }
  return moves;
}

}  // namespace closeup::layout::detail
