// The paper's force model (3.2) on Box2D 2.4: closeups are dynamic bodies in
// a zero-gravity world, the image border and the overview silhouette are
// static chains, and each step applies the centering, distribution and
// anchor forces. A double-precision separation pass afterwards turns Box2D's
// "almost" (contacts rest a linear slop deep) into "never overlapping".
#include "layout/layout.h"

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <unordered_map>
#include <cstdint>

#include <box2d/box2d.h>

#include "layout/boundary_order.h"
#include "layout/fan.h"
#include "layout/fan_order.h"
#include "layout/layout_internal.h"
#include "layout/neighbour_grid.h"
#include "layout/saliency.h"

namespace closeup::layout {

namespace {

constexpr int kPlateauWindow = 25;  // steps per window of the cooling's plateau test
constexpr double kDragSeconds = 1.0;  // simulated time of a drag step after its move
constexpr double kJamShrink = 0.92;        // a jammed closeup shrinks by this factor per relief
constexpr double kJamDepthM = 0.04;        // jammed: pressed this deep (Box2D m, 8 slops: ~1 px at 1024 px)
constexpr double kWorldSizeM = 40.0;       // the image's longer side in Box2D metres
constexpr double kCornerBlendFrac = 0.02;  // softmin length of the image edges' normals, image diagonals
// Start search (golden-angle spiral): candidates, step (closeup radii) and
// the weight of distance (per px, against px of overlap), for a closeup in a
// fresh layout and one added to a laid-out set.
constexpr int kFreshCandidates = 400, kAddCandidates = 25600;
constexpr double kFreshStepRadii = 0.5, kAddStepRadii = 0.125;
constexpr double kFreshDistanceWeight = 0.02, kAddDistanceWeight = 0.002;
// An added closeup goes up to this many of its radii beyond the nearest
// free spot to find one where its fan crosses no other.
constexpr double kAddUncrossReachRadii = 4.0;
constexpr double kSeparationShrink = 0.9;  // the separation's common shrink per round it cannot clear
constexpr double kRingGapFrac = 0.02;  // boundary-order starts: gap between neighbours, image diagonals
constexpr double kUncrossGapPx = 1.0;      // a closeup moved off a crossing keeps this far from the others, px
constexpr double kUncrossReachRadii = 4.0; // ... and moves at most this many of its sizes
constexpr int kUncrossRounds = 6;          // ... in at most this many rounds over the crossing closeups
constexpr long kUncrossTests = 60000;      // ... counting crossings at no more than this many spots

double ms_between(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

[[noreturn]] void bad(const std::string& field, const std::string& why) {
  throw std::invalid_argument("layout: " + field + ": " + why);
}

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

bool finite2(glm::dvec2 v) { return std::isfinite(v.x) && std::isfinite(v.y); }

void validate(const Input& in) {
  if (in.width <= 0 || in.height <= 0)
    bad("image size", "must be positive, got " + std::to_string(in.width) + "x" +
                          std::to_string(in.height));
  const Params& p = in.params;
  if (!(p.min_size_frac > 0.0 && p.min_size_frac <= p.max_size_frac && p.max_size_frac <= 1.0))
    bad("params.min_size_frac/max_size_frac", "need 0 < min <= max <= 1, got " +
                                                  num(p.min_size_frac) + ", " + num(p.max_size_frac));
  if (!(p.max_fill > 0.0 && p.max_fill <= 1.0)) bad("params.max_fill", "must be in (0, 1], got " + num(p.max_fill));
  for (auto [name, v] : {std::pair{"c_c", p.c_c}, {"c_d", p.c_d}, {"c_a", p.c_a},
                         {"distribution_range_frac", p.distribution_range_frac},
                         {"anchor_taper_radii", p.anchor_taper_radii}, {"damping", p.damping},
                         {"settle_energy", p.settle_energy}, {"settle_step_frac", p.settle_step_frac},
                         {"separation_margin_px", p.separation_margin_px}})
    if (!(std::isfinite(v) && v >= 0.0)) bad(std::string("params.") + name, "must be finite and >= 0, got " + num(v));
  if (!(p.cool_rate > 0.0 && p.cool_rate <= 1.0)) bad("params.cool_rate", "must be in (0, 1], got " + num(p.cool_rate));
  if (!(p.min_temperature > 0.0 && p.min_temperature <= 1.0))
    bad("params.min_temperature", "must be in (0, 1], got " + num(p.min_temperature));
  if (!(p.time_step_s > 0.0 && p.time_step_s <= 1.0))
    bad("params.time_step_s", "must be in (0, 1], got " + num(p.time_step_s));
  if (p.velocity_iterations < 1 || p.position_iterations < 1 || p.min_steps < 0 || p.cool_after_steps < 0 ||
      p.max_steps < 0 || p.settle_window < 1 || p.max_reliefs < 0)
    bad("params", "iteration and step counts must be positive");
  for (std::size_t i = 0; i < in.overview_hull.size(); ++i)
    if (!finite2(in.overview_hull[i])) bad("overview_hull[" + std::to_string(i) + "]", "not finite");
  for (std::size_t i = 0; i < in.items.size(); ++i) {
    const Item& it = in.items[i];
    const std::string f = "items[" + std::to_string(i) + "].";
    if (!finite2(it.anchor_px)) bad(f + "anchor_px", "not finite");
    if (!(it.importance > 0.0 && it.importance <= 1.0))
      bad(f + "importance", "must be in (0, 1], got " + num(it.importance));
    if (it.shape == Shape::Rect && !(std::isfinite(it.aspect) && it.aspect > 0.0))
      bad(f + "aspect", "must be finite and > 0, got " + num(it.aspect));
    if (it.fixed_size) {
      if (it.shape == Shape::Circle && !(std::isfinite(it.radius_px) && it.radius_px > 0.0))
        bad(f + "radius_px", "fixed size must be finite and > 0, got " + num(it.radius_px));
      if (it.shape == Shape::Rect && !(finite2(it.size_px) && it.size_px.x > 0.0 && it.size_px.y > 0.0))
        bad(f + "size_px", "fixed size must be finite and > 0, got " + num(it.size_px.x) + "x" +
                               num(it.size_px.y));
    }
    if ((it.has_position || it.pinned) && !finite2(it.center_px)) bad(f + "center_px", "not finite");
    if (!(it.squeeze > 0.0 && it.squeeze <= 1.0)) bad(f + "squeeze", "must be in (0, 1], got " + num(it.squeeze));
    if (!(std::isfinite(it.shows_radius_px) && it.shows_radius_px >= 0.0))
      bad(f + "shows_radius_px", "must be finite and >= 0, got " + num(it.shows_radius_px));
  }
  if (!in.saliency.empty() && in.saliency.size() != std::size_t(in.width) * std::size_t(in.height))
    bad("saliency", "needs width*height values, got " + std::to_string(in.saliency.size()));
}

// Area of the convex polygon clipped to the image (Sutherland-Hodgman).
double area_inside_image(std::vector<glm::dvec2> poly, int w, int h) {
  auto clip = [&](auto inside, auto cut) {
    std::vector<glm::dvec2> out;
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const glm::dvec2 a = poly[i], b = poly[(i + 1) % poly.size()];
      if (inside(b)) {
        if (!inside(a)) out.push_back(cut(a, b));
        out.push_back(b);
      } else if (inside(a)) {
        out.push_back(cut(a, b));
      }
    }
    poly = std::move(out);
  };
  auto cut_x = [](double x) {
    return [x](glm::dvec2 a, glm::dvec2 b) { return a + (b - a) * ((x - a.x) / (b.x - a.x)); };
  };
  auto cut_y = [](double y) {
    return [y](glm::dvec2 a, glm::dvec2 b) { return a + (b - a) * ((y - a.y) / (b.y - a.y)); };
  };
  clip([](glm::dvec2 p) { return p.x >= 0.0; }, cut_x(0.0));
  clip([w](glm::dvec2 p) { return p.x <= w; }, cut_x(w));
  clip([](glm::dvec2 p) { return p.y >= 0.0; }, cut_y(0.0));
  clip([h](glm::dvec2 p) { return p.y <= h; }, cut_y(h));
  return poly.size() >= 3 ? std::abs(signed_area(poly)) : 0.0;
}

// Deterministic unit direction for the unordered pair (a, b), oriented from
// a to b: used where two centres coincide.
glm::dvec2 pair_fallback(std::size_t a, std::size_t b) {
  const std::size_t lo = std::min(a, b), hi = std::max(a, b);
  const double ang = kGoldenAngle * double(lo * 31 + hi * 17 + 1);
  const glm::dvec2 d(std::cos(ang), std::sin(ang));
  return a < b ? d : -d;
}

// gap_between(o[a], o[b]) with pair_fallback(a, b) where the fallback can
// matter (the centres share an x or a y); the cos/sin only there.
Gap pair_gap(const std::vector<Outline>& o, std::size_t a, std::size_t b) {
  const glm::dvec2 d = o[b].center_px - o[a].center_px;
  return gap_between(o[a], o[b], d.x == 0.0 || d.y == 0.0 ? pair_fallback(a, b) : glm::dvec2(1.0, 0.0));
}

// The convex polygon with every vertex dropped that lies within tol_px of
// the chord between its kept predecessor and its successor: the polygon
// shrinks by less than tol_px, and a mask's hull (a vertex every pixel or
// two along curved borders) keeps a few dozen vertices, which is what every
// force step and start candidate pays for.
std::vector<glm::dvec2> simplify_convex(const std::vector<glm::dvec2>& poly, double tol_px) {
  const std::size_t n = poly.size();
  if (n <= 8) return poly;
  std::vector<glm::dvec2> out{poly[0]};
  std::size_t kept = 0;  // index of out.back() in poly
  for (std::size_t i = 1; i + 1 < n; ++i) {
    // Drop poly[i] only if it and every vertex dropped since `kept` lie
    // within tol_px of the chord from poly[kept] to poly[i + 1].
    const glm::dvec2 a = poly[kept], e = poly[i + 1] - a;
    const double len = glm::length(e);
    bool drop = len > 0.0;
    for (std::size_t j = kept + 1; drop && j <= i; ++j)
      drop = std::abs(e.x * (poly[j].y - a.y) - e.y * (poly[j].x - a.x)) < tol_px * len;
    if (!drop) {
      out.push_back(poly[i]);
      kept = i;
    }
  }
  out.push_back(poly[n - 1]);
  return out.size() >= 3 ? out : poly;
}

// Where a closeup without a position starts: at its anchor when that lies
// outside the overview silhouette, else halfway between silhouette and image
// border on the ray from the silhouette's centre through the anchor.
glm::dvec2 initial_position(const Item& it, std::size_t index, const std::vector<glm::dvec2>& hull,
                            int w, int h) {
  if (hull.empty() || distance_to_convex(hull, it.anchor_px).distance_px > 0.0) return it.anchor_px;
  glm::dvec2 g(0.0);
  for (const glm::dvec2& v : hull) g += v;
  g /= double(hull.size());
  glm::dvec2 u = it.anchor_px - g;
  const double len = glm::length(u);
  if (len > 1.0) {  // an anchor (almost) at the centre has no direction: spread by index
    u /= len;
  } else {
    const double ang = kGoldenAngle * double(index);
    u = {std::cos(ang), std::sin(ang)};
  }
  const double t_hull = exit_distance(hull, g, u);
  const std::vector<glm::dvec2> image = {{0.0, 0.0}, {double(w), 0.0}, {double(w), double(h)}, {0.0, double(h)}};
  const double t_image = exit_distance(image, glm::clamp(g, glm::dvec2(0.0), glm::dvec2(w, h)), u);
  return g + u * (0.5 * (t_hull + std::max(t_image, t_hull)));
}

// Characteristic radius of an outline (for tapers and jitter), px.
double rho(const Outline& o) {
  return o.shape == Shape::Circle ? o.radius_px : std::sqrt(o.half_px.x * o.half_px.y);
}

// The image border's side of the centering force: the smallest gap to the
// four edges, and their inward normals blended by softmin weights. The
// nearest edge alone would flip the normal on the image diagonals, and a
// closeup in a corner would chatter between the two edges' pushes.
Gap image_border_push(const Outline& o, int w, int h, double diag) {
  const glm::dvec2 he = half_extent(o), c = o.center_px;
  const double gaps[4] = {c.x - he.x, w - c.x - he.x, c.y - he.y, h - c.y - he.y};
  const glm::dvec2 normals[4] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  const double g_min = std::min({gaps[0], gaps[1], gaps[2], gaps[3]});
  const double lambda = kCornerBlendFrac * diag;
  glm::dvec2 n(0.0);
  double sum = 0.0;
  for (int e = 0; e < 4; ++e) {
    const double wgt = std::exp(-(gaps[e] - g_min) / lambda);
    n += wgt * normals[e];
    sum += wgt;
  }
  // Unit length wherever the edges do not cancel (a corner gives the
  // diagonal), shorter only where opposite edges are about equally near.
  return Gap{g_min, n / std::max(glm::length(n), 0.5 * sum)};
}

// Pins (for one run) every unpinned closeup that lies out of reach of the
// hand moves in flight: farther from a moved closeup's path (the segment
// from sweep_from to its new centre) than twice its size plus `range`.
// Without a move in flight nothing changes.
void freeze_out_of_reach(std::vector<Item>& items, const std::vector<Outline>& o,
                         const std::vector<glm::dvec2>& sweep_from, double range) {
  std::vector<std::size_t> moved;
  for (std::size_t i = 0; i < sweep_from.size(); ++i)
    if (items[i].pinned && finite2(sweep_from[i])) moved.push_back(i);
  if (moved.empty()) return;
  for (std::size_t j = 0; j < items.size(); ++j) {
    if (items[j].pinned || !items[j].has_position) continue;
    bool near = false;
    for (const std::size_t i : moved) {
      const glm::dvec2 q = closest_on_segment(sweep_from[i], o[i].center_px, o[j].center_px);
      Outline at = o[i];
      at.center_px = q;
      near = near || gap_between(at, o[j]).distance_px < 2.0 * rho(o[i]) + range;
    }
    if (!near) items[j].pinned = true;
  }
}

// The paper's three forces on closeup j (px/s^2; unit mass).
// `near_j`: the closeups that may lie within `range` (px, border to border) of j
// (NeighbourGrid, ascending); the others exert no distribution force.
// `hull_edge`: the silhouette edge nearest to j at the last call (in/out).
glm::dvec2 forces_on(std::size_t j, const std::vector<Outline>& o, const std::vector<std::size_t>& near_j,
                     const std::vector<Item>& items, const std::vector<glm::dvec2>& hull, int w, int h,
                     double diag, double range, const Params& p, std::size_t& hull_edge) {
  glm::dvec2 f(0.0);
  const Outline& oj = o[j];
  // Centering F_c = c_c N from both borders, each weighted by how near it is
  // relative to the other: the sum vanishes halfway between them.
  if (!hull.empty()) {
    const Gap gi = image_border_push(oj, w, h, diag);
    const Gap go = gap_to_convex(oj, hull, hull_edge);
    glm::dvec2 fc;
    if (go.distance_px <= 0.0) {
      fc = go.normal;
    } else if (gi.distance_px <= 0.0) {
      fc = gi.normal;
    } else {
      const double s = gi.distance_px + go.distance_px;
      fc = gi.normal * (go.distance_px / s) + go.normal * (gi.distance_px / s);
    }
    f += p.c_c * diag * fc;
  }
  // Distribution F_d(cu_k, cu_j) = c_d i_k V_kj / |V_kj| from adjacent k.
  for (const std::size_t k : near_j) {
    const Gap g = pair_gap(o, k, j);
    if (g.distance_px >= range) continue;
    const double taper = g.distance_px <= 0.0 ? 1.0 : 1.0 - g.distance_px / range;
    f += p.c_d * diag * items[k].importance * taper * g.normal;
  }
  // Anchor F_a = c_a i_j (anchor - centre) / |anchor - centre|, tapered
  // near the anchor so a closeup that reaches it comes to rest.
  const glm::dvec2 d = items[j].anchor_px - oj.center_px;
  const double len = glm::length(d);
  if (len > 0.0) {
    const double taper_px = p.anchor_taper_radii * rho(oj);
    const double taper = taper_px > 0.0 ? std::min(1.0, len / taper_px) : 1.0;
    f += p.c_a * diag * items[j].importance * taper * (d / len);
  }
  return f;
}

// Closeups that had a position (given[i].has_position, not pinned) and lie
// there free: inside the image, off the silhouette and off every other
// closeup.
std::vector<bool> resting(const std::vector<Outline>& o, const std::vector<Item>& items,
                          const std::vector<Item>& given, const std::vector<glm::dvec2>& hull, int w, int h) {
  const std::size_t n = o.size();
  std::vector<bool> rest(n, false);
  for (std::size_t i = 0; i < n; ++i)
    rest[i] = given[i].has_position && !items[i].pinned && gap_to_image(o[i], w, h).distance_px >= 0.0 &&
              (hull.empty() || gap_to_convex(o[i], hull).distance_px >= 0.0);
  NeighbourGrid grid;
  grid.build(o, 0.0);
  for (const auto& [i, j] : grid.pairs())
    if (gap_between(o[i], o[j]).distance_px < 0.0) rest[i] = rest[j] = false;
  return rest;
}

// Pushes overlapping pairs apart in double precision, then shrinks the
// movable closeups by a common factor while that is not enough. Ends with
// every pair at least `margin` apart (or touching, at worst) and all inside
// the image.
void separate(std::vector<Outline>& o, const std::vector<Item>& items, int w, int h, double margin) {
  const std::size_t n = o.size();
  NeighbourGrid grid;
  auto overlapping_pairs = [&] {
    grid.build(o, 0.0);
    return grid.pairs();
  };
  std::vector<bool> movable(n);
  for (std::size_t i = 0; i < n; ++i) movable[i] = !items[i].pinned;
  // Two pinned closeups that overlap: the less important one (the later one
  // on ties) gives way.
  for (const auto& [i, j] : overlapping_pairs())
    if (!movable[i] && !movable[j] && gap_between(o[i], o[j]).distance_px < 0.0)
      movable[items[j].importance <= items[i].importance ? j : i] = true;
  std::vector<double> mobility(n);
  for (std::size_t i = 0; i < n; ++i) mobility[i] = movable[i] ? 1.0 / items[i].importance : 0.0;

  auto clamp_all = [&] {
    for (std::size_t i = 0; i < n; ++i) clamp_into_image(o[i], w, h);
  };
  auto all_clear = [&] {
    for (const auto& [i, j] : overlapping_pairs())
      if (pair_gap(o, i, j).distance_px < 0.0) return false;
    return true;
  };
  // The pairs within margin + slack; a pair that comes within the margin
  // later must have moved by more than slack / 2 on one side, and then the
  // list is rebuilt before the next pair is looked at. So the sweep treats
  // exactly the pairs a sweep over all pairs in (i, j) order would, and the
  // next sweep of the round can go on with the same list (a crowd takes a
  // few hundred sweeps of small pushes).
  std::vector<glm::dvec2> built_at(n);
  std::vector<std::pair<std::size_t, std::size_t>> cand;
  double slack = 1.0;
  auto rebuild = [&] {
    for (std::size_t i = 0; i < n; ++i) built_at[i] = o[i].center_px;
    grid.build(o, margin + slack);
    cand = grid.pairs();
  };
  const int max_rounds = 400, max_iters = 200;
  for (int round = 0;; ++round) {
    clamp_all();
    for (int iter = 0; iter < max_iters; ++iter) {
      bool moved = false;
      if (iter == 0) rebuild();
      for (std::size_t c = 0; c < cand.size(); ++c) {
        const auto [i, j] = cand[c];
        const Gap g = pair_gap(o, i, j);
        if (g.distance_px >= margin) continue;
        const double m = mobility[i] + mobility[j];
        if (m <= 0.0) continue;
        // Slightly more than needed, so rounding cannot leave a sliver.
        const double need = (margin - g.distance_px) * (1.0 + 1e-9) + 1e-9;
        o[i].center_px -= g.normal * (need * mobility[i] / m);
        o[j].center_px += g.normal * (need * mobility[j] / m);
        clamp_into_image(o[i], w, h);
        clamp_into_image(o[j], w, h);
        moved = true;
        if (glm::distance(o[i].center_px, built_at[i]) > 0.5 * slack ||
            glm::distance(o[j].center_px, built_at[j]) > 0.5 * slack) {
          // Go on after (i, j) in the new list.
          slack = std::max(slack, 2.0 * need);
          rebuild();
          c = std::size_t(std::upper_bound(cand.begin(), cand.end(), std::pair{i, j}) - cand.begin()) - 1;
        }
      }
      if (!moved) break;
    }
    if (all_clear()) return;
    if (round == max_rounds) {
      // Unreachable in practice (sizes are ~1e-18 of their start by now):
      // collapse whatever still overlaps to a point rather than fail.
      std::vector<bool> collapse(n, false);
      for (const auto& [i, j] : overlapping_pairs())
        if (gap_between(o[i], o[j]).distance_px < 0.0) {
          if (movable[i]) collapse[i] = true;
          if (movable[j]) collapse[j] = true;
        }
      for (std::size_t i = 0; i < n; ++i)
        if (collapse[i]) {
          o[i].radius_px = 0.0;
          o[i].half_px = glm::dvec2(0.0);
        }
      return;
    }
    for (std::size_t i = 0; i < n; ++i)
      if (movable[i]) {
        scale(o[i], kSeparationShrink);
      }
  }
}

}  // namespace

double size_for_importance(double importance, int width, int height, const Params& p) {
  const double base = std::min(width, height);
  const double i = std::clamp(importance, 0.0, 1.0);
  return base * (p.min_size_frac + (p.max_size_frac - p.min_size_frac) * i);
}

Item sized(const Item& item, int width, int height, const Params& p) {
  Item it = item;
  if (it.fixed_size) {
    if (it.shape == Shape::Circle) it.size_px = glm::dvec2(2.0 * it.radius_px);
    return it;
  }
  const double d = size_for_importance(it.importance, width, height, p);
  if (it.shape == Shape::Circle) {
    it.radius_px = 0.5 * d;
    it.size_px = glm::dvec2(d);
  } else {
    // Same area as the circle: w h = pi d^2 / 4 with w / h = aspect.
    const double a = std::numbers::pi * d * d / 4.0;
    it.size_px = {std::sqrt(a * it.aspect), std::sqrt(a / it.aspect)};
    it.radius_px = 0.5 * std::min(it.size_px.x, it.size_px.y);
  }
  return it;
}

Outline outline_of(const Item& item) {
  Outline o;
  o.shape = item.shape;
  o.center_px = item.center_px;
  o.radius_px = item.shape == Shape::Circle ? item.radius_px : 0.0;
  o.half_px = item.shape == Shape::Rect ? 0.5 * item.size_px : glm::dvec2(0.0);
  return o;
}

Result run_layout(const Input& in) { return detail::run_layout(in, {}); }

namespace {

// What every stage of one layout run reads: the input, its image, the
// simplified silhouette.
struct Run {
  const Input& in;
  const Params& p;
  int w, h;
  std::size_t n;
  double diag;
  double k;  // Box2D metres per px: the image's longer side is kWorldSizeM
  std::vector<glm::dvec2> hull;
};

// Step 1: sizes from importance, the common crowding factor (res.fit_scale)
// and the squeeze a re-layout starts from. Fills res.items' sizes, returns
// the outlines (centred, no positions yet) and, in unsqueezed, the sizes
// without jams.
std::vector<Outline> fit_sizes(const Run& fr, Result& res, std::vector<Outline>& unsqueezed) {
  const Input& in = fr.in;
  const int w = fr.w, h = fr.h;
  res.items.resize(fr.n);
  std::vector<Outline> o(fr.n);
  for (std::size_t i = 0; i < fr.n; ++i) {
    res.items[i] = sized(in.items[i], w, h, fr.p);
    o[i] = outline_of(res.items[i]);
    o[i].center_px = glm::dvec2(0.5 * w, 0.5 * h);
    clamp_into_image(o[i], w, h);  // no closeup larger than the image
  }
  // Crowding: shrink the unpinned closeups by one factor when they would
  // cover more than max_fill of the free area.
  double free_area = w * double(h) - (fr.hull.empty() ? 0.0 : area_inside_image(fr.hull, w, h));
  free_area = std::max(free_area, 0.25 * w * double(h));
  double pinned_area = 0.0, wanted = 0.0;
  for (std::size_t i = 0; i < fr.n; ++i) (in.items[i].pinned ? pinned_area : wanted) += area(o[i]);
  free_area = std::max(free_area - pinned_area, 0.05 * w * double(h));
  if (wanted > fr.p.max_fill * free_area) {
    res.fit_scale = std::sqrt(fr.p.max_fill * free_area / wanted);
    for (std::size_t i = 0; i < fr.n; ++i)
      if (!in.items[i].pinned) scale(o[i], res.fit_scale);
  }
  // The size each closeup would have without jams; a re-layout starts from
  // the squeeze the last one left (coherence).
  unsqueezed = o;
  for (std::size_t i = 0; i < fr.n; ++i)
    if (in.items[i].has_position && !in.items[i].pinned) scale(o[i], in.items[i].squeeze);
  return o;
}

// Step 2, a closeup without a position: the spot nearest to `start` on a
// golden-angle spiral around it, free of the overview and of the closeups
// that had positions (given_grid), away from coincident centres; with no
// free spot, the least overlapping. A closeup added to a laid-out set
// prefers, among the free spots out to kAddUncrossReachRadii of its size
// beyond the nearest one, the nearest whose fan crosses none of the fans
// placed so far (layout/fan.h fans_cross, as quality counts them); where
// every such spot crosses, the one that crosses fewest.
class SpiralSearch {
 public:
  SpiralSearch(const Run& fr, const std::vector<Outline>& o, const std::vector<bool>& given, bool adding)
      : fr_(fr), o_(o), adding_(adding) {
    given_grid_.build(o, 0.0, given);
    for (std::size_t j = 0; j < o.size(); ++j)
      if (given[j]) {
        centres_.emplace(key(o[j].center_px, 0, 0), j);
        if (adding_) place_fan(j, o[j]);
      }
  }
  glm::dvec2 find(std::size_t i, glm::dvec2 start) {
    // A closeup added to a laid-out set starts near its anchor, so it lands
    // beside what it shows: the search reaches 20 sizes out in steps fine
    // enough to find narrow gaps. In a fresh layout it starts from its
    // point on the ring (initial_position).
    const double distance_weight = adding_ ? kAddDistanceWeight : kFreshDistanceWeight;
    const int candidates = adding_ ? kAddCandidates : kFreshCandidates;
    const double size = std::max(rho(o_[i]), 1.0);
    const double step = (adding_ ? kAddStepRadii : kFreshStepRadii) * size;
    double best_score = std::numeric_limits<double>::infinity();
    glm::dvec2 best = start;
    // An added closeup: the free spots, the nearest one's distance and
    // the best so far.
    double first = -1.0;
    Spot chosen;
    for (int m = 0; m <= candidates; ++m) {
      const double rad = step * std::sqrt(double(m));
      if (first < 0.0) {
        if (distance_weight * rad >= best_score) break;  // no later candidate can win
      } else if (rad > first + kAddUncrossReachRadii * size || (chosen.crossings == 0 && rad >= chosen.distance)) {
        break;  // beyond reach, or no later spot can win
      }
      Outline cand = o_[i];
      cand.center_px = start + rad * golden_direction(m);
      clamp_into_image(cand, fr_.w, fr_.h);
      const double dist = glm::distance(cand.center_px, start);
      const Overlap ov = overlap_of(cand);
      // Score: px of overlap with the placed closeups and with the
      // overview, plus the weighted distance from the start point.
      const double score = distance_weight * dist + ov.hull_px + ov.closeups_px + ov.coincident;
      if (score < best_score) {
        best_score = score;
        best = cand.center_px;
      }
      if (!adding_ || ov.hull_px + ov.closeups_px + ov.coincident > 0.0) continue;
      const Spot sp{crossings(cand, fr_.in.items[i].anchor_px, first < 0.0 ? INT_MAX : chosen.crossings), dist,
                    cand.center_px};
      if (first < 0.0 || sp.better_than(chosen)) chosen = sp;
      if (first < 0.0) first = dist;
    }
    if (first >= 0.0) best = chosen.at;
    centres_.emplace(key(best, 0, 0), i);
    if (adding_) {
      Outline at = o_[i];
      at.center_px = best;
      place_fan(i, at);
    }
    return best;
  }

