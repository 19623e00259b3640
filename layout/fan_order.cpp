#include "layout/fan_order.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <limits>

#include "layout/fan.h"
#include "layout/neighbour_grid.h"

namespace closeup::layout::detail {

int crossing_pairs(const std::vector<Outline>& o, const std::vector<glm::dvec2>& anchors) {
  std::vector<Fan> fans(o.size());
  for (std::size_t i = 0; i < o.size(); ++i) fans[i] = fan_for(o[i], anchors[i]);
  int count = 0;
  for (std::size_t i = 0; i < fans.size(); ++i)
    for (std::size_t j = i + 1; j < fans.size(); ++j) count += fans_cross(fans[i], fans[j]) ? 1 : 0;
  return count;
}

int uncross_fans(std::vector<Outline>& o, const std::vector<glm::dvec2>& anchors,
                 const std::vector<bool>& swappable, int max_swaps) {
  const std::size_t n = o.size();
  std::vector<Fan> fans(n);
  for (std::size_t i = 0; i < n; ++i) fans[i] = fan_for(o[i], anchors[i]);
  // Crossings of fan i (given as fan f) with every fan but i and skip.
  auto crossings_of = [&](std::size_t i, const Fan& f, std::size_t skip) {
    int c = 0;
    for (std::size_t k = 0; k < n; ++k)
      if (k != i && k != skip) c += fans_cross(f, fans[k]) ? 1 : 0;
    return c;
  };
  int swaps = 0;
  for (bool improved = true; improved && swaps < max_swaps;) {
    improved = false;
    for (std::size_t i = 0; i < n && swaps < max_swaps; ++i) {
      if (!swappable[i]) continue;
      for (std::size_t j = i + 1; j < n && swaps < max_swaps; ++j) {
        if (!swappable[j] || !fans_cross(fans[i], fans[j])) continue;
        Outline oi = o[i], oj = o[j];
        std::swap(oi.center_px, oj.center_px);
        const Fan fi = fan_for(oi, anchors[i]), fj = fan_for(oj, anchors[j]);
        // The pair's own crossing (1 before) plus its crossings with the rest.
        const int before = 1 + crossings_of(i, fans[i], j) + crossings_of(j, fans[j], i);
        const int after = (fans_cross(fi, fj) ? 1 : 0) + crossings_of(i, fi, j) + crossings_of(j, fj, i);
        if (after >= before) continue;
        o[i].center_px = oi.center_px;
        o[j].center_px = oj.center_px;
        fans[i] = fi;
        fans[j] = fj;
        ++swaps;
        improved = true;
      }
    }
  }
  return swaps;
}

namespace {

constexpr int kMoveCandidates = 240;                   // spiral points tried per closeup, size and round
constexpr double kMoveScales[] = {1.0, 0.85, 0.7, 0.55};     // sizes tried, largest first

// Bounding boxes of fans, to skip the exact test for fans far apart.
struct FanBox {
  glm::dvec2 lo, hi;
};
FanBox box_of(const Fan& f) {
  return {glm::min(f.anchor_px, glm::min(f.p0, f.p1)), glm::max(f.anchor_px, glm::max(f.p0, f.p1))};
}
bool boxes_meet(const FanBox& a, const FanBox& b) {
  return a.lo.x <= b.hi.x && b.lo.x <= a.hi.x && a.lo.y <= b.hi.y && b.lo.y <= a.hi.y;
}

}  // namespace

int move_off_crossings(std::vector<Outline>& o, const std::vector<glm::dvec2>& anchors,
                       const std::vector<bool>& movable, const std::vector<glm::dvec2>& hull, int w, int h,
                       double margin_px, double reach_radii, int max_rounds, long max_tests) {
  const std::size_t n = o.size();
  std::vector<Fan> fans(n);
  std::vector<FanBox> boxes(n);
  for (std::size_t i = 0; i < n; ++i) {
    fans[i] = fan_for(o[i], anchors[i]);
    boxes[i] = box_of(fans[i]);
  }
  // Crossings of fan f (closeup i's, boxed b) with every other fan, counted
  // up to `limit` (a candidate that reaches it cannot win).
  auto crossings_of = [&](std::size_t i, const Fan& f, const FanBox& b, int limit = INT_MAX) {
    int c = 0;
    for (std::size_t k = 0; k < n && c < limit; ++k)
      if (k != i && boxes_meet(b, boxes[k])) c += fans_cross(f, fans[k]) ? 1 : 0;
    return c;
  };
  NeighbourGrid grid;
  std::vector<std::size_t> near;
  int moves = 0;
  long tested = 0;
  for (int round = 0; round < max_rounds; ++round) {
    std::vector<int> count(n, 0);
    for (std::size_t i = 0; i < n; ++i) count[i] = crossings_of(i, fans[i], boxes[i]);
    std::vector<std::size_t> order;
    for (std::size_t i = 0; i < n; ++i)
      if (movable[i] && count[i] > 0) order.push_back(i);
    if (order.empty()) break;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return count[a] > count[b]; });
    grid.build(o, margin_px);
    bool moved = false;
    for (const std::size_t i : order) {
      const int now = crossings_of(i, fans[i], boxes[i]);
      if (now == 0) continue;
      const glm::dvec2 he = half_extent(o[i]);
      const double size = std::max({he.x, he.y, 1.0});
      const double step = reach_radii * size / std::sqrt(double(kMoveCandidates));
      int best = now;
      Outline best_at = o[i];
      for (const double size_scale : kMoveScales)
      for (int k = size_scale < 1.0 ? 0 : 1; k <= kMoveCandidates && best > 0; ++k) {
        const double rad = step * std::sqrt(double(k));
        Outline cand = o[i];
        layout::scale(cand, size_scale);
        cand.center_px += rad * golden_direction(k);
        // Cheapest tests first: the image, the other closeups, the fans,
        // the silhouette (a few dozen edges) last.
        if (gap_to_image(cand, w, h).distance_px < 0.0) continue;
        grid.near(cand, near, i);
        bool free = true;
        for (const std::size_t j : near) free = free && gap_between(cand, o[j]).distance_px >= margin_px;
        if (!free) continue;
        if (tested++ >= max_tests) break;
        const Fan f = fan_for(cand, anchors[i]);
        const int c = crossings_of(i, f, box_of(f), best);
        if (c < best && (hull.empty() || gap_to_convex(cand, hull).distance_px >= 0.0)) {
          best = c;
          best_at = cand;
        }
      }
      if (best < now) {
        o[i] = best_at;
        fans[i] = fan_for(o[i], anchors[i]);
        boxes[i] = box_of(fans[i]);
        grid.build(o, margin_px);
        ++moves;
        moved = true;
      }
    }
    if (!moved || tested >= max_tests) break;
  }
  return moves;
}

}  // namespace closeup::layout::detail
