#include "layout/fan_order.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <limits>

#include "layout/fan.h"
#include "layout/neighbour_grid.h"

namespace closeup::layout::detail {

namespace {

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
  std::vector<FanBox> boxes(n);
  for (std::size_t i = 0; i < n; ++i) {
    fans[i] = fan_for(o[i], anchors[i]);
    boxes[i] = box_of(fans[i]);
  }
  // Crossings of fan i (given as fan f) with every fan but i and skip; fans
  // whose boxes do not meet cannot cross, so only those that meet are tested.
  auto crossings_of = [&](std::size_t i, const Fan& f, std::size_t skip) {
    const FanBox b = box_of(f);
    int c = 0;
    for (std::size_t k = 0; k < n; ++k)
      if (k != i && k != skip && boxes_meet(b, boxes[k])) c += fans_cross(f, fans[k]) ? 1 : 0;
    return c;
  };
  int swaps = 0;
  for (bool improved = true; improved && swaps < max_swaps;) {
    improved = false;
    for (std::size_t i = 0; i < n && swaps < max_swaps; ++i) {
      if (!swappable[i]) continue;
      for (std::size_t j = i + 1; j < n && swaps < max_swaps; ++j) {
        if (!swappable[j] || !boxes_meet(boxes[i], boxes[j]) || !fans_cross(fans[i], fans[j])) continue;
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
        boxes[i] = box_of(fi);
        boxes[j] = box_of(fj);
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

FanBox join(const FanBox& a, const FanBox& b) { return FanBox{glm::min(a.lo, b.lo), glm::max(a.hi, b.hi)}; }

// The fans and boxes of every closeup, and where one closeup may move.
struct FanSearch {
  const std::vector<Outline>& o;
  const std::vector<glm::dvec2>& hull;
  int w, h;
  double margin_px;
  std::vector<Fan> fans;
  std::vector<FanBox> boxes;
  NeighbourGrid grid;
  std::vector<std::size_t> near;
  // The fans (ascending) whose boxes meet the box that every candidate fan
  // of the moving closeup lies in.
  std::vector<std::size_t> reach;

  // Crossings of fan f (closeup i's, boxed b) with every other fan, counted
  // up to `limit` (a candidate that reaches it cannot win).
  int crossings_of(std::size_t i, const Fan& f, const FanBox& b, int limit = INT_MAX) const {
    int c = 0;
    for (std::size_t k = 0; k < fans.size() && c < limit; ++k)
      if (k != i && boxes_meet(b, boxes[k])) c += fans_cross(f, fans[k]) ? 1 : 0;
    return c;
  }
  // The same count over `reach` only.
  int crossings_in_reach(const Fan& f, const FanBox& b, int limit) const {
    int c = 0;
    for (std::size_t r = 0; r < reach.size() && c < limit; ++r)
      if (boxes_meet(b, boxes[reach[r]])) c += fans_cross(f, fans[reach[r]]) ? 1 : 0;
    return c;
  }
  FanBox outline_box(const Outline& c) const {
    const glm::dvec2 e = half_extent(c) + glm::dvec2(margin_px);
    return FanBox{c.center_px - e, c.center_px + e};
  }
  // The spiral's free spots for closeup i (at each of kMoveScales): the one
  // whose fan crosses fewest, below `best`, into best_at; counts the tests.
  int best_spot(std::size_t i, glm::dvec2 anchor, double step, int best, Outline& best_at, long& tested,
                long max_tests) {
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
        const Fan f = fan_for(cand, anchor);
        const int c = crossings_in_reach(f, box_of(f), best);
        if (c < best && (hull.empty() || gap_to_convex(cand, hull).distance_px >= 0.0)) {
          best = c;
          best_at = cand;
        }
      }
    return best;
  }
};

}  // namespace

int move_off_crossings(std::vector<Outline>& o, const std::vector<glm::dvec2>& anchors,
                       const std::vector<bool>& movable, const std::vector<glm::dvec2>& hull, int w, int h,
                       double margin_px, double reach_radii, int max_rounds, long max_tests) {
  const std::size_t n = o.size();
  FanSearch fs{o, hull, w, h, margin_px, std::vector<Fan>(n), std::vector<FanBox>(n), {}, {}, {}};
  std::vector<Fan>& fans = fs.fans;
  std::vector<FanBox>& boxes = fs.boxes;
  for (std::size_t i = 0; i < n; ++i) {
    fans[i] = fan_for(o[i], anchors[i]);
    boxes[i] = box_of(fans[i]);
  }
  int moves = 0;
  long tested = 0;
  // A search that found nothing finds nothing again while no closeup moves
  // within its reach: each move leaves the box around where the moved
  // closeup and its fan were and are, and a closeup whose last search
  // failed (after `changed` moves, spending `spent` tests) is searched again
  // only when a later move's box meets the box its search depends on, or
  // when the tests left might not cover a repeat. The result is the same.
  std::vector<FanBox> changed;
  constexpr std::size_t kNever = SIZE_MAX;
  std::vector<std::size_t> failed_after(n, kNever);
  std::vector<long> spent(n, 0);
  for (int round = 0; round < max_rounds; ++round) {
    std::vector<int> count(n, 0);
    for (std::size_t i = 0; i < n; ++i) count[i] = fs.crossings_of(i, fans[i], boxes[i]);
    std::vector<std::size_t> order;
    for (std::size_t i = 0; i < n; ++i)
      if (movable[i] && count[i] > 0) order.push_back(i);
    if (order.empty()) break;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return count[a] > count[b]; });
    fs.grid.build(o, margin_px);
    bool moved = false;
    for (const std::size_t i : order) {
      const int now = fs.crossings_of(i, fans[i], boxes[i]);
      if (now == 0) continue;
      const glm::dvec2 he = half_extent(o[i]);
      const double size = std::max({he.x, he.y, 1.0});
      const double step = reach_radii * size / std::sqrt(double(kMoveCandidates));
      Outline best_at = o[i];
      // Candidates lie within reach_radii sizes of the centre, at most this size.
      const glm::dvec2 extent = glm::dvec2(reach_radii * size + 1.0) + he;
      const FanBox all{glm::min(anchors[i], o[i].center_px - extent), glm::max(anchors[i], o[i].center_px + extent)};
      const FanBox depends{all.lo - glm::dvec2(margin_px), all.hi + glm::dvec2(margin_px)};
      if (failed_after[i] != kNever && tested + spent[i] < max_tests &&
          std::none_of(changed.begin() + long(failed_after[i]), changed.end(),
                       [&](const FanBox& b) { return boxes_meet(b, depends); })) {
        tested += spent[i];
        continue;
      }
      const long tested_before = tested;
      fs.reach.clear();
      for (std::size_t k = 0; k < n; ++k)
        if (k != i && boxes_meet(all, boxes[k])) fs.reach.push_back(k);
      const int best = fs.best_spot(i, anchors[i], step, now, best_at, tested, max_tests);
      if (best < now) {
        const FanBox was = join(boxes[i], fs.outline_box(o[i]));
        o[i] = best_at;
        fans[i] = fan_for(o[i], anchors[i]);
        boxes[i] = box_of(fans[i]);
        changed.push_back(join(was, join(boxes[i], fs.outline_box(o[i]))));
        failed_after[i] = kNever;
        fs.grid.build(o, margin_px);
        ++moves;
        moved = true;
      } else {
        failed_after[i] = changed.size();
        spent[i] = tested - tested_before;
      }
    }
    if (!moved || tested >= max_tests) break;
  }
  return moves;
}

}  // namespace closeup::layout::detail