 private:
  // A free spot where an added closeup may start, ranked by the crossings
  // of its fan, then by its distance.
  struct Spot {
    int crossings = 0;
    double distance = 0.0;
    glm::dvec2 at{0.0};
    bool better_than(const Spot& o) const {
      return std::tie(crossings, distance) < std::tie(o.crossings, o.distance);
    }
  };
  // Px of overlap of a candidate with the overview and with the closeups
  // that had positions, and its coincident centres (they would leave the
  // contact normal undefined).
  struct Overlap {
    double hull_px = 0.0, closeups_px = 0.0;
    int coincident = 0;
  };
  // Centres on a 1-px grid, to find coincident ones.
  static std::int64_t key(glm::dvec2 c, int dx, int dy) {
    return (std::int64_t(std::floor(c.x)) + dx) * 4294967311LL + (std::int64_t(std::floor(c.y)) + dy);
  }
  Overlap overlap_of(const Outline& cand) {
    Overlap ov;
    if (!fr_.hull.empty()) ov.hull_px = std::max(0.0, -gap_to_convex(cand, fr_.hull).distance_px);
    given_grid_.near(cand, near_);
    for (const std::size_t j : near_) ov.closeups_px += std::max(0.0, -gap_between(cand, o_[j]).distance_px);
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const auto range = centres_.equal_range(key(cand.center_px, dx, dy));
        for (auto it = range.first; it != range.second; ++it)
          if (glm::distance(cand.center_px, o_[it->second].center_px) < 1.0) ++ov.coincident;
      }
    return ov;
  }
  // The fans placed so far (closeups with positions and those found).
  void place_fan(std::size_t j, const Outline& at) {
    const Fan f = fan_for(at, fr_.in.items[j].anchor_px);
    if (!f.visible) return;
    fans_.push_back(f);
    boxes_.push_back(box_of(f));
  }
  // Crossings of the candidate's fan with the placed fans, counted up to
  // `limit` (a candidate that reaches it cannot win).
  int crossings(const Outline& cand, glm::dvec2 anchor, int limit) const {
    const Fan f = fan_for(cand, anchor);
    if (!f.visible) return 0;
    const FanBox b = box_of(f);
    int c = 0;
    for (std::size_t k = 0; k < fans_.size() && c <= limit; ++k)
      if (boxes_meet(b, boxes_[k])) c += fans_cross(f, fans_[k]) ? 1 : 0;
    return c;
  }
  const Run& fr_;
  const std::vector<Outline>& o_;
  bool adding_;
  NeighbourGrid given_grid_;
  std::unordered_multimap<std::int64_t, std::size_t> centres_;
  std::vector<std::size_t> near_;
  std::vector<Fan> fans_;
  std::vector<FanBox> boxes_;
};

// Step 2: start positions. Current ones where known (coherence); a fresh
// layout around a silhouette in boundary order (then crossing pairs swap);
// any other new closeup by the spiral search, more important ones first (in
// a jam nobody passes through the others, so start order decides who ends
// nearest the anchor). New closeups among themselves only avoid coinciding:
// the physics sorts them. Returns which closeups had a position.
std::vector<bool> start_positions(const Run& fr, double fit_scale, std::vector<Outline>& o) {
  const Input& in = fr.in;
  const std::size_t n = fr.n;
  std::vector<bool> given(n, false);
  for (std::size_t i = 0; i < n; ++i)
    if (in.items[i].pinned || in.items[i].has_position) {
      o[i].center_px = in.items[i].center_px;
      clamp_into_image(o[i], fr.w, fr.h);
      given[i] = true;
    }
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < n; ++i)
    if (!given[i]) order.push_back(i);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return in.items[a].importance > in.items[b].importance;
  });
  const bool adding = std::find(given.begin(), given.end(), true) != given.end();
  // A fresh layout around a silhouette starts in boundary order: the
  // closeups around the overview in their anchors' angular order; those it
  // leaves (anchors at the centre) start by the search.
  if (!adding && !fr.hull.empty() && fr.p.fan_order) {
    std::vector<glm::dvec2> anchors(n);
    std::vector<double> weights(n);
    for (std::size_t i = 0; i < n; ++i) {
      anchors[i] = in.items[i].anchor_px;
      weights[i] = in.items[i].importance;
    }
    const std::vector<std::size_t> left = detail::boundary_order_starts(
        o, anchors, weights, order, fr.hull, fr.w, fr.h, kRingGapFrac * fr.diag * fit_scale);
    std::vector<bool> swappable(n, false);
    for (const std::size_t i : order) swappable[i] = true;
    for (const std::size_t i : left) swappable[i] = false;
    detail::uncross_fans(o, anchors, swappable, 4 * int(n));
    order = left;
  }
  SpiralSearch search(fr, o, given, adding);
  for (const std::size_t i : order)
    o[i].center_px =
        search.find(i, adding ? in.items[i].anchor_px : initial_position(in.items[i], i, fr.hull, fr.w, fr.h));
  return given;
}

