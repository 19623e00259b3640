#include "layout/fan_order.h"

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <limits>
#include <set>
#include <utility>

#include "layout/fan.h"

namespace closeup::layout::detail {

namespace {

// Every closeup's fan and its box, and whether two fans cross now
// (boxes_meet and fans_cross: fans whose boxes do not meet cannot cross),
// remembered until either changes.
struct FanSet {
  FanSet(const std::vector<Outline>& o, const std::vector<glm::dvec2>& anchors)
      : fans(o.size()), boxes(o.size()), crossing_(o.size() * o.size(), kUnknown) {
    for (std::size_t i = 0; i < o.size(); ++i) {
      fans[i] = fan_for(o[i], anchors[i]);
      boxes[i] = box_of(fans[i]);
    }
  }
  bool crosses(std::size_t i, std::size_t j) {
    signed char& c = crossing_[i * fans.size() + j];
    if (c == kUnknown) {
      c = boxes_meet(boxes[i], boxes[j]) && fans_cross(fans[i], fans[j]) ? 1 : 0;
      crossing_[j * fans.size() + i] = c;
    }
    return c != 0;
  }
  // Crossings of closeup i's fan with every other fan but `skip`'s.
  int crossings_now(std::size_t i, std::size_t skip = SIZE_MAX) {
    int c = 0;
    for (std::size_t k = 0; k < fans.size(); ++k)
      if (k != i && k != skip) c += crosses(i, k) ? 1 : 0;
    return c;
  }
  // Crossings of fan f (closeup i's, boxed b, not its fan now) with every
  // other fan but `skip`'s, counted up to `limit`.
  int crossings_of(std::size_t i, const Fan& f, const FanBox& b, std::size_t skip, int limit) const {
    int c = 0;
    for (std::size_t k = 0; k < fans.size() && c < limit; ++k)
      if (k != i && k != skip && boxes_meet(b, boxes[k])) c += fans_cross(f, fans[k]) ? 1 : 0;
    return c;
  }
  // Closeup k's fan becomes f; hide_fan: k has no fan while it is placed again.
  void set_fan(std::size_t k, const Fan& f) {
    fans[k] = f;
    boxes[k] = box_of(f);
    forget(k);
  }
  void hide_fan(std::size_t k) {
    fans[k] = Fan{};
    forget(k);
  }

  std::vector<Fan> fans;
  std::vector<FanBox> boxes;
  static constexpr signed char kUnknown = -1;

