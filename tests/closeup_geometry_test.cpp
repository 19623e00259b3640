// host/scene/closeup_geometry.h against docs/design.md ("3D closeup", "2D
// closeup"): expected axes are written out from the text, in double
// precision, never computed by the code under test.
#include <gtest/gtest.h>

#include <cmath>

#include "host/core/error.h"
#include "host/phantom/random.h"
#include "host/scene/closeup_geometry.h"

namespace closeup {
namespace {

constexpr double kTol = 1e-12;  // double rounding of a few products

void expect_vec(glm::dvec3 got, glm::dvec3 want, const std::string& what) {
  EXPECT_NEAR(glm::length(got - want), 0.0, kTol) << what << ": got (" << got.x << ", " << got.y << ", " << got.z
                                                  << ") want (" << want.x << ", " << want.y << ", " << want.z << ")";
}

// docs/design.md's table: right and up of each preset; the preset's normal axis
// (axial z, coronal y, sagittal x) is perpendicular to both.
struct Preset {
  Alignment a;
  const char* name;
  glm::dvec3 right, up, axis;
};
const Preset kPresets[] = {
    {Alignment::Axial, "axial", {-1, 0, 0}, {0, 1, 0}, {0, 0, 1}},
    {Alignment::Coronal, "coronal", {-1, 0, 0}, {0, 0, 1}, {0, 1, 0}},
    {Alignment::Sagittal, "sagittal", {0, -1, 0}, {0, 0, 1}, {1, 0, 0}},
};

TEST(SliceAxes, PresetsFollowTheDesignTable) {
  for (const Preset& p : kPresets) {
    // The normal is ignored for a preset: any value gives the table's basis.
    const CloseupAxes a = slice_axes(p.a, glm::dvec3(0.3, -0.2, 0.9));
    expect_vec(a.right, p.right, std::string(p.name) + " right");
    expect_vec(a.up, p.up, std::string(p.name) + " up");
    // The slab runs along the preset's normal axis (either sign).
    EXPECT_NEAR(std::fabs(glm::dot(a.forward, p.axis)), 1.0, kTol) << p.name;
  }
}

// Oblique along a preset's axis, with either sign, is that preset exactly:
// the sign nearer n is n's own, and the rotation is the identity.
TEST(SliceAxes, ObliqueAlongAPresetAxisIsThatPreset) {
  for (const Preset& p : kPresets)
    for (double sign : {1.0, -1.0}) {
      const CloseupAxes a = slice_axes(Alignment::Oblique, sign * p.axis * 2.5);  // not unit: normalised
      const std::string what = std::string("oblique along ") + (sign > 0 ? "+" : "-") + p.name + " axis";
      expect_vec(a.right, p.right, what + " right");
      expect_vec(a.up, p.up, what + " up");
      expect_vec(a.forward, sign * p.axis, what + " normal");
    }
}

// A slightly tilted slice is its preset turned by the smallest rotation that
// takes the preset's axis onto n. Tilting the axial axis z by t towards +y
// (n = (0, sin t, cos t)) turns about x: right (-1, 0, 0) stays and up
// (0, 1, 0) becomes (0, cos t, -sin t).
TEST(SliceAxes, ObliqueTiltsItsNearestPreset) {
  for (double deg : {5.0, 20.0, 40.0}) {
    const double t = deg * M_PI / 180.0, c = std::cos(t), s = std::sin(t);
    {
      const CloseupAxes a = slice_axes(Alignment::Oblique, {0, s, c});
      expect_vec(a.right, {-1, 0, 0}, "axial tilted " + std::to_string(deg) + " right");
      expect_vec(a.up, {0, c, -s}, "axial tilted " + std::to_string(deg) + " up");
    }
    {
      // Coronal axis -y (the sign nearer n) tilted towards +z: n = (0, -cos t,
      // sin t), a turn about x by -t: right stays, up (0, 0, 1) becomes
      // (0, sin t, cos t).
      const CloseupAxes a = slice_axes(Alignment::Oblique, {0, -c, s});
      expect_vec(a.right, {-1, 0, 0}, "coronal(-y) tilted " + std::to_string(deg) + " right");
      expect_vec(a.up, {0, s, c}, "coronal(-y) tilted " + std::to_string(deg) + " up");
    }
    {
      // Sagittal axis +x tilted towards +y: n = (cos t, sin t, 0), a turn
      // about z by t: right (0, -1, 0) -> (sin t, -cos t, 0), up stays +z.
      const CloseupAxes a = slice_axes(Alignment::Oblique, {c, s, 0});
      expect_vec(a.right, {s, -c, 0}, "sagittal tilted " + std::to_string(deg) + " right");
      expect_vec(a.up, {0, 0, 1}, "sagittal tilted " + std::to_string(deg) + " up");
    }
  }
}

// Any oblique normal: an orthonormal basis with the normal, never mirrored
// against its preset (the rotation is at most 90 degrees, so the preset's
// right and up stay within 90 degrees of the closeup's).
TEST(SliceAxes, ObliqueIsOrthonormalAndNeverMirrored) {
  SplitMix64 rng(8);
  for (int i = 0; i < 200; ++i) {
    glm::dvec3 n;
    n.x = rng.uniform(-1, 1);
    n.y = rng.uniform(-1, 1);
    n.z = rng.uniform(-1, 1);
    if (glm::length(n) < 1e-3) continue;
    n = glm::normalize(n);
    const CloseupAxes a = slice_axes(Alignment::Oblique, n);
    EXPECT_NEAR(glm::length(a.right), 1.0, kTol);
    EXPECT_NEAR(glm::length(a.up), 1.0, kTol);
    EXPECT_NEAR(glm::dot(a.right, a.up), 0.0, kTol);
    EXPECT_NEAR(glm::dot(a.right, n), 0.0, kTol);
    EXPECT_NEAR(glm::dot(a.up, n), 0.0, kTol);
    const glm::dvec3 m = glm::abs(n);
    const Preset& p = m.z >= m.y && m.z >= m.x ? kPresets[0] : m.y >= m.x ? kPresets[1] : kPresets[2];
    EXPECT_GT(glm::dot(a.right, p.right), 0.0) << p.name << " mirrored, n " << n.x << " " << n.y << " " << n.z;
    EXPECT_GT(glm::dot(a.up, p.up), 0.0) << p.name << " upside down, n " << n.x << " " << n.y << " " << n.z;
  }
}

TEST(SliceAxes, ObliqueWithoutANormalIsAnError) {
  EXPECT_THROW(slice_axes(Alignment::Oblique, glm::dvec3(0.0)), Error);
  EXPECT_THROW(slice_axes(Alignment::Oblique, glm::dvec3(NAN, 0, 1)), Error);
}

// 3D: q = (w, x, y, z) maps camera right +X, up +Y, forward -Z to world.
TEST(RotationAxes, QuaternionMapsTheCameraAxes) {
  const double h = std::sqrt(0.5);
  const struct {
    glm::dvec4 q;
    const char* what;
    glm::dvec3 right, up, forward;
  } cases[] = {
      {{1, 0, 0, 0}, "identity", {1, 0, 0}, {0, 1, 0}, {0, 0, -1}},
      {{h, 0, 0, h}, "90 deg about +z", {0, 1, 0}, {-1, 0, 0}, {0, 0, -1}},
      {{h, h, 0, 0}, "90 deg about +x", {1, 0, 0}, {0, 0, 1}, {0, 1, 0}},
      {{h, 0, h, 0}, "90 deg about +y", {0, 0, -1}, {0, 1, 0}, {-1, 0, 0}},
      {{0, 0, 1, 0}, "180 deg about +y", {-1, 0, 0}, {0, 1, 0}, {0, 0, 1}},
      {{-3, 0, 0, 0}, "identity, scaled and negated", {1, 0, 0}, {0, 1, 0}, {0, 0, -1}},
  };
  for (const auto& c : cases) {
    const CloseupAxes a = rotation_axes(c.q);
    expect_vec(a.right, c.right, std::string(c.what) + " right");
    expect_vec(a.up, c.up, std::string(c.what) + " up");
    expect_vec(a.forward, c.forward, std::string(c.what) + " forward");
  }
  EXPECT_THROW(rotation_axes(glm::dvec4(0.0)), Error);
}

// closeup_axes picks the rotation for 3D closeups and the slice basis for 2D.
TEST(CloseupAxes, PicksByKind) {
  Closeup c3;
  c3.kind = CloseupKind::Volume3D;
  const double h = std::sqrt(0.5);
  c3.rotation = {h, 0, 0, h};
  expect_vec(closeup_axes(c3).right, {0, 1, 0}, "3d right");
  Closeup c2;
  c2.kind = CloseupKind::Slice2D;
  c2.alignment = Alignment::Sagittal;
  expect_vec(closeup_axes(c2).right, {0, -1, 0}, "2d sagittal right");
}

// axes_rotation is the inverse of rotation_axes (up to the quaternion's sign).
TEST(RotationAxes, AxesRotationRoundTrips) {
  SplitMix64 rng(3);
  for (int i = 0; i < 50; ++i) {
    glm::dvec4 q;
    for (int e = 0; e < 4; ++e) q[e] = rng.uniform(-1, 1);
    const CloseupAxes a = rotation_axes(q);
    const CloseupAxes b = rotation_axes(axes_rotation(a));
    expect_vec(b.right, a.right, "right");
    expect_vec(b.up, a.up, "up");
    expect_vec(b.forward, a.forward, "forward");
  }
}

// k = d / (2 r) for 3D and d / w for 2D; magnification s / k.
TEST(CloseupScale, MillimetresPerPixelAndMagnification) {
  Closeup c3;
  c3.kind = CloseupKind::Volume3D;
  c3.size_mm = 60;
  c3.radius_px = 40;
  EXPECT_NEAR(closeup_mm_per_px(c3), 0.75, kTol);
  Closeup c2;
  c2.kind = CloseupKind::Slice2D;
  c2.size_mm = 48;
  c2.size_px = glm::dvec2(96, 30);  // the height does not enter
  EXPECT_NEAR(closeup_mm_per_px(c2), 0.5, kTol);
  OverviewCamera cam;
  cam.pixel_mm = 1.5;
  EXPECT_NEAR(closeup_magnification(c3, cam), 2.0, kTol);
  EXPECT_NEAR(closeup_magnification(c2, cam), 3.0, kTol);
}

}  // namespace
}  // namespace closeup