// Step 3: the Box2D world of one layout run: the borders as static chains,
// one body per closeup (kinematic when pinned, asleep when at rest), the
// force model each step, and the jam reliefs. Reads and writes the outlines
// `o` it was built from; counts its steps in res.steps.
class Physics {
 public:
  Physics(const Run& fr, const std::vector<Item>& items, std::vector<Outline>& o,
          const std::vector<glm::dvec2>& sweep_from, const std::vector<bool>& at_rest, Result& res)
      : fr_(fr), p_(fr.p), items_(items), o_(o), res_(res), world_(b2Vec2(0.0f, 0.0f)), body_(fr.n),
        sweep_steps_(fr.n, 0), now_(o),
        // Adjacency scales with the closeups: when crowding shrinks them all
        // by fit_scale, the range within which they repel shrinks by the same factor.
        range_(fr.p.distribution_range_frac * fr.diag * res.fit_scale), skin_(0.25 * range_),
        lists_(fr.n), listed_at_(fr.n), hull_edge_(fr.n, SIZE_MAX) {
    for (std::size_t i = 0; i < fr.n; ++i) dynamic_count_ += items[i].pinned ? 0 : 1;
    build_borders();
    build_bodies(sweep_from, at_rest);
    measure_rest_forces(at_rest);
  }

