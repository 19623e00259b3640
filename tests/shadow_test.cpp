// Depth shadows (paper 3.1, 4): offset and size fall with the anchor's
// depth, the light in the anchor keeps the shadow off the fan, alpha ramps
// linearly over the visible band.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "layout/fan.h"
#include "layout/scenes.h"
#include "layout/shadow.h"

namespace closeup::layout {
namespace {

const Outline kCircle{Shape::Circle, {400.0, 300.0}, 60.0, {}};
const Outline kRect{Shape::Rect, {400.0, 300.0}, 0.0, {80.0, 45.0}};

TEST(Shadow, NormaliseDepthClampsAndHandlesMissingDepth) {
  EXPECT_EQ(normalise_depth(10.0, 10.0, 30.0), 0.0);
  EXPECT_NEAR(normalise_depth(15.0, 10.0, 30.0), 0.25, 1e-15);
  EXPECT_EQ(normalise_depth(30.0, 10.0, 30.0), 1.0);
  EXPECT_EQ(normalise_depth(-5.0, 10.0, 30.0), 0.0);
  EXPECT_EQ(normalise_depth(99.0, 10.0, 30.0), 1.0);
  EXPECT_EQ(normalise_depth(std::numeric_limits<double>::quiet_NaN(), 10.0, 30.0), 1.0);
  EXPECT_EQ(normalise_depth(12.0, 20.0, 20.0), 0.5);
}

TEST(Shadow, OffsetAndSizeFallStrictlyWithDepth) {
  const ShadowParams p;
  for (const Outline& o : {kCircle, kRect}) {
    const glm::dvec2 anchor = o.center_px + glm::dvec2(-250.0, -120.0);
    Shadow prev = shadow_for(o, anchor, 0.0, p);
    const double rho = o.shape == Shape::Circle ? o.radius_px : std::sqrt(o.half_px.x * o.half_px.y);
    EXPECT_NEAR(prev.offset_px, p.offset_near_radii * rho, 1e-12);
    for (int k = 1; k <= 100; ++k) {
      const Shadow s = shadow_for(o, anchor, k / 100.0, p);
      EXPECT_LT(s.offset_px, prev.offset_px) << "depth " << k / 100.0;
      EXPECT_LT(s.scale, prev.scale) << "depth " << k / 100.0;
      EXPECT_GE(s.scale, 1.0);
      prev = s;
    }
    EXPECT_NEAR(prev.offset_px, p.far_ratio * p.offset_near_radii * rho, 1e-12);
    // Inversely proportional to depth measured from a point in front of the
    // scene: 1 / offset is affine in depth.
    const double i0 = 1.0 / shadow_for(o, anchor, 0.0, p).offset_px;
    const double i5 = 1.0 / shadow_for(o, anchor, 0.5, p).offset_px;
    const double i1 = 1.0 / shadow_for(o, anchor, 1.0, p).offset_px;
    EXPECT_NEAR(i5, 0.5 * (i0 + i1), 1e-12 * i1);
  }
}

TEST(Shadow, DisplacedAwayFromTheAnchor) {
  SceneRng rng(5);
  for (int i = 0; i < 200; ++i) {
    const glm::dvec2 anchor(800.0 * rng.uniform(), 600.0 * rng.uniform());
    for (const Outline& o : {kCircle, kRect}) {
      const Shadow s = shadow_for(o, anchor, rng.uniform());
      const glm::dvec2 away = glm::normalize(o.center_px - anchor);
      EXPECT_NEAR(glm::dot(s.direction, away), 1.0, 1e-12);
      EXPECT_NEAR(glm::distance(s.center_px, o.center_px + away * s.offset_px), 0.0, 1e-9);
    }
  }
  // Anchor at the centre: a defined direction (down-right), no NaN.
  const Shadow s = shadow_for(kCircle, kCircle.center_px, 0.3);
  EXPECT_NEAR(s.direction.x, std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(s.direction.y, std::sqrt(0.5), 1e-15);
  EXPECT_TRUE(std::isfinite(s.center_px.x) && std::isfinite(s.band_px));
}

TEST(Shadow, NeverCoversTheFan) {
  // Points of the fan triangle outside the closeup get no shadow, for
  // anchors all around, near and far, at every depth.
  SceneRng rng(9);
  int samples = 0;
  for (int i = 0; i < 300; ++i) {
    const double ang = 6.283185307179586 * rng.uniform();
    const double dist = 70.0 + 600.0 * rng.uniform();
    for (const Outline& o : {kCircle, kRect}) {
      const glm::dvec2 anchor = o.center_px + dist * glm::dvec2(std::cos(ang), std::sin(ang));
      const Fan f = fan_for(o, anchor);
      if (!f.visible) continue;
      const double depth = (i % 11) / 10.0;
      const Shadow s = shadow_for(o, anchor, depth);
      for (int k = 0; k < 200; ++k) {
        double u = rng.uniform(), v = rng.uniform();
        if (u + v > 1.0) {
          u = 1.0 - u;
          v = 1.0 - v;
        }
        const glm::dvec2 p = f.anchor_px + u * (f.p0 - f.anchor_px) + v * (f.p1 - f.anchor_px);
        if (signed_distance(o, p) <= 1e-9) continue;  // under the closeup
        EXPECT_EQ(shadow_alpha(o, s, p), 0.0) << "anchor " << anchor.x << "," << anchor.y << " depth " << depth;
        ++samples;
      }
    }
  }
  EXPECT_GT(samples, 20000);
}

TEST(Shadow, AlphaFallsLinearlyFromOneToZeroAcrossTheBand) {
  const glm::dvec2 anchor = kCircle.center_px + glm::dvec2(-300.0, 0.0);  // shadow falls to +x
  const Shadow s = shadow_for(kCircle, anchor, 0.2);
  ASSERT_GT(s.band_px, 0.0);
  const glm::dvec2 e(1.0, 0.0);
  const glm::dvec2 inner = kCircle.center_px + e * kCircle.radius_px;          // closeup border
  const glm::dvec2 outer = s.center_px + e * (kCircle.radius_px * s.scale);   // shadow border
  EXPECT_NEAR(glm::distance(inner, outer), s.band_px, 1e-9);
  EXPECT_NEAR(shadow_alpha(kCircle, s, inner), 1.0, 1e-9);
  EXPECT_NEAR(shadow_alpha(kCircle, s, outer), 0.0, 1e-9);
  EXPECT_NEAR(shadow_alpha(kCircle, s, 0.5 * (inner + outer)), 0.5, 1e-9);
  EXPECT_NEAR(shadow_alpha(kCircle, s, 0.75 * inner + 0.25 * outer), 0.75, 1e-9);
  EXPECT_EQ(shadow_alpha(kCircle, s, outer + e), 0.0);
  // Rectangle, shadow straight down: band = offset + growth of the half height.
  const Shadow r = shadow_for(kRect, kRect.center_px + glm::dvec2(0.0, -400.0), 0.0);
  const glm::dvec2 bottom = kRect.center_px + glm::dvec2(0.0, kRect.half_px.y);
  EXPECT_NEAR(shadow_alpha(kRect, r, bottom), 1.0, 1e-9);
  EXPECT_NEAR(shadow_alpha(kRect, r, bottom + glm::dvec2(0.0, r.band_px)), 0.0, 1e-9);
}

}  // namespace
}  // namespace closeup::layout
