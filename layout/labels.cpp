#include "layout/labels.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <iterator>
#include <limits>
#include <tuple>

namespace closeup::layout {

namespace {

struct Box {
  glm::dvec2 lo, hi;
};

// Open boxes: labels that only touch do not overlap.
bool overlap(const Box& a, const Box& b) {
  return a.lo.x < b.hi.x && a.hi.x > b.lo.x && a.lo.y < b.hi.y && a.hi.y > b.lo.y;
}

Outline outline_of_box(const Box& b) {
  Outline o;
  o.shape = Shape::Rect;
  o.center_px = 0.5 * (b.lo + b.hi);
  o.half_px = 0.5 * (b.hi - b.lo);
  return o;
}

// The pixels whose centres lie in [lo, hi) along one axis: [first, end).
void pixel_span(double lo, double hi, int n, int& first, int& end) {
  first = std::clamp(int(std::ceil(lo - 0.5)), 0, n);
  end = std::clamp(int(std::ceil(hi - 0.5)), 0, n);
}

// Separating axes of an axis-aligned box and a triangle: the box's two axes
// and the triangle's three edge normals. Open: touching is no overlap.
bool box_overlaps_triangle(const Box& b, const glm::dvec2 t[3]) {
  const glm::dvec2 corners[4] = {b.lo, {b.hi.x, b.lo.y}, b.hi, {b.lo.x, b.hi.y}};
  auto disjoint_on = [&](glm::dvec2 axis) {
    double b0 = std::numeric_limits<double>::infinity(), b1 = -b0, t0 = b0, t1 = -b0;
    for (const glm::dvec2& c : corners) {
      const double d = glm::dot(axis, c);
      b0 = std::min(b0, d);
      b1 = std::max(b1, d);
    }
    for (int k = 0; k < 3; ++k) {
      const double d = glm::dot(axis, t[k]);
      t0 = std::min(t0, d);
      t1 = std::max(t1, d);
    }
    return b1 <= t0 || t1 <= b0;
  };
  if (disjoint_on({1.0, 0.0}) || disjoint_on({0.0, 1.0})) return false;
  for (int k = 0; k < 3; ++k) {
    const glm::dvec2 e = t[(k + 1) % 3] - t[k];
    if (glm::dot(e, e) > 0.0 && disjoint_on({-e.y, e.x})) return false;
  }
  return true;
}

// Everything a label box is tested against, with the foreground as a
// summed-area table so that a box costs O(1) against it.
class FreeSpace {
 public:
  FreeSpace(const std::vector<Outline>& closeups, int w, int h, double margin, const LabelObstacles& obs)
      : closeups_(closeups), w_(w), h_(h), margin_(margin), fans_(obs.fans), anchors_(obs.anchors) {
    for (const LabelObstacles::Mark& m : obs.marks) marks_.push_back({m.lo, m.hi});
    if (!obs.foreground || w <= 0 || h <= 0) return;
    sat_.assign(std::size_t(w + 1) * (h + 1), 0);
    for (int y = 0; y < h; ++y) {
      long row = 0;
      for (int x = 0; x < w; ++x) {
        row += obs.foreground[std::size_t(y) * w + x] > obs.threshold ? 1 : 0;
        sat_[std::size_t(y + 1) * (w + 1) + x + 1] = sat_[std::size_t(y) * (w + 1) + x + 1] + row;
      }
    }
  }

  bool inside(const Box& b) const {
    return b.lo.x >= margin_ && b.lo.y >= margin_ && b.hi.x <= w_ - margin_ && b.hi.y <= h_ - margin_;
  }
  long foreground(const Box& b) const {
    if (sat_.empty()) return 0;
    int x0, x1, y0, y1;
    pixel_span(b.lo.x, b.hi.x, w_, x0, x1);
    pixel_span(b.lo.y, b.hi.y, h_, y0, y1);
    if (x1 <= x0 || y1 <= y0) return 0;
    auto at = [&](int x, int y) { return sat_[std::size_t(y) * (w_ + 1) + x]; };
    return at(x1, y1) - at(x0, y1) - at(x1, y0) + at(x0, y0);
  }
  // Closeups, marks and earlier labels the box covers, and (with_fans) fans.
  int covered(const Box& b, bool with_fans = true) const {
    int n = 0;
    const Outline ob = outline_of_box(b);
    for (const Outline& c : closeups_) n += gap_between(ob, c).distance_px < 0.0 ? 1 : 0;
    for (const Box& l : labels_) n += overlap(b, l) ? 1 : 0;
    for (const Box& m : marks_) n += overlap(b, m) ? 1 : 0;
    return n + (with_fans ? fans_covered(b) : 0);
  }
  int fans_covered(const Box& b) const {
    int n = 0;
    for (const Fan& f : fans_) {
      const glm::dvec2 t[3] = {f.anchor_px, f.p0, f.p1};
      n += f.visible && box_overlaps_triangle(b, t) ? 1 : 0;
    }
    return n;
  }
  // Free: inside, off the foreground, covering nothing (fans: only when
  // with_fans).
  bool free(const Box& b, bool with_fans = true) const {
    return inside(b) && foreground(b) == 0 && covered(b, with_fans) == 0;
  }
  void take(const Box& b) { labels_.push_back(b); }