  // A drag step runs its sweep; otherwise 0.
  int sweep_total() const { return sweep_total_; }

  // Runs the force model from the current state for up to `budget` steps
  // or until it settles; returns whether it settled. Cooling starts after
  // cool_after steps or at the first plateau of the kinetic energy.
  //
  // Some crowded scenes have no resting state (the distribution force is
  // not reciprocal when importances differ, and bodies pressed into
  // contacts by constant forces jitter): fading all forces by one factor
  // keeps their balance and lets that motion die out. Cooling starts after
  // cool_after steps, or earlier once the motion has stopped dying out by
  // itself (a window's mean energy above 0.8 times the one before): a scene
  // with a resting state reaches it at full strength, a jittering one does
  // not wait for nothing.
  //
  // Sleep: Box2D puts an island (closeups touching each other) to sleep
  // once all of it has been slower than its sleep tolerance for half a
  // second; a sleeping closeup gets no force, and a contact with a moving
  // one wakes it. Settled parts of a big layout so cost nothing per step.
  bool simulate(int budget, int cool_after) {
    int calm = 0;
    double temperature = 1.0, window_energy = 0.0, last_window = 0.0;
    bool plateau = false;
    stale_ = true;
    const double settle_px = p_.settle_step_frac * fr_.diag;
    for (int s = 0; s < budget; ++s) {
      const int step = res_.steps;  // global: hand moves run over the first steps
      if ((s >= cool_after || plateau) && step >= sweep_total_)
        temperature = std::max(temperature * p_.cool_rate, p_.min_temperature);
      const auto t0 = std::chrono::steady_clock::now();
      track_positions(step);
      apply_forces(temperature);
      const auto t1 = std::chrono::steady_clock::now();
      world_.Step(float(p_.time_step_s), p_.velocity_iterations, p_.position_iterations);
      res_.stage_ms.forces += ms_between(t0, t1);
      res_.stage_ms.box2d += ms_between(t1, std::chrono::steady_clock::now());
      ++res_.steps;
      const double energy = kinetic_energy();
      calm = energy < p_.settle_energy || max_step_px() < settle_px ? calm + 1 : 0;
      window_energy += energy;
      if ((s + 1) % kPlateauWindow == 0) {
        plateau = plateau || (last_window > 0.0 && window_energy > 0.8 * last_window);
        last_window = window_energy;
        window_energy = 0.0;
      }
      if (s + 1 >= p_.min_steps && res_.steps >= sweep_total_ && calm >= p_.settle_window) return true;
    }
    return false;
  }

