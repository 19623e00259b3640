#include "layout/shadow.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace closeup::layout {

double normalise_depth(double depth, double near_depth, double far_depth) {
  if (std::isnan(depth)) return 1.0;
  if (!(far_depth > near_depth)) return 0.5;
  return std::clamp((depth - near_depth) / (far_depth - near_depth), 0.0, 1.0);
}

double shadow_lift(double depth_norm, const ShadowParams& p) {
  const double t = std::isnan(depth_norm) ? 1.0 : std::clamp(depth_norm, 0.0, 1.0);
  const double ratio = std::clamp(p.far_ratio, 1e-6, 1.0);
  return 1.0 / (1.0 + (1.0 / ratio - 1.0) * t);
}

Shadow shadow_for(const Outline& o, glm::dvec2 anchor, double depth_norm, const ShadowParams& p) {
  Shadow s;
  const double rho = o.shape == Shape::Circle ? o.radius_px : std::sqrt(o.half_px.x * o.half_px.y);
  const glm::dvec2 away = o.center_px - anchor;
  const double len = glm::length(away);
  s.direction = len > 0.0 && std::isfinite(len) ? away / len : glm::dvec2(std::sqrt(0.5), std::sqrt(0.5));
  s.offset_px = std::max(p.offset_near_radii, 0.0) * rho * shadow_lift(depth_norm, p);
  s.center_px = o.center_px + s.direction * s.offset_px;
  const double growth = std::clamp(p.growth, 0.0, 1.0);
  if (o.shape == Shape::Circle) {
    // scale^2 - 1 = (growth offset / r)^2 keeps the shadow disc behind both
    // tangent lines: at a tangent point |t - (c + o e)|^2 >= r^2 + o^2.
    const double g = rho > 0.0 ? growth * s.offset_px / rho : 0.0;
    s.scale = std::sqrt(1.0 + g * g);
    s.band_px = s.offset_px + (s.scale - 1.0) * rho;
  } else {
    // Rectangles: on each side that faces the anchor the shift away from it
    // must outgrow the enlargement, so the shadow stays behind that side.
    const glm::dvec2 h = o.half_px, rel = anchor - o.center_px;
    double g = std::numeric_limits<double>::infinity();
    if (std::abs(rel.x) > h.x && h.x > 0.0) g = std::min(g, s.offset_px * std::abs(s.direction.x) / h.x);
    if (std::abs(rel.y) > h.y && h.y > 0.0) g = std::min(g, s.offset_px * std::abs(s.direction.y) / h.y);
    if (!std::isfinite(g)) g = rho > 0.0 ? s.offset_px / rho : 0.0;  // anchor inside: no fan
    s.scale = 1.0 + growth * g;
    s.band_px = std::max(s.offset_px * std::abs(s.direction.x) + (s.scale - 1.0) * h.x,
                         s.offset_px * std::abs(s.direction.y) + (s.scale - 1.0) * h.y);
  }
  return s;
}

Outline shadow_outline(const Outline& o, const Shadow& s) {
  Outline r = o;
  r.center_px = s.center_px;
  scale(r, s.scale);
  return r;
}

double shadow_alpha(const Outline& o, const Shadow& s, glm::dvec2 p) {
  if (!(s.band_px > 0.0)) return 0.0;
  const double sd = signed_distance(shadow_outline(o, s), p);
  return std::clamp(-sd / s.band_px, 0.0, 1.0);
}

}  // namespace closeup::layout