 private:
  void forget(std::size_t k) {
    const std::size_t n = fans.size();
    std::fill(crossing_.begin() + long(k * n), crossing_.begin() + long(k * n + n), kUnknown);
    for (std::size_t m = 0; m < n; ++m) crossing_[m * n + k] = kUnknown;
  }
  std::vector<signed char> crossing_;  // n x n
};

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
  FanSet fs(o, anchors);
  int swaps = 0;
  for (bool improved = true; improved && swaps < max_swaps;) {
    improved = false;
    for (std::size_t i = 0; i < n && swaps < max_swaps; ++i) {
      if (!swappable[i]) continue;
      for (std::size_t j = i + 1; j < n && swaps < max_swaps; ++j) {
        if (!swappable[j] || !fs.crosses(i, j)) continue;
        Outline oi = o[i], oj = o[j];
        std::swap(oi.center_px, oj.center_px);
        const Fan fi = fan_for(oi, anchors[i]), fj = fan_for(oj, anchors[j]);
        // The pair's own crossing (1 before) plus its crossings with the rest.
        const int before = 1 + fs.crossings_now(i, j) + fs.crossings_now(j, i);
        int after = fans_cross(fi, fj) ? 1 : 0;
        after += fs.crossings_of(i, fi, box_of(fi), j, before - after);
        after += fs.crossings_of(j, fj, box_of(fj), i, before - after);
        if (after >= before) continue;
        o[i].center_px = oi.center_px;
        o[j].center_px = oj.center_px;
        fs.set_fan(i, fi);
        fs.set_fan(j, fj);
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
constexpr int kSwapCandidates = 24;                    // spiral points tried per closeup and size of a swap
constexpr double kUntangleReachRadii = 8.0;            // a crossing pair placed again: this many sizes out
constexpr long kUntangleTests = 30000;                 // ... counting crossings at no more than this many spots
constexpr int kPairSpots = 12;                         // ... trying this many spots for the one placed first

FanBox join(const FanBox& a, const FanBox& b) { return FanBox{glm::min(a.lo, b.lo), glm::max(a.hi, b.hi)}; }

// The silhouette's signed distance at the centres of kDepthCell-px cells,
// so that most candidates are decided without the exact test: a centre
// inside the silhouette overlaps it, and an outline whose farthest point
// from its centre is nearer than the centre's distance clears it (the
// distance changes by at most the cell's half diagonal within a cell).
constexpr int kDepthCell = 32;
class HullDepth {
 public:
  HullDepth(const std::vector<glm::dvec2>& hull, int w, int h) : hull_(hull), w_(w), h_(h) {}
  bool off(const Outline& c) {
    if (hull_.empty()) return true;
    const double d = cell_depth(c);
    if (d + kSlack < 0.0) return false;
    const glm::dvec2 he = half_extent(c);
    const double far = c.shape == Shape::Circle ? c.radius_px : glm::length(he);
    if (d - kSlack >= far) return true;
    return gap_to_convex(c, hull_).distance_px >= 0.0;
  }
  // The cheap half of !off: the centre lies deep inside the silhouette.
  bool surely_on(const Outline& c) { return !hull_.empty() && cell_depth(c) + kSlack < 0.0; }

 private:
  void build() {
    nx_ = (w_ + kDepthCell - 1) / kDepthCell;
    ny_ = (h_ + kDepthCell - 1) / kDepthCell;
    depth_.resize(std::size_t(nx_) * ny_);
    for (int y = 0; y < ny_; ++y)
      for (int x = 0; x < nx_; ++x)
        depth_[std::size_t(y) * nx_ + x] =
            distance_to_convex(hull_, (glm::dvec2(x, y) + 0.5) * double(kDepthCell)).distance_px;
  }
  static constexpr double kSlack = 0.7072 * kDepthCell;
  // The depth at the centre's cell; NaN (no decision) outside the grid.
  double cell_depth(const Outline& c) {
    if (depth_.empty()) build();
    const glm::dvec2 m = c.center_px / double(kDepthCell);
    const int cx = int(std::floor(m.x)), cy = int(std::floor(m.y));
    if (cx >= 0 && cy >= 0 && cx < nx_ && cy < ny_) return depth_[std::size_t(cy) * nx_ + cx];
    return std::numeric_limits<double>::quiet_NaN();
  }
  const std::vector<glm::dvec2>& hull_;
  int w_, h_, nx_ = 0, ny_ = 0;
  std::vector<double> depth_;
};

// Where the closeups stand, for the free-spot tests: a uniform grid over
// the image, each closeup listed in the cells that its box, grown by
// margin / 2, covers. Two outlines closer than the margin have grown boxes
// that share a cell, so a spot's test looks only at the closeups in its
// cells. Kept up to date as single closeups move or leave, instead of
// rebuilt over all of them.
class Occupancy {
 public:
  Occupancy(const std::vector<Outline>& o, int w, int h, double margin) : half_margin_(0.5 * std::max(margin, 0.0)) {
    // Cells about the median closeup's grown size: a closeup covers one to
    // four cells, a spot's test a few dozen closeups at most.
    std::vector<double> sizes;
    for (const Outline& c : o) sizes.push_back(2.0 * (std::max(half_extent(c).x, half_extent(c).y) + half_margin_));
    double cell = 1.0;
    if (!sizes.empty()) {
      std::nth_element(sizes.begin(), sizes.begin() + long(sizes.size() / 2), sizes.end());
      cell = sizes[sizes.size() / 2];
    }
    cell_ = std::max({cell, 1.0, std::max(w, h) / 256.0});
    nx_ = std::max(1, int(std::ceil(w / cell_)));
    ny_ = std::max(1, int(std::ceil(h / cell_)));
    cells_.resize(std::size_t(nx_) * std::size_t(ny_));
    at_.assign(o.size(), Box{1, 0, 0, 0});
    seen_.assign(o.size(), 0);
    for (std::size_t i = 0; i < o.size(); ++i) insert(i, o[i]);
  }
  // Lists closeup i (not listed) standing at `c`.
  void insert(std::size_t i, const Outline& c) {
    at_[i] = cells_of(c);
    const Box& b = at_[i];
    for (int y = b.y0; y <= b.y1; ++y)
      for (int x = b.x0; x <= b.x1; ++x) cells_[std::size_t(y) * nx_ + x].push_back(std::uint32_t(i));
  }
  // Unlists closeup i (when listed).
  void remove(std::size_t i) {
    const Box& b = at_[i];
    for (int y = b.y0; y <= b.y1; ++y)
      for (int x = b.x0; x <= b.x1; ++x) {
        std::vector<std::uint32_t>& cell = cells_[std::size_t(y) * nx_ + x];
        cell.erase(std::find(cell.begin(), cell.end(), std::uint32_t(i)));
      }
    at_[i] = Box{1, 0, 0, 0};
  }
  void move(std::size_t i, const Outline& c) {
    remove(i);
    insert(i, c);
  }
  // True when hit(j) holds for a listed closeup j in q's cells (each asked
  // at most once).
  template <class Hit>
  bool any_near(const Outline& q, Hit&& hit) const {
    if (++query_ == 0) {  // the stamp wrapped: forget every earlier query
      std::fill(seen_.begin(), seen_.end(), 0);
      query_ = 1;
    }
    const Box b = cells_of(q);
    for (int y = b.y0; y <= b.y1; ++y)
      for (int x = b.x0; x <= b.x1; ++x)
        for (const std::uint32_t j : cells_[std::size_t(y) * nx_ + x]) {
          if (seen_[j] == query_) continue;
          seen_[j] = query_;
          if (hit(std::size_t(j))) return true;
        }
    return false;
  }

 private:
  struct Box {
    int x0, y0, x1, y1;  // cells covered, inclusive; x0 > x1 when not listed
  };
  Box cells_of(const Outline& c) const {
    const glm::dvec2 e = half_extent(c) + half_margin_;
    auto cell = [&](double v, int cells) {
      const double k = std::floor(v / cell_);
      return int(std::clamp(std::isnan(k) ? 0.0 : k, 0.0, double(cells - 1)));
    };
    return Box{cell(c.center_px.x - e.x, nx_), cell(c.center_px.y - e.y, ny_), cell(c.center_px.x + e.x, nx_),
               cell(c.center_px.y + e.y, ny_)};
  }
  double half_margin_, cell_ = 1.0;
  int nx_ = 1, ny_ = 1;
  std::vector<std::vector<std::uint32_t>> cells_;
  std::vector<Box> at_;
  mutable std::vector<std::uint32_t> seen_;
  mutable std::uint32_t query_ = 0;
};

// A fan (index k) as seen from the anchor A of a closeup that moves: a
// leader edge from A (direction d, length l) crosses the fan's edges only
// where it enters the fan's triangle, so only when d lies in the cone from
// A over the triangle and l exceeds the triangle's distance from A. A
// conservative test (a relative 1e-9 of slack, far above rounding), so that
// the exact fans_cross decides every pair it lets through as before.
struct SeenFan {
  SeenFan(std::size_t index, const Fan& f, glm::dvec2 A) : k(index) {
    const glm::dvec2 v[3] = {f.anchor_px - A, f.p0 - A, f.p1 - A};
    near = fan_signed_distance(f, A);
    // The cone's bounding directions: the vertex that has the others on
    // its left, the one that has them on its right. A inside the triangle
    // (or nearly: no such vertex) sees it all round.
    int lo_at = -1, hi_at = -1;
    for (int m = 0; m < 3; ++m) {
      const glm::dvec2 a = v[(m + 1) % 3], b = v[(m + 2) % 3];
      if (cross(v[m], a) >= 0.0 && cross(v[m], b) >= 0.0) lo_at = m;
      if (cross(a, v[m]) >= 0.0 && cross(b, v[m]) >= 0.0) hi_at = m;
    }
    around = !(near > 0.0) || lo_at < 0 || hi_at < 0 || lo_at == hi_at;
    if (around) return;
    lo = v[lo_at];
    hi = v[hi_at];
    lo_len = glm::length(lo);
    hi_len = glm::length(hi);
  }
  bool may_meet(glm::dvec2 d, double l) const {
    if (around) return true;
    constexpr double kSlack = 1e-9;
    return l * (1.0 + kSlack) + kSlack >= near && cross(lo, d) >= -kSlack * lo_len * l &&
           cross(d, hi) >= -kSlack * hi_len * l;
  }
  static double cross(glm::dvec2 a, glm::dvec2 b) { return a.x * b.y - a.y * b.x; }
  std::size_t k;
  bool around = true;
  double near = 0.0, lo_len = 0.0, hi_len = 0.0;
  glm::dvec2 lo{0.0}, hi{0.0};
};

// The fans and boxes of every closeup, and where one closeup may move.
struct FanSearch : FanSet {
  FanSearch(std::vector<Outline>& outlines, const std::vector<glm::dvec2>& anchors,
            const std::vector<glm::dvec2>& silhouette, int width, int height, double margin)
      : FanSet(outlines, anchors), o(outlines), hull(silhouette), w(width), h(height), margin_px(margin),
        occupied(o, w, h, margin) {}
  std::vector<Outline>& o;
  const std::vector<glm::dvec2>& hull;
  int w, h;
  double margin_px;
  Occupancy occupied;  // where the closeups stand (those being placed again left out)
  // The fans (ascending) whose boxes meet the box that every candidate fan
  // of the moving closeup lies in, as seen from its anchor.
  std::vector<SeenFan> reach, reach_other;
  HullDepth depth{hull, w, h};

  // Whether closeup i may stand at `cand` as far as the image and the other
  // closeups (but `skip`) go: inside the image, margin_px off the others.
  bool free_of_closeups(std::size_t i, const Outline& cand, std::size_t skip = SIZE_MAX) {
    // gap_to_image(cand, w, h).distance_px < 0, the four sides' gaps.
    const glm::dvec2 he = half_extent(cand), c = cand.center_px;
    if (c.x - he.x < 0.0 || w - c.x - he.x < 0.0 || c.y - he.y < 0.0 || h - c.y - he.y < 0.0) return false;
    return !occupied.any_near(cand, [&](std::size_t j) {
      return j != i && j != skip && gap_between(cand, o[j]).distance_px < margin_px;
    });
  }
  bool off_hull(const Outline& cand) { return depth.off(cand); }
  // The first spot of a short spiral around `at` (out to half closeup i's
  // size) where closeup i, scaled by size_scale, is free of the image
  // border, the silhouette and the other closeups but `skip`, and
  // margin_px off `also` (when given).
  bool spot_near(std::size_t i, glm::dvec2 at, double size_scale, std::size_t skip, const Outline* also,
                 Outline& out) {
    Outline cand = o[i];
    layout::scale(cand, size_scale);
    const glm::dvec2 he = half_extent(cand);
    const double step = 0.5 * std::max({he.x, he.y, 1.0}) / std::sqrt(double(kSwapCandidates));
    for (int k = 0; k <= kSwapCandidates; ++k) {
      cand.center_px = at + step * std::sqrt(double(k)) * golden_direction(k);
      if (!free_of_closeups(i, cand, skip)) continue;
      if (also && gap_between(cand, *also).distance_px < margin_px) continue;
      if (!off_hull(cand)) continue;
      out = cand;
      return true;
    }
    return false;
  }
  // Closeups i and j, whose fans cross, trade places (each near the
  // other's centre, at the largest of kMoveScales that fits) when that
  // lowers the crossings of the two; true when they did.
  // The box that closeup i's fans from `anchor` lie in when spot_near
  // puts it near `at` (at any size, a pixel to spare).
  FanBox spot_box(std::size_t i, glm::dvec2 anchor, glm::dvec2 at) const {
    const glm::dvec2 he = half_extent(o[i]);
    const glm::dvec2 e = he + glm::dvec2(0.5 * std::max({he.x, he.y, 1.0}) + 1.0);
    return FanBox{glm::min(anchor, at - e), glm::max(anchor, at + e)};
  }
  bool swap_places(std::size_t i, std::size_t j, const std::vector<glm::dvec2>& anchors) {
    const int before = (fans_cross(fans[i], fans[j]) ? 1 : 0) + crossings_now(i, j) + crossings_now(j, i);
    if (before == 0) return false;
    // Each one's spots and fans lie in spot_box; the fans but the pair's
    // that meet it, seen from its anchor, when it first has a spot.
    bool seen_i = false, seen_j = false;
    for (const double si : kMoveScales) {
      Outline oi;
      if (!spot_near(i, o[j].center_px, si, j, nullptr, oi)) continue;
      const Fan fi = fan_for(oi, anchors[i]);
      const FanBox bi = box_of(fi);
      if (!seen_i) see_reach(i, anchors[i], spot_box(i, anchors[i], o[j].center_px), j, reach);
      seen_i = true;
      const int ci = crossings_in(reach, fi, bi, before);
      if (ci >= before) continue;
      for (const double sj : kMoveScales) {
        Outline oj;
        if (!spot_near(j, o[i].center_px, sj, i, &oi, oj)) continue;
        const Fan fj = fan_for(oj, anchors[j]);
        const FanBox bj = box_of(fj);
        if (!seen_j) see_reach(j, anchors[j], spot_box(j, anchors[j], o[i].center_px), i, reach_other);
        seen_j = true;
        const int after = ci + (fans_cross(fi, fj) ? 1 : 0) + crossings_in(reach_other, fj, bj, before);
        if (after >= before) continue;
        o[i] = oi;
        o[j] = oj;
        occupied.move(i, oi);
        occupied.move(j, oj);
        set_fan(i, fi);
        set_fan(j, fj);
        return true;
      }
    }
    return false;
  }
  // The same count over `reach` only, for a fan from the anchor `reach`
  // was seen from.
  int crossings_in_reach(const Fan& f, const FanBox& b, int limit) const { return crossings_in(reach, f, b, limit); }
  int crossings_in(const std::vector<SeenFan>& seen, const Fan& f, const FanBox& b, int limit) const {
    if (!f.visible) return 0;
    const glm::dvec2 d0 = f.p0 - f.anchor_px, d1 = f.p1 - f.anchor_px;
    const double l0 = glm::length(d0), l1 = glm::length(d1);
    int c = 0;
    for (std::size_t r = 0; r < seen.size() && c < limit; ++r) {
      const SeenFan& s = seen[r];
      if (!boxes_meet(b, boxes[s.k]) || !(s.may_meet(d0, l0) || s.may_meet(d1, l1))) continue;
      c += fans_cross(f, fans[s.k]) ? 1 : 0;
    }
    return c;
  }
  FanBox outline_box(const Outline& c) const {
    const glm::dvec2 e = half_extent(c) + glm::dvec2(margin_px);
    return FanBox{c.center_px - e, c.center_px + e};
  }
  // The box every candidate fan of closeup i lies in when its centre moves
  // at most reach_radii of its sizes.
  FanBox reach_box(std::size_t i, glm::dvec2 anchor, double reach_radii) const {
    const glm::dvec2 he = half_extent(o[i]);
    const glm::dvec2 extent = glm::dvec2(reach_radii * std::max({he.x, he.y, 1.0}) + 1.0) + he;
    return FanBox{glm::min(anchor, o[i].center_px - extent), glm::max(anchor, o[i].center_px + extent)};
  }
  // best_spot out to reach_radii of closeup i's size, over the fans in reach.
  int search(std::size_t i, glm::dvec2 anchor, double reach_radii, int best, Outline& best_at, long& tested,
             long max_tests, std::vector<Outline>* spots = nullptr) {
    see_reach(i, anchor, reach_box(i, anchor, reach_radii), SIZE_MAX, reach);
    return best_spot(i, anchor, spiral_step(i, reach_radii), best, best_at, tested, max_tests, spots);
  }
  // The visible fans but i's and left_out's whose boxes meet `all`, seen
  // from `anchor`.
  void see_reach(std::size_t i, glm::dvec2 anchor, const FanBox& all, std::size_t left_out,
                 std::vector<SeenFan>& seen) const {
    seen.clear();
    for (std::size_t k = 0; k < fans.size(); ++k)
      if (k != i && k != left_out && fans[k].visible && boxes_meet(all, boxes[k]))
        seen.push_back(SeenFan(k, fans[k], anchor));
  }
  double spiral_step(std::size_t i, double reach_radii) const {
    const glm::dvec2 he = half_extent(o[i]);
    return reach_radii * std::max({he.x, he.y, 1.0}) / std::sqrt(double(kMoveCandidates));
  }
  // A search of closeup i (standing where it stood when the survey began)
  // repeated while one other closeup, `left_out`, takes one place after
  // another: what each spiral point is as far as every closeup and fan
  // but left_out's goes (free, deep in the silhouette, its fan's crossings,
  // off the silhouette) is worked out once, when a search first asks.
  struct Survey {
    struct Spot {
      signed char free = -1, deep = 0, off = -1;  // -1: not asked yet
      Outline at;
      Fan fan;
      FanBox box{};
      int crossings = 0;  // with the fans in reach but left_out's, all counted
    };
    std::size_t left_out;
    glm::dvec2 anchor;
    FanBox all;
    double step;
    std::vector<SeenFan> seen;
    std::vector<Spot> spot = std::vector<Spot>(std::size(kMoveScales) * (kMoveCandidates + 1));
  };
  Survey survey(std::size_t i, glm::dvec2 anchor, double reach_radii, std::size_t left_out) const {
    Survey sv{left_out, anchor, reach_box(i, anchor, reach_radii), spiral_step(i, reach_radii), {}};
    see_reach(i, anchor, sv.all, left_out, sv.seen);
    return sv;
  }
  // search(i, sv.anchor, ...) with left_out where it now stands: the same
  // spots in the same order, the same tests counted, the same result.
  int search_again(std::size_t i, Survey& sv, int best, Outline& best_at, long& tested, long max_tests) {
    const std::size_t out = sv.left_out;
    const bool out_in_reach = fans[out].visible && boxes_meet(sv.all, boxes[out]);
    for (std::size_t si = 0; si < std::size(kMoveScales); ++si) {
      Outline sized = o[i];
      layout::scale(sized, kMoveScales[si]);
      for (int k = kMoveScales[si] < 1.0 ? 0 : 1; k <= kMoveCandidates && best > 0; ++k) {
        Survey::Spot& p = sv.spot[si * (kMoveCandidates + 1) + std::size_t(k)];
        if (p.free < 0) {
          p.at = sized;
          p.at.center_px += sv.step * std::sqrt(double(k)) * golden_direction(k);
          p.free = free_of_closeups(i, p.at, out) ? 1 : 0;
          p.deep = p.free && depth.surely_on(p.at) ? 1 : 0;
          if (p.free && !p.deep) {
            p.fan = fan_for(p.at, sv.anchor);
            p.box = box_of(p.fan);
            p.crossings = crossings_in(sv.seen, p.fan, p.box, INT_MAX);
          }
        }
        if (!p.free || gap_between(p.at, o[out]).distance_px < margin_px) continue;
        if (tested++ >= max_tests) break;
        if (p.deep) continue;
        const int c =
            p.crossings + (out_in_reach && boxes_meet(p.box, boxes[out]) && fans_cross(p.fan, fans[out]) ? 1 : 0);
        if (c >= best) continue;
        if (p.off < 0) p.off = off_hull(p.at) ? 1 : 0;
        if (!p.off) continue;
        best = c;
        best_at = p.at;
      }
    }
    return best;
  }
  // Closeups i and j, whose fans cross, placed again together: one of them
  // (either first) at each of the nearest kPairSpots free spots where it
  // crosses fewer than the two did (the other left out), the other then
  // where it crosses least; kept at the first such pair of places that
  // lowers the crossings of the two (true then).
  bool replace_pair(std::size_t i, std::size_t j, const std::vector<glm::dvec2>& anchors, double reach_radii,
                    long& tested, long max_tests) {
    const Outline was_i = o[i], was_j = o[j];
    auto put = [&](std::size_t k, const Outline& at) {
      o[k] = at;
      set_fan(k, fan_for(at, anchors[k]));
    };
    const int before = (fans_cross(fans[i], fans[j]) ? 1 : 0) + crossings_now(i, j) + crossings_now(j, i);
    bool kept = false;
    for (const auto& [first, second] : {std::pair(i, j), std::pair(j, i)}) {
      occupied.remove(i);
      occupied.remove(j);
      hide_fan(second);
      std::vector<Outline> spots;
      Outline unused = o[first];
      search(first, anchors[first], reach_radii, before, unused, tested, max_tests, &spots);
      Survey again = survey(second, anchors[second], reach_radii, first);
      for (std::size_t s = 0; s < spots.size() && !kept && tested < max_tests; ++s) {
        if (s > 0) occupied.remove(first);
        put(first, spots[s]);
        put(second, second == i ? was_i : was_j);
        hide_fan(second);
        occupied.insert(first, o[first]);
        // The second must cross fewer than the first left it (its count
        // includes the first's fan, its free test the first's place).
        const int left = before - crossings_now(first, second);
        Outline at = o[second];
        if (search_again(second, again, left, at, tested, max_tests) >= left) continue;
        put(second, at);
        kept = true;
      }
      if (kept) {
        occupied.insert(second, o[second]);
        break;
      }
      if (!spots.empty()) occupied.remove(first);
      put(i, was_i);
      put(j, was_j);
      occupied.insert(i, o[i]);
      occupied.insert(j, o[j]);
    }
    return kept;
  }
  // The spiral's free spots for closeup i (at each of kMoveScales): the one
  // whose fan crosses fewest, below `best`, into best_at; counts the tests.
  // With `spots`: the first kPairSpots that cross fewer than `best`, in
  // spiral order, instead.
  int best_spot(std::size_t i, glm::dvec2 anchor, double step, int best, Outline& best_at, long& tested,
                long max_tests, std::vector<Outline>* spots = nullptr) {
    // Whether each spiral point is free at each size: a smaller outline
    // about the same centre lies inside a larger one, so a point taken at
    // the smallest size is taken at every size, and one free at a size is
    // free at every smaller one. A point is asked at the smallest size
    // first (once), then at the sizes above it until one is free.
    constexpr double kSmallest = kMoveScales[std::size(kMoveScales) - 1];
    std::array<signed char, kMoveCandidates + 1> free_at_smallest, free_at_larger{};
    free_at_smallest.fill(kUnknown);
    Outline smallest = o[i];
    layout::scale(smallest, kSmallest);
    std::array<glm::dvec2, kMoveCandidates + 1> offset;
    for (int k = 0; k <= kMoveCandidates; ++k) offset[k] = step * std::sqrt(double(k)) * golden_direction(k);
    auto at = [&](const Outline& sized, int k) {
      Outline cand = sized;
      cand.center_px += offset[k];
      return cand;
    };
    for (const double size_scale : kMoveScales) {
      Outline sized = o[i];
      layout::scale(sized, size_scale);
      for (int k = size_scale < 1.0 ? 0 : 1; k <= kMoveCandidates && best > 0; ++k) {
        const Outline cand = at(sized, k);
        // Cheapest tests first: the image, the other closeups, a centre
        // deep in the silhouette, the fans, the silhouette's edges last.
        if (free_at_smallest[k] == kUnknown) free_at_smallest[k] = free_of_closeups(i, at(smallest, k)) ? 1 : 0;
        if (!free_at_smallest[k]) continue;
        if (size_scale != kSmallest && !free_at_larger[k]) {
          if (!free_of_closeups(i, cand)) continue;
          free_at_larger[k] = 1;
        }
        if (tested++ >= max_tests) break;
        if (depth.surely_on(cand)) continue;
        const Fan f = fan_for(cand, anchor);
        const int c = crossings_in_reach(f, box_of(f), best);
        if (c < best && off_hull(cand) && spots) {
          spots->push_back(cand);
          if (spots->size() >= std::size_t(kPairSpots)) return best;
        } else if (c < best && off_hull(cand)) {
          best = c;
          best_at = cand;
        }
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
  FanSearch fs(o, anchors, hull, w, h, margin_px);
  std::vector<FanBox>& boxes = fs.boxes;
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
    for (std::size_t i = 0; i < n; ++i) count[i] = fs.crossings_now(i);
    std::vector<std::size_t> order;
    for (std::size_t i = 0; i < n; ++i)
      if (movable[i] && count[i] > 0) order.push_back(i);
    if (order.empty()) break;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return count[a] > count[b]; });
    bool moved = false;
    for (const std::size_t i : order) {
      const int now = fs.crossings_now(i);
      if (now == 0) continue;
      Outline best_at = o[i];
      const FanBox all = fs.reach_box(i, anchors[i], reach_radii);
      const FanBox depends{all.lo - glm::dvec2(margin_px), all.hi + glm::dvec2(margin_px)};
      if (failed_after[i] != kNever && tested + spent[i] < max_tests &&
          std::none_of(changed.begin() + long(failed_after[i]), changed.end(),
                       [&](const FanBox& b) { return boxes_meet(b, depends); })) {
        tested += spent[i];
        continue;
      }
      const long tested_before = tested;
      const int best = fs.search(i, anchors[i], reach_radii, now, best_at, tested, max_tests);
      if (best < now) {
        const FanBox was = join(boxes[i], fs.outline_box(o[i]));
        o[i] = best_at;
        fs.set_fan(i, fan_for(o[i], anchors[i]));
        changed.push_back(join(was, join(boxes[i], fs.outline_box(o[i]))));
        failed_after[i] = kNever;
        fs.occupied.move(i, o[i]);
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

int swap_crossing_places(std::vector<Outline>& o, const std::vector<glm::dvec2>& anchors,
                         const std::vector<bool>& movable, const std::vector<glm::dvec2>& hull, int w, int h,
                         double margin_px, int max_swaps) {
  const std::size_t n = o.size();
  FanSearch fs(o, anchors, hull, w, h, margin_px);
  int swaps = 0;
  long tested = 0;
  std::set<std::pair<std::size_t, std::size_t>> failed;
  for (bool improved = true; improved && swaps < max_swaps;) {
    improved = false;
    for (std::size_t i = 0; i < n && swaps < max_swaps; ++i) {
      if (!movable[i]) continue;
      for (std::size_t j = i + 1; j < n && swaps < max_swaps; ++j) {
        if (!movable[j] || !fs.crosses(i, j)) continue;
        if (!fs.swap_places(i, j, anchors) &&
            (failed.count({i, j}) || !fs.replace_pair(i, j, anchors, kUntangleReachRadii, tested, kUntangleTests))) {
          failed.insert({i, j});  // not tried again
          continue;
        }
        ++swaps;
        improved = true;
      }
    }
  }
  return swaps;
}

}  // namespace closeup::layout::detail