  // The bodies' positions into o (unpinned closeups).
  void read_back() {
    for (std::size_t i = 0; i < fr_.n; ++i)
      if (!items_[i].pinned) o_[i].center_px = to_px(body_[i]->GetPosition());
  }

  // Step 4, jams: where closeups are squeezed between the borders and each
  // other, Box2D settles with them pressed deep into one another. Shrink the
  // less important closeup of each such pair (most important last) and let
  // the physics go on, so the layout it ends with is one it can hold and a
  // re-layout from it stays put. Returns whether the last run settled.
  bool relieve_jams(int steps, bool settled) {
    const double jam_px = kJamDepthM / fr_.k;
    NeighbourGrid grid;
    for (int relief = 0; relief < p_.max_reliefs; ++relief) {
      std::vector<bool> shrink(fr_.n, false);
      bool any = false;
      grid.build(o_, 0.0);
      for (const auto& [i, j] : grid.pairs()) {
        if (items_[i].pinned && items_[j].pinned) continue;
        if (gap_between(o_[i], o_[j]).distance_px >= -jam_px) continue;
        std::size_t v = items_[j].importance <= items_[i].importance ? j : i;
        if (items_[v].pinned) v = v == i ? j : i;
        shrink[v] = any = true;
      }
      if (!any) break;
      for (std::size_t i = 0; i < fr_.n; ++i)
        if (shrink[i]) {
          scale(o_[i], kJamShrink);
          shape_body(i);
        }
      settled = simulate(steps, steps / 2);
      read_back();
    }
    return settled;
  }

