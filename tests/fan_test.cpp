// Fan geometry (paper 4, Equation 2) and the screen-domain geometry under it,
// against double-precision references and analytic answers.
#include <cmath>
#include <limits>
#include <numbers>

#include <gtest/gtest.h>

#include "layout/fan.h"
#include "layout/geometry.h"
#include "layout/scenes.h"

namespace closeup::layout {
namespace {

double cross(glm::dvec2 a, glm::dvec2 b) { return a.x * b.y - a.y * b.x; }
bool finite(glm::dvec2 v) { return std::isfinite(v.x) && std::isfinite(v.y); }

// Equation 2 literally, relative to the circle's centre. The paper gets
// y_t "by evaluating the circle function", which leaves its sign open; the
// mirrored formula below is the branch that lies on the circle and on the
// anchor's polar line t . a = r^2 (both checked). `plus` picks the '+' branch.
glm::dvec2 equation2(glm::dvec2 a, double r, bool plus) {
  const double d2 = a.x * a.x + a.y * a.y;
  const double root = std::sqrt(d2 - r * r);
  const double s = plus ? 1.0 : -1.0;
  const double xt = (a.x * r * r + s * a.y * r * root) / d2;
  const double yt = (a.y * r * r - s * a.x * r * root) / d2;  // same branch, mirrored
  // The paper evaluates the circle function for y_t; check that this branch
  // is the one on the circle and on the polar line.
  EXPECT_NEAR(xt * xt + yt * yt, r * r, 1e-9 * r * r);
  EXPECT_NEAR(xt * a.x + yt * a.y, r * r, 1e-9 * std::sqrt(d2) * r);
  return {xt, yt};
}

TEST(FanCircle, TangentPointsMatchEquation2) {
  SceneRng rng(7);
  for (int i = 0; i < 2000; ++i) {
    const glm::dvec2 c(1000.0 * rng.uniform(), 1000.0 * rng.uniform());
    const double r = 1.0 + 200.0 * rng.uniform();
    const double ang = 2.0 * std::numbers::pi * rng.uniform();
    const double d = r * (1.001 + 20.0 * rng.uniform());
    const glm::dvec2 a = d * glm::dvec2(std::cos(ang), std::sin(ang));
    const Fan f = fan_for_circle(c, r, c + a);
    ASSERT_TRUE(f.visible);
    const glm::dvec2 t0 = equation2(a, r, true), t1 = equation2(a, r, false);
    // Tolerance: 1e-9 of the scene size (coordinates up to ~5000 px).
    EXPECT_NEAR(f.p0.x, c.x + t0.x, 1e-9 * (d + 1000.0));
    EXPECT_NEAR(f.p0.y, c.y + t0.y, 1e-9 * (d + 1000.0));
    EXPECT_NEAR(f.p1.x, c.x + t1.x, 1e-9 * (d + 1000.0));
    EXPECT_NEAR(f.p1.y, c.y + t1.y, 1e-9 * (d + 1000.0));
    // Tangency: the radius is perpendicular to the line from the anchor.
    for (glm::dvec2 p : {f.p0, f.p1}) {
      EXPECT_NEAR(glm::length(p - c), r, 1e-9 * r);
      EXPECT_NEAR(glm::dot(p - c, c + a - p), 0.0, 1e-9 * r * d);
    }
    // Documented order: p0 on the positive side of the anchor->centre axis.
    EXPECT_GE(cross(c - f.anchor_px, f.p0 - f.anchor_px), 0.0);
    EXPECT_LE(cross(c - f.anchor_px, f.p1 - f.anchor_px), 0.0);
  }
}

TEST(FanCircle, VeryFarAnchorGivesTheDiameterPerpendicularToIt) {
  const glm::dvec2 c(300.0, 200.0);
  const double r = 50.0;
  for (double d : {1e6, 1e9, 1e12}) {
    const glm::dvec2 dir = glm::normalize(glm::dvec2(3.0, -4.0));
    const Fan f = fan_for_circle(c, r, c + d * dir);
    ASSERT_TRUE(f.visible);
    // The tangent points lie r^2 / d towards the anchor and
    // r sqrt(1 - (r/d)^2) to either side: as d -> inf, the diameter
    // perpendicular to the anchor's direction. Also against Equation 2.
    const glm::dvec2 perp(dir.y, -dir.x);
    const double side = r * std::sqrt(1.0 - (r / d) * (r / d));
    EXPECT_NEAR(glm::distance(f.p0, c + side * perp + dir * (r * r / d)), 0.0, 1e-9 * r);
    EXPECT_NEAR(glm::distance(f.p1, c - side * perp + dir * (r * r / d)), 0.0, 1e-9 * r);
    const glm::dvec2 t0 = equation2(d * dir, r, true);
    EXPECT_NEAR(glm::distance(f.p0, c + t0), 0.0, 1e-9 * r);
  }
}

TEST(FanCircle, AnchorOnInsideOrAtCentreGivesNoFanAndNoNaN) {
  const glm::dvec2 c(100.0, 100.0);
  const double r = 40.0;
  const glm::dvec2 anchors[] = {c + glm::dvec2(40.0, 0.0),                  // on
                                c + glm::dvec2(0.0, -40.0),                 // on
                                c + 40.0 * glm::normalize(glm::dvec2(1, 1)),  // on (rounded)
                                c + glm::dvec2(10.0, 5.0),                  // inside
                                c};                                         // centre
  for (const glm::dvec2 a : anchors) {
    const Fan f = fan_for_circle(c, r, a);
    EXPECT_FALSE(f.visible);
    EXPECT_TRUE(finite(f.p0) && finite(f.p1));
    EXPECT_EQ(f.p0, a);
    EXPECT_EQ(f.p1, a);
    EXPECT_EQ(fan_coverage(f, a), 0.0);
  }
}

TEST(FanCircle, JustOutsideTheBorderBothPointsMeetAtTheAnchor) {
  const glm::dvec2 c(0.0, 0.0);
  const double r = 100.0;
  const glm::dvec2 a(r * (1.0 + 1e-12), 0.0);
  const Fan f = fan_for_circle(c, r, a);
  ASSERT_TRUE(f.visible);
  // Tangent points are ~ r sqrt(2e-12) = 1.4e-4 px from the anchor.
  EXPECT_LT(glm::distance(f.p0, a), 1e-3);
  EXPECT_LT(glm::distance(f.p1, a), 1e-3);
  // '+' branch of Equation 2 with a_y = 0: y_t = -a_x r sqrt(d^2 - r^2) / d^2 < 0.
  EXPECT_LT(f.p0.y, 0.0);
  EXPECT_NEAR(f.p0.y, -f.p1.y, 1e-12);
}

TEST(FanCircle, RadiusZeroOrNonFiniteInputsGiveNoFan) {
  const glm::dvec2 c(10.0, 10.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const Fan f : {fan_for_circle(c, 0.0, {50.0, 50.0}), fan_for_circle(c, -3.0, {50.0, 50.0}),
                      fan_for_circle(c, nan, {50.0, 50.0}), fan_for_circle(c, 5.0, {nan, 50.0})}) {
    EXPECT_FALSE(f.visible);
    EXPECT_EQ(fan_coverage(f, {30.0, 30.0}), 0.0);
  }
}

TEST(FanRect, AttachesToTheExtremalCorners) {
  const glm::dvec2 c(200.0, 150.0), size(120.0, 60.0);
  SceneRng rng(11);
  for (int i = 0; i < 2000; ++i) {
    const glm::dvec2 a(-300.0 + 1000.0 * rng.uniform(), -300.0 + 800.0 * rng.uniform());
    const Fan f = fan_for_rect(c, size, a);
    const bool inside = std::abs(a.x - c.x) <= 60.0 && std::abs(a.y - c.y) <= 30.0;
    ASSERT_EQ(f.visible, !inside);
    if (inside) continue;
    // Both points are corners, and every corner lies in the wedge between
    // the rays anchor->p1 and anchor->p0 (brute force over the four).
    const glm::dvec2 h = 0.5 * size;
    for (glm::dvec2 p : {f.p0, f.p1})
      EXPECT_TRUE(std::abs(std::abs(p.x - c.x) - h.x) < 1e-12 && std::abs(std::abs(p.y - c.y) - h.y) < 1e-12);
    for (glm::dvec2 s : {glm::dvec2(-1, -1), glm::dvec2(1, -1), glm::dvec2(1, 1), glm::dvec2(-1, 1)}) {
      const glm::dvec2 q = c + s * h;
      EXPECT_LE(cross(f.p0 - a, q - a), 1e-9) << "corner outside the wedge";
      EXPECT_GE(cross(f.p1 - a, q - a), -1e-9) << "corner outside the wedge";
    }
  }
}

TEST(FanCoverage, OneWhereInsideZeroOutsideHalfOnTheBorderLinearRamp) {
  const Fan f = fan_for_circle({100.0, 0.0}, 30.0, {0.0, 0.0});
  ASSERT_TRUE(f.visible);
  EXPECT_EQ(fan_coverage(f, {60.0, 0.0}), 1.0);   // deep inside the triangle
  EXPECT_EQ(fan_coverage(f, {-5.0, 0.0}), 0.0);   // behind the apex
  EXPECT_EQ(fan_coverage(f, {60.0, 60.0}), 0.0);  // beside it
  // On the edge anchor->p0, and 0.25 px to either side of it.
  const glm::dvec2 mid = 0.5 * (f.anchor_px + f.p0);
  const glm::dvec2 e = glm::normalize(f.p0 - f.anchor_px);
  const glm::dvec2 out(-e.y, e.x);  // away from the triangle (p1 is on the other side)
  const double sign = glm::dot(out, f.p1 - mid) > 0.0 ? -1.0 : 1.0;
  EXPECT_NEAR(fan_coverage(f, mid), 0.5, 1e-12);
  EXPECT_NEAR(fan_coverage(f, mid + sign * 0.25 * out), 0.25, 1e-12);
  EXPECT_NEAR(fan_coverage(f, mid - sign * 0.25 * out), 0.75, 1e-12);
}

TEST(FanCoverage, FanAndCircleTogetherAreTheHullOfAnchorAndCircle) {
  // A point in the convex hull of anchor and disc is in the fan triangle or
  // in the disc; a point outside the hull is in neither.
  const glm::dvec2 c(300.0, 300.0), a(80.0, 140.0);
  const double r = 70.0;
  const Fan f = fan_for_circle(c, r, a);
  std::vector<glm::dvec2> pts = {a};
  for (int i = 0; i < 720; ++i) {
    const double t = i * std::numbers::pi / 360.0;
    pts.push_back(c + r * glm::dvec2(std::cos(t), std::sin(t)));
  }
  const std::vector<glm::dvec2> hull = convex_hull(pts, 0.0);
  SceneRng rng(3);
  int checked = 0;
  for (int i = 0; i < 20000; ++i) {
    const glm::dvec2 p(500.0 * rng.uniform(), 500.0 * rng.uniform());
    const double dh = distance_to_convex(hull, p).distance_px;
    if (std::abs(dh) < 0.1) continue;  // the polygon approximates the disc to ~0.007 px
    const bool in_union = fan_signed_distance(f, p) < 0.0 || glm::distance(p, c) < r;
    EXPECT_EQ(in_union, dh < 0.0) << p.x << "," << p.y;
    ++checked;
  }
  EXPECT_GT(checked, 19000);
}

// --- geometry under the fans and the layout --------------------------------

TEST(Geometry, GapsBetweenShapesAreTheShortestBorderDistances) {
  Outline a{Shape::Circle, {0.0, 0.0}, 10.0, {}};
  Outline b{Shape::Circle, {30.0, 40.0}, 15.0, {}};
  Gap g = gap_between(a, b);
  EXPECT_NEAR(g.distance_px, 50.0 - 25.0, 1e-12);
  EXPECT_NEAR(g.normal.x, 0.6, 1e-12);
  EXPECT_NEAR(g.normal.y, 0.8, 1e-12);
  // Rect/rect diagonal: corners (10,10) and (13,14) -> distance 5.
  Outline r1{Shape::Rect, {0.0, 0.0}, 0.0, {10.0, 10.0}};
  Outline r2{Shape::Rect, {23.0, 24.0}, 0.0, {10.0, 10.0}};
  g = gap_between(r1, r2);
  EXPECT_NEAR(g.distance_px, 5.0, 1e-12);
  EXPECT_NEAR(g.normal.x, 0.6, 1e-12);
  // Overlapping rects: least penetration axis.
  r2.center_px = {15.0, 2.0};
  g = gap_between(r1, r2);
  EXPECT_NEAR(g.distance_px, -5.0, 1e-12);
  EXPECT_EQ(g.normal, glm::dvec2(1.0, 0.0));
  // Circle against a rectangle's corner and, from the other side, its face.
  Outline c{Shape::Circle, {13.0, 14.0}, 2.0, {}};
  g = gap_between(r1, c);
  EXPECT_NEAR(g.distance_px, 3.0, 1e-12);
  g = gap_between(c, r1);
  EXPECT_NEAR(g.normal.x, -0.6, 1e-12);
  c.center_px = {0.0, 8.0};  // centre inside the rect, 2 px from the top face... y+ face at 10
  g = gap_between(r1, c);
  EXPECT_NEAR(g.distance_px, -(2.0 + 2.0), 1e-12);
  EXPECT_EQ(g.normal, glm::dvec2(0.0, 1.0));
  // Coincident centres use the fallback and stay finite.
  g = gap_between(a, a, {0.0, -1.0});
  EXPECT_EQ(g.normal, glm::dvec2(0.0, -1.0));
  EXPECT_NEAR(g.distance_px, -20.0, 1e-12);
}

TEST(Geometry, OverlapAreasMatchAnalyticValues) {
  const double pi = std::numbers::pi;
  // Circle centred on a rectangle's corner, rectangle larger than the circle: a quarter.
  Outline c{Shape::Circle, {100.0, 100.0}, 20.0, {}};
  Outline r{Shape::Rect, {150.0, 150.0}, 0.0, {50.0, 50.0}};
  EXPECT_NEAR(overlap_area(c, r), pi * 400.0 / 4.0, 1e-6 * pi * 400.0);
  // Centred on an edge: a half.
  c.center_px = {150.0, 100.0};
  EXPECT_NEAR(overlap_area(c, r), pi * 400.0 / 2.0, 1e-6 * pi * 400.0);
  // Fully inside.
  c.center_px = {150.0, 150.0};
  EXPECT_NEAR(overlap_area(c, r), pi * 400.0, 1e-6 * pi * 400.0);
  // Two unit-distance circles of radius 1: lens area 2 pi / 3 - sqrt(3) / 2.
  Outline a{Shape::Circle, {0.0, 0.0}, 1.0, {}}, b{Shape::Circle, {1.0, 0.0}, 1.0, {}};
  EXPECT_NEAR(overlap_area(a, b), 2.0 * pi / 3.0 - std::sqrt(3.0) / 2.0, 1e-12);
  Outline r1{Shape::Rect, {0.0, 0.0}, 0.0, {2.0, 1.0}}, r2{Shape::Rect, {3.0, 1.5}, 0.0, {2.0, 1.0}};
  EXPECT_NEAR(overlap_area(r1, r2), 1.0 * 0.5, 1e-12);
  r2.center_px = {4.0, 0.0};  // touching
  EXPECT_EQ(overlap_area(r1, r2), 0.0);
}

TEST(Geometry, HullOfMaskEnclosesEveryForegroundPixel) {
  const int w = 64, h = 48;
  std::vector<std::uint8_t> alpha(w * h, 0);
  // A filled rectangle: its hull is exactly its outline.
  for (int y = 10; y < 20; ++y)
    for (int x = 5; x < 30; ++x) alpha[y * w + x] = 200;
  std::vector<glm::dvec2> hull = convex_hull_of_mask(alpha.data(), w, h, 100);
  ASSERT_EQ(hull.size(), 4u);
  EXPECT_NEAR(signed_area(hull), 25.0 * 10.0, 1e-12);
  // Below the threshold: nothing.
  EXPECT_TRUE(convex_hull_of_mask(alpha.data(), w, h, 200).empty());
  // The body scene's ellipse: all foreground pixels inside, area within 1%.
  const Scene s = body_scene(0, 1, 256, 256);
  hull = s.input.overview_hull;
  ASSERT_GE(hull.size(), 8u);
  EXPECT_GT(signed_area(hull), 0.0);
  for (int y = 0; y < 256; ++y)
    for (int x = 0; x < 256; ++x)
      if (s.alpha[y * 256 + x]) {
        EXPECT_LT(distance_to_convex(hull, {x + 0.5, y + 0.5}).distance_px, 0.0);
      }
  // The hull wraps whole pixels, so it exceeds the ellipse by less than
  // one pixel along the perimeter (Ramanujan's approximation).
  const double a = 0.225 * 256, b = 0.40 * 256;
  const double ellipse = std::numbers::pi * a * b;
  const double perimeter = std::numbers::pi * (3.0 * (a + b) - std::sqrt((3.0 * a + b) * (a + 3.0 * b)));
  EXPECT_GT(signed_area(hull), ellipse);
  EXPECT_LT(signed_area(hull), ellipse + perimeter);
}

TEST(FanCrossing, WedgesCrossWhereTheirLeaderEdgesDo) {
  // Anchors left and right, closeups swapped: the leaders form an X.
  const Fan a = fan_for_circle({300.0, 100.0}, 20.0, {100.0, 300.0});
  const Fan b = fan_for_circle({100.0, 100.0}, 20.0, {300.0, 300.0});
  EXPECT_TRUE(fans_cross(a, b));
  EXPECT_TRUE(fans_cross(b, a));
  // The same closeups over their own anchors: side by side, no crossing.
  const Fan c = fan_for_circle({100.0, 100.0}, 20.0, {100.0, 300.0});
  const Fan d = fan_for_circle({300.0, 100.0}, 20.0, {300.0, 300.0});
  EXPECT_FALSE(fans_cross(c, d));
  // Centre lines that miss each other while the wedges cross: the thin
  // fan's anchor lies inside the wide fan, its leaders leave it sideways.
  const Fan wide = fan_for_circle({200.0, 100.0}, 60.0, {200.0, 300.0});
  const Fan thin = fan_for_circle({330.0, 160.0}, 10.0, {225.0, 200.0});
  EXPECT_FALSE(segments_cross(wide.anchor_px, {200.0, 100.0}, thin.anchor_px, {330.0, 160.0}));
  EXPECT_TRUE(fans_cross(wide, thin));
  // An invisible fan (anchor inside its closeup) crosses nothing.
  const Fan hidden = fan_for_circle({200.0, 200.0}, 50.0, {210.0, 200.0});
  EXPECT_FALSE(hidden.visible);
  EXPECT_FALSE(fans_cross(hidden, a));
}

TEST(FanCrossing, AgreesWithItsFourLeaderEdgeTestsOnRandomFans) {
  // fans_cross against its definition: some leader edge of one properly
  // crosses some leader edge of the other (segments_cross, four pairs).
  // Half the scenes snap anchors and closeups to a 16 px grid, so that
  // anchors on another leader's line and collinear edges occur too.
  SceneRng rng(11);
  int crossing = 0;
  for (int t = 0; t < 20000; ++t) {
    const bool snap = t % 2 == 1;
    auto coord = [&](double span) { return snap ? 16.0 * std::floor(rng.uniform() * span / 16.0) : rng.uniform() * span; };
    auto fan = [&] {
      const glm::dvec2 anchor(coord(512.0), coord(512.0)), centre(coord(512.0), coord(512.0));
      return rng.uniform() < 0.5 ? fan_for_circle(centre, 8.0 + coord(64.0), anchor)
                                 : fan_for_rect(centre, {16.0 + coord(96.0), 16.0 + coord(96.0)}, anchor);
    };
    const Fan a = fan(), b = fan();
    bool reference = false;
    if (a.visible && b.visible)
      for (const glm::dvec2 pa : {a.p0, a.p1})
        for (const glm::dvec2 pb : {b.p0, b.p1}) reference |= segments_cross(a.anchor_px, pa, b.anchor_px, pb);
    ASSERT_EQ(fans_cross(a, b), reference) << "pair " << t;
    ASSERT_EQ(fans_cross(b, a), reference) << "pair " << t;
    crossing += reference ? 1 : 0;
  }
  // Both answers occur often enough to mean something.
  EXPECT_GT(crossing, 2000);
  EXPECT_LT(crossing, 18000);
}

TEST(Geometry, ClampIntoImageMovesThenShrinks) {
  Outline o{Shape::Rect, {-10.0, 50.0}, 0.0, {20.0, 10.0}};
  EXPECT_TRUE(clamp_into_image(o, 100, 100));
  EXPECT_EQ(o.center_px, glm::dvec2(20.0, 50.0));
  o = {Shape::Circle, {50.0, 50.0}, 80.0, {}};
  EXPECT_TRUE(clamp_into_image(o, 100, 60));
  EXPECT_NEAR(o.radius_px, 30.0, 1e-12);
  EXPECT_GE(gap_to_image(o, 100, 60).distance_px, -1e-12);
}

}  // namespace
}  // namespace closeup::layout
