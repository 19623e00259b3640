// Fan geometry (paper 4): the fan ties a closeup to its anchor's projection
// in the overview. It is the triangle (anchor, p0, p1); the closeup is drawn
// over it, so together they form the convex hull of anchor and closeup.
// The composite kernel draws it; fan_coverage is the CPU reference of one
// pixel's coverage that the kernel is tested against.
#pragma once

#include <glm/glm.hpp>

#include "layout/geometry.h"

namespace closeup::layout {

struct Fan {
  // false when the anchor lies inside or on the closeup (or the closeup has
  // no area): no fan, only the anchor marker. p0 = p1 = anchor then.
  bool visible = false;
  glm::dvec2 anchor_px{0.0};  // fan apex, px
  // Attachment points on the closeup, px. Ordered so that
  // cross(center - anchor, p0 - anchor) >= 0 >= cross(center - anchor, p1 - anchor)
  // (for circles p0 is the '+' branch of Equation 2).
  glm::dvec2 p0{0.0}, p1{0.0};
};

// Circles: the two tangent points of Equation 2. With a = anchor - center,
// d^2 = |a|^2 > r^2:
//   x_t = (a_x r^2 +- a_y r sqrt(d^2 - r^2)) / d^2,
//   y_t = (a_y r^2 -+ a_x r sqrt(d^2 - r^2)) / d^2   (relative to center).
// Computed as (r/d)^2 a +- (r/d) sqrt((d - r)(d + r))/d (a_y, -a_x), which is
// the same value without the cancellation of d^2 - r^2 near the border.
Fan fan_for_circle(glm::dvec2 center_px, double radius_px, glm::dvec2 anchor_px);

// Rectangles (axis-aligned, centre and full size): the two corners extremal
// in angle as seen from the anchor.
Fan fan_for_rect(glm::dvec2 center_px, glm::dvec2 size_px, glm::dvec2 anchor_px);

// Either, from an outline.
Fan fan_for(const Outline& o, glm::dvec2 anchor_px);

// True when two fans cross as drawn: a leader edge of one (anchor to p0 or
// anchor to p1) crosses a leader edge of the other at a point interior to
// both. Invisible fans cross nothing; fans that only touch do not cross.
bool fans_cross(const Fan& a, const Fan& b);

// A fan's bounding box (anchor and both tangent points): fans whose boxes
// do not meet cannot cross, so the exact test runs only where they do.
struct FanBox {
  glm::dvec2 lo, hi;
};
FanBox box_of(const Fan& f);
bool boxes_meet(const FanBox& a, const FanBox& b);

// Signed distance (px, negative inside) from p to the fan triangle; +inf for
// an invisible fan.
double fan_signed_distance(const Fan& fan, glm::dvec2 p);

// Anti-aliased coverage in [0, 1] of the fan at point p (px; pass a pixel's
// centre, (x + 0.5, y + 0.5)): clamp(0.5 - signed_distance, 0, 1), i.e. a one
// pixel wide linear ramp centred on the border. 0 for an invisible fan.
double fan_coverage(const Fan& fan, glm::dvec2 p);

}  // namespace closeup::layout