 private:
  // World units: the image's longer side is kWorldSizeM (k m per px), well
  // inside the range Box2D is tuned for (its slop, 5 mm, is then ~0.13 px at 1024 px).
  b2Vec2 to_world(glm::dvec2 v) const { return b2Vec2(float(v.x * fr_.k), float(v.y * fr_.k)); }
  glm::dvec2 to_px(b2Vec2 v) const { return glm::dvec2(double(v.x) / fr_.k, double(v.y) / fr_.k); }

  void build_borders() {
    b2BodyDef bd;  // static
    b2Body* border = world_.CreateBody(&bd);
    b2FixtureDef fd;
    fd.friction = 0.0f;
    fd.restitution = 0.0f;
    const int w = fr_.w, h = fr_.h;
    // Image border: reversed order (negative area) so the chain's
    // one-sided normals point into the image.
    const b2Vec2 image[4] = {to_world({0, 0}), to_world({0, double(h)}), to_world({double(w), double(h)}),
                             to_world({double(w), 0})};
    b2ChainShape image_chain;
    image_chain.CreateLoop(image, 4);
    fd.shape = &image_chain;
    border->CreateFixture(&fd);
    // Overview silhouette: positive area so its normals point outwards; a
    // closeup whose centre is inside passes out freely and cannot re-enter.
    if (!fr_.hull.empty()) {
      std::vector<b2Vec2> hv;
      for (const glm::dvec2& v : fr_.hull) hv.push_back(to_world(v));
      b2ChainShape hull_chain;
      hull_chain.CreateLoop(hv.data(), int(hv.size()));
      fd.shape = &hull_chain;
      border->CreateFixture(&fd);
    }
  }

  void build_bodies(const std::vector<glm::dvec2>& sweep_from, const std::vector<bool>& at_rest) {
    for (std::size_t i = 0; i < fr_.n; ++i) {
      const Item& it = items_[i];
      b2BodyDef bd;
      bd.type = it.pinned ? b2_kinematicBody : b2_dynamicBody;
      bd.fixedRotation = true;  // rectangles stay axis-aligned
      bd.allowSleep = true;
      bd.awake = !at_rest[i];
      bd.linearDamping = float(p_.damping);
      glm::dvec2 start = o_[i].center_px;
      if (it.pinned && !sweep_from.empty() && finite2(sweep_from[i])) {
        const double dist = glm::distance(sweep_from[i], o_[i].center_px);
        // At most a fifth of the closeup's size per step, so it pushes the
        // others rather than tunnelling into them.
        const double per_step = std::max(0.2 * rho(o_[i]), 1.0);
        sweep_steps_[i] = int(std::ceil(dist / per_step));
        if (sweep_steps_[i] > 0) start = sweep_from[i];
        sweep_total_ = std::max(sweep_total_, sweep_steps_[i]);
      }
      bd.position = to_world(start);
      body_[i] = world_.CreateBody(&bd);
      shape_body(i);
      if (sweep_steps_[i] > 0) {
        const glm::dvec2 v = (o_[i].center_px - sweep_from[i]) / (sweep_steps_[i] * p_.time_step_s);
        body_[i]->SetLinearVelocity(b2Vec2(float(v.x * fr_.k), float(v.y * fr_.k)));
      }
    }
  }