  // Foreground pixels whose centres lie inside outline o.
  long foreground_in(const Outline& o) const {
    if (sat_.empty()) return 0;
    const glm::dvec2 he = half_extent(o), m = o.center_px;
    int y0, y1;
    pixel_span(m.y - he.y, m.y + he.y, h_, y0, y1);
    long n = 0;
    for (int y = y0; y < y1; ++y) {
      const double half = row_half_width(o, y + 0.5);
      if (half < 0.0) continue;
      n += foreground({{m.x - half, y + 0.5 - 1e-9}, {m.x + half, y + 0.5 + 1e-9}});
    }
    return n;
  }
  // Whether closeup i may stand at `at`: inside the image, `gap` px off the
  // other closeups, off the labels placed so far, on no more foreground
  // than `fg_limit`, its fan (from its anchor) covering no placed label and
  // crossing no more fans than `cross_limit`.
  bool closeup_fits(std::size_t i, const Outline& at, double gap, long fg_limit, int cross_limit) const {
    if (gap_to_image(at, w_, h_).distance_px < 0.0) return false;
    for (std::size_t j = 0; j < closeups_.size(); ++j)
      if (j != i && gap_between(at, closeups_[j]).distance_px < gap) return false;
    for (const Box& l : labels_)
      if (gap_between(outline_of_box(l), at).distance_px < 0.0) return false;
    if (foreground_in(at) > fg_limit) return false;
    const Fan f = fan_for(at, anchors_[i]);
    const glm::dvec2 t[3] = {f.anchor_px, f.p0, f.p1};
    for (const Box& l : labels_)
      if (f.visible && box_overlaps_triangle(l, t)) return false;
    return crossings(i, f) <= cross_limit;
  }
  int crossings(std::size_t i, const Fan& f) const {
    int c = 0;
    for (std::size_t k = 0; k < fans_.size(); ++k) c += k != i && fans_cross(f, fans_[k]) ? 1 : 0;
    return c;
  }
  bool can_move() const { return anchors_.size() == closeups_.size() && fans_.size() == closeups_.size(); }
  const Fan& fan(std::size_t i) const { return fans_[i]; }
  void set_fan(std::size_t i, const Fan& f) { fans_[i] = f; }
  glm::dvec2 anchor(std::size_t i) const { return anchors_[i]; }

