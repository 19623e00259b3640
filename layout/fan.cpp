#include "layout/fan.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace closeup::layout {

namespace {

Fan hidden(glm::dvec2 anchor) {
  Fan f;
  f.visible = false;
  f.anchor_px = f.p0 = f.p1 = anchor;
  return f;
}

double cross(glm::dvec2 a, glm::dvec2 b) { return a.x * b.y - a.y * b.x; }

}  // namespace

Fan fan_for_circle(glm::dvec2 center, double r, glm::dvec2 anchor) {
  if (!(r > 0.0) || !std::isfinite(r)) return hidden(anchor);
  const glm::dvec2 a = anchor - center;
  const double d = std::hypot(a.x, a.y);
  if (!(d > r) || !std::isfinite(d)) return hidden(anchor);  // inside or on the circle
  const double q = r / d;
  const double s = q * std::sqrt((d - r) * (d + r)) / d;
  const glm::dvec2 along = a * (q * q);
  const glm::dvec2 across(a.y * s, -a.x * s);
  Fan f;
  f.visible = true;
  f.anchor_px = anchor;
  f.p0 = center + along + across;
  f.p1 = center + along - across;
  return f;
}

Fan fan_for_rect(glm::dvec2 center, glm::dvec2 size, glm::dvec2 anchor) {
  const glm::dvec2 h = 0.5 * size;
  if (!(h.x > 0.0 && h.y > 0.0)) return hidden(anchor);
  const glm::dvec2 rel = anchor - center;
  if (std::abs(rel.x) <= h.x && std::abs(rel.y) <= h.y) return hidden(anchor);  // inside or on
  const glm::dvec2 dir = center - anchor;
  const glm::dvec2 corners[4] = {center + glm::dvec2(-h.x, -h.y), center + glm::dvec2(h.x, -h.y),
                                 center + glm::dvec2(h.x, h.y), center + glm::dvec2(-h.x, h.y)};
  // Seen from outside, all corners lie within less than half a turn of the
  // direction to the centre, so the angle relative to it orders them.
  double amax = -std::numeric_limits<double>::infinity(), amin = -amax;
  Fan f;
  f.visible = true;
  f.anchor_px = anchor;
  for (const glm::dvec2& c : corners) {
    const glm::dvec2 v = c - anchor;
    const double ang = std::atan2(cross(dir, v), glm::dot(dir, v));
    if (ang > amax) {
      amax = ang;
      f.p0 = c;
    }
    if (ang < amin) {
      amin = ang;
      f.p1 = c;
    }
  }
  return f;
}

Fan fan_for(const Outline& o, glm::dvec2 anchor) {
  return o.shape == Shape::Circle ? fan_for_circle(o.center_px, o.radius_px, anchor)
                                  : fan_for_rect(o.center_px, 2.0 * o.half_px, anchor);
}

FanBox box_of(const Fan& f) {
  return {glm::min(f.anchor_px, glm::min(f.p0, f.p1)), glm::max(f.anchor_px, glm::max(f.p0, f.p1))};
}

bool boxes_meet(const FanBox& a, const FanBox& b) {
  return a.lo.x <= b.hi.x && b.lo.x <= a.hi.x && a.lo.y <= b.hi.y && b.lo.y <= a.hi.y;
}

bool fans_cross(const Fan& a, const Fan& b) {
  if (!a.visible || !b.visible) return false;
  // segments_cross(A, pa, B, pb) for the four pairs of leader edges, with
  // the sides that two pairs share computed once: edge A-pa's side of B,
  // edge B-pb's side of A (the same products as segments_cross).
  const glm::dvec2 ea[2] = {a.p0, a.p1}, eb[2] = {b.p0, b.p1};
  const glm::dvec2 A = a.anchor_px, B = b.anchor_px;
  auto straddle = [](double s, double t) { return (s > 0.0 && t < 0.0) || (s < 0.0 && t > 0.0); };
  double b_side_of_a[2];  // edge B-pb's side of A
  bool b_known[2] = {false, false};
  for (const glm::dvec2& pa : ea) {
    const glm::dvec2 ua = pa - A;
    const double side_b = cross(ua, B - A);
    if (side_b == 0.0) continue;  // B on the line: straddles nothing
    for (int e = 0; e < 2; ++e) {
      if (!straddle(side_b, cross(ua, eb[e] - A))) continue;
      const glm::dvec2 ub = eb[e] - B;
      if (!b_known[e]) {
        b_side_of_a[e] = cross(ub, A - B);
        b_known[e] = true;
      }
      if (straddle(b_side_of_a[e], cross(ub, pa - B))) return true;
    }
  }
  return false;
}

double fan_signed_distance(const Fan& fan, glm::dvec2 p) {
  if (!fan.visible) return std::numeric_limits<double>::infinity();
  const glm::dvec2 tri[3] = {fan.anchor_px, fan.p0, fan.p1};
  return signed_distance_convex_any(tri, 3, p);
}

double fan_coverage(const Fan& fan, glm::dvec2 p) {
  if (!fan.visible) return 0.0;
  return std::clamp(0.5 - fan_signed_distance(fan, p), 0.0, 1.0);
}

}  // namespace closeup::layout