  // (Re)builds body i's shape from o[i]; unit mass for dynamic bodies, so
  // the forces are the accelerations.
  void shape_body(std::size_t i) {
    const float min_extent = 4.0f * b2_linearSlop;
    b2Body* b = body_[i];
    if (b2Fixture* old = b->GetFixtureList()) b->DestroyFixture(old);
    b2FixtureDef fd;
    fd.friction = 0.0f;
    fd.restitution = 0.0f;
    fd.density = 1.0f;
    b2CircleShape circle;
    b2PolygonShape box;
    if (o_[i].shape == Shape::Circle) {
      circle.m_radius = std::max(float(o_[i].radius_px * fr_.k), min_extent);
      fd.shape = &circle;
    } else {
      box.SetAsBox(std::max(float(o_[i].half_px.x * fr_.k), min_extent),
                   std::max(float(o_[i].half_px.y * fr_.k), min_extent));
      fd.shape = &box;
    }
    b->CreateFixture(&fd);
    if (b->GetType() == b2_dynamicBody) {
      b2MassData md;
      md.mass = 1.0f;
      md.center = b2Vec2(0.0f, 0.0f);
      md.I = 1.0f;
      b->SetMassData(&md);
    }
  }

  // The closeups as they are at `step` (pinned ones where they were put,
  // swept ones on their way), and the neighbour lists (Verlet): each
  // closeup's list holds the closeups whose bounding boxes lay within
  // range + skin of its own when it was built, and is rebuilt once any
  // closeup has moved more than skin / 2 since, so it always contains every
  // closeup within range (sizes only shrink); the extra ones exert no
  // force, and the sums run in the same ascending order as over a fresh grid.
  void track_positions(int step) {
    for (std::size_t i = 0; i < fr_.n; ++i) {
      now_[i].center_px =
          items_[i].pinned && step >= sweep_steps_[i] ? o_[i].center_px : to_px(body_[i]->GetPosition());
      if (items_[i].pinned && step == sweep_steps_[i] && sweep_steps_[i] > 0) {
        body_[i]->SetLinearVelocity(b2Vec2(0.0f, 0.0f));
        body_[i]->SetTransform(to_world(o_[i].center_px), 0.0f);
      }
      now_[i].radius_px = o_[i].radius_px;
      now_[i].half_px = o_[i].half_px;
      if (glm::distance(now_[i].center_px, listed_at_[i]) > 0.5 * skin_) stale_ = true;
    }
    if (!stale_) return;
    grid_.build(now_, range_ + skin_);
    for (std::size_t i = 0; i < fr_.n; ++i) {
      listed_at_[i] = now_[i].center_px;
      if (items_[i].pinned) continue;
      grid_.near(now_[i], lists_[i], i);
      // The grid's cell-mates farther than that can not come within range
      // before the next rebuild (the gap between the boxes bounds the gap
      // between the outlines from below).
      const glm::dvec2 hi = half_extent(now_[i]);
      std::erase_if(lists_[i], [&](std::size_t k) {
        const glm::dvec2 apart = glm::abs(now_[k].center_px - now_[i].center_px) - hi - half_extent(now_[k]);
        return std::max(apart.x, apart.y) >= range_ + skin_;
      });
    }
    stale_ = false;
  }

  // A closeup that starts at rest takes its start as its equilibrium: the
  // forces on it count from those it felt there, so a neighbour that wakes
  // it moves it aside, not on to where the forces alone would have put it
  // (its start may come from a crossing move or the separation).
  void measure_rest_forces(const std::vector<bool>& at_rest) {
    rest_force_.assign(fr_.n, glm::dvec2(0.0));
    if (std::none_of(at_rest.begin(), at_rest.end(), [](bool b) { return b; })) return;
    NeighbourGrid grid;
    grid.build(now_, range_ + skin_);
    std::vector<std::size_t> near;
    for (std::size_t i = 0; i < fr_.n; ++i) {
      if (!at_rest[i] || items_[i].pinned) continue;
      grid.near(now_[i], near, i);
      rest_force_[i] = forces_on(i, now_, near, items_, fr_.hull, fr_.w, fr_.h, fr_.diag, range_, p_, hull_edge_[i]);
    }
  }

  void apply_forces(double temperature) {
    const double k = fr_.k;
    for (std::size_t i = 0; i < fr_.n; ++i) {
      if (items_[i].pinned || !body_[i]->IsAwake()) continue;
      const glm::dvec2 f = temperature * (forces_on(i, now_, lists_[i], items_, fr_.hull, fr_.w, fr_.h, fr_.diag,
                                                    range_, p_, hull_edge_[i]) - rest_force_[i]);
      body_[i]->ApplyForceToCenter(b2Vec2(float(f.x * k), float(f.y * k)), false);
    }
  }

  // The largest distance an unpinned closeup moved in the last step, px.
  double max_step_px() const {
    double v2 = 0.0;
    for (std::size_t i = 0; i < fr_.n; ++i)
      if (!items_[i].pinned) v2 = std::max(v2, double(body_[i]->GetLinearVelocity().LengthSquared()));
    return std::sqrt(v2) / fr_.k * p_.time_step_s;
  }

  // Mean kinetic energy per unpinned closeup, 0.5 v^2 with v in image
  // diagonals per second.
  double kinetic_energy() const {
    double energy = 0.0;
    for (std::size_t i = 0; i < fr_.n; ++i) {
      if (items_[i].pinned) continue;
      const b2Vec2 v = body_[i]->GetLinearVelocity();
      const double vx = v.x / fr_.k / fr_.diag, vy = v.y / fr_.k / fr_.diag;
      energy += 0.5 * (vx * vx + vy * vy);
    }
    return energy / double(dynamic_count_);
  }

  const Run& fr_;
  const Params& p_;
  const std::vector<Item>& items_;
  std::vector<Outline>& o_;
  Result& res_;
  b2World world_;
  std::vector<b2Body*> body_;
  std::vector<int> sweep_steps_;
  int sweep_total_ = 0;
  std::size_t dynamic_count_ = 0;
  std::vector<Outline> now_;
  NeighbourGrid grid_;
  double range_, skin_;
  std::vector<std::vector<std::size_t>> lists_;
  std::vector<glm::dvec2> listed_at_;
  std::vector<glm::dvec2> rest_force_;  // per closeup: the forces at its start when it started at rest
  std::vector<std::size_t> hull_edge_;  // per closeup: its nearest silhouette edge at the last force step
  bool stale_ = true;
};