 private:
  const std::vector<Outline>& closeups_;
  int w_, h_;
  double margin_;
  std::vector<Fan> fans_;
  std::vector<glm::dvec2> anchors_;
  std::vector<long> sat_;
  std::vector<Box> labels_;
  std::vector<Box> marks_;
};

// Origins touching closeup `c` on side k (0 below, 1 above, 2 right, 3
// left) at `gap` from its box, slid along that side by `slide` px.
glm::dvec2 side_origin(const Outline& c, glm::dvec2 tb, int k, double gap, double slide) {
  const glm::dvec2 m = c.center_px, he = half_extent(c);
  switch (k) {
    case 0: return {m.x - tb.x / 2.0 + slide, m.y + he.y + gap};
    case 1: return {m.x - tb.x / 2.0 + slide, m.y - he.y - gap - tb.y};
    case 2: return {m.x + he.x + gap, m.y - tb.y / 2.0 + slide};
    default: return {m.x - he.x - gap - tb.x, m.y - tb.y / 2.0 + slide};
  }
}

// The first free place touching the closeup: the four sides centred, then
// slid along them step by step while the label still faces the closeup.
// with_fans false: a place may cover fans.
bool touching_place(const FreeSpace& fs, const Outline& c, glm::dvec2 tb, const LabelSpacing& sp, bool with_fans,
                    PlacedLabel& out) {
  const glm::dvec2 he = half_extent(c);
  const double step = std::max(4.0, 0.25 * std::min(tb.x, tb.y * 4.0));
  const double reach[4] = {he.x + tb.x / 2.0, he.x + tb.x / 2.0, he.y + tb.y / 2.0, he.y + tb.y / 2.0};
  const double gaps[4] = {sp.below_above_px, sp.below_above_px, sp.side_px, sp.side_px};
  const double longest = std::max(reach[0], reach[2]);
  for (int s = 0; s * step < longest; ++s)
    for (int k = 0; k < 4; ++k)
      for (const double sign : {1.0, -1.0}) {
        if (s * step >= reach[k] || (s == 0 && sign < 0.0)) continue;
        const glm::dvec2 org = side_origin(c, tb, k, gaps[k], sign * s * step);
        if (fs.free({org, org + tb}, with_fans)) {
          out = {org, LabelSide(k)};
          return true;
        }
      }
  return false;
}

// touching_place for each of a label's forms in turn; out.form says which.
bool touching_place_any(const FreeSpace& fs, const Outline& c, const std::vector<glm::dvec2>& forms,
                        const LabelSpacing& sp, bool with_fans, PlacedLabel& out) {
  for (std::size_t f = 0; f < forms.size(); ++f)
    if (touching_place(fs, c, forms[f], sp, with_fans, out)) {
      out.form = int(f);
      return true;
    }
  return false;
}

// The nearest free place off the closeup: the sides at growing gaps.
// with_fans false: a place may cover fans.
bool away_place(const FreeSpace& fs, const Outline& c, glm::dvec2 tb, double max_gap, bool with_fans,
                PlacedLabel& out) {
  const double step = std::max(4.0, tb.y / 2.0);
  const glm::dvec2 he = half_extent(c);
  for (double gap = step; gap <= max_gap; gap += step)
    for (int k = 0; k < 4; ++k) {
      const double reach = (k < 2 ? he.x + tb.x / 2.0 : he.y + tb.y / 2.0) + gap;
      for (double slide = 0.0; slide < reach; slide += step)
        for (const double sign : {1.0, -1.0}) {
          if (slide == 0.0 && sign < 0.0) continue;
          const glm::dvec2 org = side_origin(c, tb, k, gap, sign * slide);
          if (fs.free({org, org + tb}, with_fans)) {
            out = {org, LabelSide::Away};
            return true;
          }
        }
    }
  return false;
}

// No free place: the place covering the fewest closeups and labels (text
// over text is unreadable), then the least foreground, then the fewest
// fans, then nearest to below the closeup; the
// candidates are below the closeup moved into the image, then a grid over
// the whole image.
PlacedLabel least_covering(const FreeSpace& fs, const Outline& c, glm::dvec2 tb, int w, int h, double m) {
  const double step = std::max(4.0, tb.y / 2.0);
  const glm::dvec2 want = side_origin(c, tb, 0, 0.0, 0.0);
  const glm::dvec2 clamped = glm::clamp(want, glm::dvec2(m), glm::max(glm::dvec2(m), glm::dvec2(w, h) - tb - m));
  PlacedLabel best{clamped, LabelSide::Clamped};
  auto score = [&](glm::dvec2 org) {
    const Box b{org, org + tb};
    return std::tuple(fs.covered(b, false), fs.foreground(b), fs.fans_covered(b), glm::distance(org, want));
  };
  auto best_score = score(clamped);
  for (double y = m; y + tb.y <= h - m; y += step)
    for (double x = m; x + tb.x <= w - m; x += step) {
      const auto sc = score({x, y});
      if (sc < best_score) {
        best = {{x, y}, LabelSide::Clamped};
        best_score = sc;
      }
    }
  return best;
}

// The label placement; room[i] true: closeup i shrinks (kRoomFactors)
// before its label leaves it, else moves (kMoveCandidates spots of a
// golden-angle spiral out to kMoveReachSizes of its size, at kMoveFactors
// of it, centres on whole pixels), and closeups[i] keeps the size and place used.
constexpr double kRoomFactors[] = {0.85, 0.70, 0.55};
constexpr double kMoveFactors[] = {1.0, 0.85, 0.70};
constexpr int kMoveCandidates = 160;
constexpr double kMoveReachSizes = 3.0;
constexpr double kMoveGapPx = 1.0;  // a moved closeup keeps this far from the others

// Closeup i moved where its label finds a free place touching it (the
// nearest such spot, largest size first); false, unchanged, when none.
bool move_for_label(FreeSpace& fs, std::vector<Outline>& closeups, std::size_t i,
                    const std::vector<glm::dvec2>& forms, const LabelSpacing& sp, PlacedLabel& out) {
  if (!fs.can_move()) return false;
  const Outline was = closeups[i];
  const Fan was_fan = fs.fan(i);
  const long fg_limit = fs.foreground_in(was);
  const int cross_limit = fs.crossings(i, was_fan);
  const glm::dvec2 he = half_extent(was);
  const double step = kMoveReachSizes * std::max({he.x, he.y, 1.0}) / std::sqrt(double(kMoveCandidates));
  for (const double f : kMoveFactors)
    for (int k = 1; k <= kMoveCandidates; ++k) {
      Outline at = was;
      scale(at, f);
      const double rad = step * std::sqrt(double(k));
      at.center_px = glm::round(was.center_px + rad * golden_direction(k));
      if (!fs.closeup_fits(i, at, kMoveGapPx, fg_limit, cross_limit)) continue;
      closeups[i] = at;
      fs.set_fan(i, fan_for(at, fs.anchor(i)));
      if (touching_place_any(fs, at, forms, sp, true, out)) return true;
      closeups[i] = was;
      fs.set_fan(i, was_fan);
    }
  return false;
}

std::vector<PlacedLabel> place(const std::vector<std::vector<glm::dvec2>>& forms, std::vector<Outline>& closeups,
                               int width_px, int height_px, const LabelSpacing& spacing,
                               const LabelObstacles& obstacles, const std::vector<bool>& room,
                               std::vector<double>* shrunk) {
  assert(forms.size() == closeups.size());
  const double W = width_px, H = height_px, m = spacing.image_margin_px;
  FreeSpace fs(closeups, width_px, height_px, m, obstacles);
  std::vector<PlacedLabel> out;
  if (shrunk) shrunk->assign(forms.size(), 1.0);
  for (std::size_t i = 0; i < forms.size(); ++i) {
    assert(!forms[i].empty());
    PlacedLabel p;
    const double away = 0.25 * std::min(W, H);
    bool touching = touching_place_any(fs, closeups[i], forms[i], spacing, true, p);
    const bool give_way = i < room.size() && room[i];
    for (std::size_t f = 0; give_way && !touching && f < std::size(kRoomFactors); ++f) {
      const Outline full = closeups[i];
      scale(closeups[i], kRoomFactors[f]);
      // A closeup shrunk with its fan known crosses no more fans than before.
      if (fs.can_move()) {
        const Fan smaller = fan_for(closeups[i], fs.anchor(i));
        if (fs.crossings(i, smaller) > fs.crossings(i, fs.fan(i))) {
          closeups[i] = full;
          continue;
        }
      }
      touching = touching_place_any(fs, closeups[i], forms[i], spacing, true, p);
      if (touching && shrunk) (*shrunk)[i] = kRoomFactors[f];
      if (touching && fs.can_move()) fs.set_fan(i, fan_for(closeups[i], fs.anchor(i)));
      if (!touching) closeups[i] = full;
    }
    if (give_way && !touching) touching = move_for_label(fs, closeups, i, forms[i], spacing, p);
    // Away from the closeup (or over fans): the first form.
    const glm::dvec2 tb = touching ? forms[i][std::size_t(p.form)] : forms[i][0];
    if (!touching && !away_place(fs, closeups[i], tb, away, true, p)) {
      const PlacedLabel anywhere = least_covering(fs, closeups[i], tb, width_px, height_px, m);
      if (fs.free({anywhere.origin_px, anywhere.origin_px + tb})) p = {anywhere.origin_px, LabelSide::Away};
      else if (!touching_place(fs, closeups[i], tb, spacing, false, p) &&
               !away_place(fs, closeups[i], tb, away, false, p))
        p = anywhere;
    }
    if (!touching) p.form = 0;
    p.origin_px.x = std::clamp(p.origin_px.x, m, std::max(m, W - tb.x - m));
    p.origin_px.y = std::clamp(p.origin_px.y, m, std::max(m, H - tb.y - m));
    p.free = fs.free({p.origin_px, p.origin_px + tb});
    fs.take({p.origin_px, p.origin_px + tb});
    out.push_back(p);
  }
  return out;
}

// One form per label.
std::vector<std::vector<glm::dvec2>> single_forms(const std::vector<glm::dvec2>& sizes) {
  std::vector<std::vector<glm::dvec2>> forms;
  for (const glm::dvec2& s : sizes) forms.push_back({s});
  return forms;
}

}  // namespace

std::vector<PlacedLabel> place_labels(const std::vector<glm::dvec2>& sizes, const std::vector<Outline>& closeups,
                                      int width_px, int height_px, const LabelSpacing& spacing,
                                      const LabelObstacles& obstacles) {
  return place_labels(single_forms(sizes), closeups, width_px, height_px, spacing, obstacles);
}

std::vector<PlacedLabel> place_labels(const std::vector<std::vector<glm::dvec2>>& forms,
                                      const std::vector<Outline>& closeups, int width_px, int height_px,
                                      const LabelSpacing& spacing, const LabelObstacles& obstacles) {
  std::vector<Outline> cs = closeups;
  return place(forms, cs, width_px, height_px, spacing, obstacles, {}, nullptr);
}

std::vector<PlacedLabel> place_labels_making_room(const std::vector<glm::dvec2>& sizes,
                                                  std::vector<Outline>& closeups, int width_px, int height_px,
                                                  const LabelSpacing& spacing, const LabelObstacles& obstacles,
                                                  std::vector<double>* shrunk, const std::vector<bool>& pinned) {
  return place_labels_making_room(single_forms(sizes), closeups, width_px, height_px, spacing, obstacles, shrunk,
                                  pinned);
}

std::vector<PlacedLabel> place_labels_making_room(const std::vector<std::vector<glm::dvec2>>& forms,
                                                  std::vector<Outline>& closeups, int width_px, int height_px,
                                                  const LabelSpacing& spacing, const LabelObstacles& obstacles,
                                                  std::vector<double>* shrunk, const std::vector<bool>& pinned) {
  std::vector<bool> room(closeups.size(), true);
  for (std::size_t i = 0; i < pinned.size() && i < room.size(); ++i) room[i] = !pinned[i];
  return place(forms, closeups, width_px, height_px, spacing, obstacles, room, shrunk);
}

LabelQuality measure_labels(const std::vector<glm::dvec2>& sizes, const std::vector<Outline>& closeups,
                            const std::vector<PlacedLabel>& placed, int width_px, int height_px,
                            const LabelObstacles& obstacles) {
  LabelQuality q;
  const std::size_t n = std::min({sizes.size(), closeups.size(), placed.size()});
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dvec2 lo = placed[i].origin_px, hi = lo + sizes[i];
    if (obstacles.foreground)
      for (int y = 0; y < height_px; ++y)
        for (int x = 0; x < width_px; ++x)
          if (x + 0.5 >= lo.x && x + 0.5 < hi.x && y + 0.5 >= lo.y && y + 0.5 < hi.y &&
              obstacles.foreground[std::size_t(y) * width_px + x] > obstacles.threshold)
            ++q.foreground_px;
    Outline box;
    box.shape = Shape::Rect;
    box.center_px = 0.5 * (lo + hi);
    box.half_px = 0.5 * sizes[i];
    const double d = std::max(0.0, gap_between(box, closeups[i]).distance_px);
    q.mean_distance_px += d;
    q.max_distance_px = std::max(q.max_distance_px, d);
    q.touching += int(placed[i].side) <= int(LabelSide::Left) ? 1 : 0;
    const Box b{lo, hi};
    for (const Outline& c : closeups) q.over_closeups += gap_between(box, c).distance_px < 0.0 ? 1 : 0;
    for (std::size_t j = 0; j < i; ++j) q.over_labels += overlap(b, {placed[j].origin_px, placed[j].origin_px + sizes[j]}) ? 1 : 0;
    for (const Fan& f : obstacles.fans) {
      const glm::dvec2 t[3] = {f.anchor_px, f.p0, f.p1};
      q.over_fans += f.visible && box_overlaps_triangle(b, t) ? 1 : 0;
    }
    for (const LabelObstacles::Mark& mk : obstacles.marks) q.over_marks += overlap(b, {mk.lo, mk.hi}) ? 1 : 0;
  }
  if (n > 0) q.mean_distance_px /= double(n);
  return q;
}

}  // namespace closeup::layout