// Which closeups steps 6 and 7 may move (unpinned, not started at rest),
// and every closeup's anchor.
void movable_and_anchors(const std::vector<Item>& items, const std::vector<bool>& at_rest, std::vector<bool>& movable,
                         std::vector<glm::dvec2>& anchors) {
  movable.assign(items.size(), false);
  anchors.assign(items.size(), glm::dvec2(0.0));
  for (std::size_t i = 0; i < items.size(); ++i) {
    movable[i] = !items[i].pinned && !at_rest[i];
    anchors[i] = items[i].anchor_px;
  }
}

// Step 6: fans that still cross: unpinned closeups that did not start at
// rest move to the nearest free spot (or, failing that, shrink) where they
// cross fewer.
void uncross(const Run& fr, const std::vector<Item>& items, const std::vector<bool>& at_rest,
             std::vector<Outline>& o) {
  std::vector<bool> movable;
  std::vector<glm::dvec2> anchors;
  movable_and_anchors(items, at_rest, movable, anchors);
  const double gap = std::max(fr.p.separation_margin_px, kUncrossGapPx);
  detail::move_off_crossings(o, anchors, movable, fr.hull, fr.w, fr.h, gap, kUncrossReachRadii, kUncrossRounds,
                             kUncrossTests);
  // Pairs in each other's place trade places (not those that had a place:
  // a re-layout keeps them where the reader saw them); what that frees
  // moves again.
  std::vector<bool> swappable = movable;
  for (std::size_t i = 0; i < fr.n; ++i) swappable[i] = movable[i] && !items[i].has_position;
  if (detail::swap_crossing_places(o, anchors, swappable, fr.hull, fr.w, fr.h, gap, 4 * int(fr.n)) > 0) {
    detail::move_off_crossings(o, anchors, movable, fr.hull, fr.w, fr.h, gap, kUncrossReachRadii, kUncrossRounds,
                               kUncrossTests);
    detail::swap_crossing_places(o, anchors, swappable, fr.hull, fr.w, fr.h, gap, 4 * int(fr.n));
  }
}

// Step 7: closeups that hide bright structure of the overview which no
// closeup shows move (or shrink) to hide less, crossing no more fans.
void uncover(const Run& fr, const std::vector<Item>& items, const std::vector<bool>& at_rest,
             std::vector<Outline>& o) {
  std::vector<bool> movable;
  std::vector<glm::dvec2> anchors;
  movable_and_anchors(items, at_rest, movable, anchors);
  const SaliencyCost cost(fr.in.saliency, fr.w, fr.h, shown_discs(items));
  detail::move_off_salient(o, anchors, movable, cost, fr.w, fr.h, std::max(fr.p.separation_margin_px, kUncrossGapPx),
                           kUncrossReachRadii);
}

// The result's items from the final outlines.
void write_result(const std::vector<Outline>& o, const std::vector<Outline>& unsqueezed, Result& res) {
  for (std::size_t i = 0; i < o.size(); ++i) {
    Item& it = res.items[i];
    it.center_px = o[i].center_px;
    it.has_position = true;
    const double full = rho(unsqueezed[i]);
    it.squeeze = full > 0.0 ? std::clamp(rho(o[i]) / full, 1e-9, 1.0) : 1.0;
    if (it.shape == Shape::Circle) {
      it.radius_px = o[i].radius_px;
      it.size_px = glm::dvec2(2.0 * o[i].radius_px);
    } else {
      it.size_px = 2.0 * o[i].half_px;
      it.radius_px = std::min(o[i].half_px.x, o[i].half_px.y);
    }
  }
}

}  // namespace

Result detail::run_layout(const Input& in, const std::vector<glm::dvec2>& sweep_from) {
  const auto t_start = std::chrono::steady_clock::now();
  validate(in);
  if (!sweep_from.empty() && sweep_from.size() != in.items.size())
    bad("sweep_from", "needs one entry per item");
  const Params& p = in.params;
  const int w = in.width, h = in.height;
  const double k = kWorldSizeM / std::max(w, h);
  // Chain vertices must be more than Box2D's slop apart.
  const Run fr{in, p, w, h, in.items.size(), std::hypot(double(w), double(h)), k,
                 simplify_convex(convex_hull(in.overview_hull, std::max(0.5, 4.0 * b2_linearSlop / k)), 0.5)};
  const std::size_t n = fr.n;

  Result res;
  std::vector<Outline> unsqueezed;
  std::vector<Outline> o = fit_sizes(fr, res, unsqueezed);
  start_positions(fr, res.fit_scale, o);
  res.stage_ms.start = ms_between(t_start, std::chrono::steady_clock::now());

  // A hand move in flight (a drag step) moves only the closeups within
  // reach of the moved one; the others hold still as if pinned, so a step
  // costs what its neighbourhood costs, not the whole layout.
  std::vector<Item> items = in.items;
  freeze_out_of_reach(items, o, sweep_from, p.distribution_range_frac * fr.diag * res.fit_scale);
  // A re-layout moves only what needs it: a closeup that had a position and
  // lies there free (inside the image, off the silhouette and the other
  // closeups) starts asleep, and only a closeup that touches it wakes it.
  const bool hand_move = std::any_of(sweep_from.begin(), sweep_from.end(), [](glm::dvec2 v) { return finite2(v); });
  const std::vector<bool> at_rest = hand_move ? std::vector<bool>(n, false) : resting(o, items, in.items, fr.hull, w, h);

  const bool any_dynamic = std::any_of(items.begin(), items.end(), [](const Item& it) { return !it.pinned; });
  if (any_dynamic && p.max_steps > 0) {
    Physics physics(fr, items, o, sweep_from, at_rest, res);
    // A drag step runs the move and a second of motion after it: the
    // viewer lays out again at the next mouse event, from where this one
    // ended, so the motion goes on over the following steps.
    const bool dragging = physics.sweep_total() > 0;
    const int drag_steps = int(std::ceil(kDragSeconds / p.time_step_s));
    const int budget = dragging ? std::min(p.max_steps, physics.sweep_total() + drag_steps) : p.max_steps;
    res.settled = physics.simulate(budget, p.cool_after_steps);
    physics.read_back();
    const int relief_steps = dragging ? drag_steps : std::max(200, p.max_steps / 4);
    res.settled = physics.relieve_jams(relief_steps, res.settled);
  } else {
    res.settled = true;
  }

  auto t = std::chrono::steady_clock::now();
  // Each stage's time, up to now.
  auto lap = [&t](double& ms) {
    const auto now = std::chrono::steady_clock::now();
    ms = ms_between(t, now);
    t = now;
  };
  separate(o, items, w, h, p.separation_margin_px);
  lap(res.stage_ms.separation);
  // Not during a hand move (the drag's own steps), nor without physics
  // (max_steps 0: the start and the separation alone).
  if (p.fan_order && !hand_move && p.max_steps > 0) uncross(fr, items, at_rest, o);
  lap(res.stage_ms.fan_order);
  if (!in.saliency.empty() && !hand_move && p.max_steps > 0) uncover(fr, items, at_rest, o);
  lap(res.stage_ms.saliency);
  write_result(o, unsqueezed, res);
  res.ms = ms_between(t_start, std::chrono::steady_clock::now());
  return res;
}

}  // namespace closeup::layout
