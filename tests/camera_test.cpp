// host/scene/camera.h against docs/design.md "Overview camera": the named views'
// table, the azimuth and elevation rules, the centre and field-of-view
// defaults and the pixel ray, each written out from the text.
#include <gtest/gtest.h>

#include <cmath>

#include "host/core/error.h"
#include "host/scene/camera.h"

namespace closeup {
namespace {

constexpr double kTol = 1e-12;

void expect_vec(glm::dvec3 got, glm::dvec3 want, const std::string& what) {
  EXPECT_NEAR(glm::length(got - want), 0.0, kTol) << what << ": got (" << got.x << ", " << got.y << ", " << got.z
                                                  << ") want (" << want.x << ", " << want.y << ", " << want.z << ")";
}

// A 10 x 20 x 30 voxel grid of 2 x 1 x 0.5 mm voxels whose index (0, 0, 0)
// sits at (5, -3, 7): its world box runs from index -0.5 to n - 0.5, i.e.
// x 4..24, y -3.5..16.5, z 6.75..21.75.
Volume box_volume() {
  std::vector<float> d(10 * 20 * 30, 1.0f);
  glm::dmat4 a(1.0);
  a[0][0] = 2.0;
  a[2][2] = 0.5;
  a[3] = glm::dvec4(5, -3, 7, 1);
  return make_volume<float>("box", Modality::Other, {10, 20, 30}, a, d.data());
}
const glm::dvec3 kBoxCenter(14, 6.5, 14.25);
const double kBoxDiagonal = std::sqrt(20.0 * 20 + 20 * 20 + 15 * 15);

// docs/design.md's table, with "image right is" as a vector: right = forward x up.
TEST(Camera, NamedViewsFollowTheDesignTable) {
  const struct {
    View v;
    glm::dvec3 forward, up, right;
  } table[] = {
      {View::Anterior, {0, -1, 0}, {0, 0, 1}, {-1, 0, 0}},   // image right: patient left
      {View::Posterior, {0, 1, 0}, {0, 0, 1}, {1, 0, 0}},    // patient right
      {View::Left, {1, 0, 0}, {0, 0, 1}, {0, -1, 0}},        // posterior
      {View::Right, {-1, 0, 0}, {0, 0, 1}, {0, 1, 0}},       // anterior
      {View::Superior, {0, 0, -1}, {0, 1, 0}, {1, 0, 0}},    // patient right
      {View::Inferior, {0, 0, 1}, {0, 1, 0}, {-1, 0, 0}},    // patient left
  };
  for (const auto& row : table) {
    OverviewSettings s;
    s.view = row.v;
    glm::dvec3 f, u, r;
    overview_axes(s, f, u, r);
    const std::string name = view_name(row.v);
    expect_vec(f, row.forward, name + " forward");
    expect_vec(u, row.up, name + " up");
    expect_vec(r, row.right, name + " right");
  }
}

// Azimuth turns forward, up and right counter-clockwise about world +z seen
// from above: anterior turned by 90 degrees looks along +x (the left view's
// forward) with image right (0, -1, 0).
TEST(Camera, AzimuthTurnsCounterClockwiseAboutZ) {
  OverviewSettings s;
  s.azimuth_deg = 90;
  glm::dvec3 f, u, r;
  overview_axes(s, f, u, r);
  expect_vec(f, {1, 0, 0}, "forward");
  expect_vec(u, {0, 0, 1}, "up");
  expect_vec(r, {0, -1, 0}, "right");
  // 30 degrees: forward (0, -1, 0) -> (sin 30, -cos 30, 0).
  s.azimuth_deg = 30;
  overview_axes(s, f, u, r);
  expect_vec(f, {0.5, -std::sqrt(0.75), 0}, "forward at 30");
}

// Elevation tilts about the rotated right axis, positive looking down:
// forward' = cos e forward - sin e up, up' = sin e forward + cos e up.
TEST(Camera, PositiveElevationLooksDown) {
  for (double e_deg : {30.0, -45.0}) {
    OverviewSettings s;
    s.elevation_deg = e_deg;
    glm::dvec3 f, u, r;
    overview_axes(s, f, u, r);
    const double e = e_deg * M_PI / 180.0;
    expect_vec(f, {0, -std::cos(e), -std::sin(e)}, "forward");
    expect_vec(u, {0, -std::sin(e), std::cos(e)}, "up");
    expect_vec(r, {-1, 0, 0}, "right (the tilt axis) stays");
  }
  // After azimuth: the tilt is about the rotated right axis. Left view
  // (forward +x, up +z, right -y) turned by 180 degrees: forward -x, right
  // +y; 60 degrees of elevation then tilts forward down towards -z.
  OverviewSettings s;
  s.view = View::Left;
  s.azimuth_deg = 180;
  s.elevation_deg = 60;
  glm::dvec3 f, u, r;
  overview_axes(s, f, u, r);
  expect_vec(f, {-0.5, 0, -std::sqrt(0.75)}, "forward");
  expect_vec(u, {-std::sqrt(0.75), 0, 0.5}, "up");
  expect_vec(r, {0, 1, 0}, "right");
}

// The image centre defaults to the centre of the reference volume's world
// box and the field of view to its diagonal; given values win.
TEST(Camera, CentreAndFieldOfViewDefaultToTheWorldBox) {
  const Volume vol = box_volume();
  OverviewSettings s;
  const OverviewCamera cam = make_overview_camera(s, vol, 50, 40);
  expect_vec(cam.center, kBoxCenter, "centre");
  EXPECT_NEAR(cam.fov_mm, kBoxDiagonal, kTol);
  EXPECT_NEAR(cam.pixel_mm, kBoxDiagonal / 50, kTol);  // square pixels: s = fov / width
  s.center_mm = glm::dvec3(1, 2, 3);
  s.fov_mm = 80;
  const OverviewCamera given = make_overview_camera(s, vol, 50, 40);
  expect_vec(given.center, {1, 2, 3}, "given centre");
  EXPECT_NEAR(given.pixel_mm, 80.0 / 50, kTol);
  EXPECT_THROW(make_overview_camera(s, vol, 0, 40), Error);
  s.fov_mm = -1;
  EXPECT_THROW(make_overview_camera(s, vol, 50, 40), Error);
}

// Pixel (px, py), py down, is the ray through
// c + right (px + 0.5 - W/2) s + up (H/2 - py - 0.5) s along forward, and
// project() is its inverse.
TEST(Camera, PixelRayFollowsTheDesignFormula) {
  const Volume vol = box_volume();
  OverviewSettings s;
  s.view = View::Superior;  // right +x, up +y, forward -z
  s.fov_mm = 30;            // s = 30 / 15 = 2 mm per px
  const OverviewCamera cam = make_overview_camera(s, vol, 15, 10);
  for (int py : {0, 3, 9})
    for (int px : {0, 7, 14}) {
      glm::dvec3 o, d;
      cam.pixel_ray(px, py, o, d);
      const glm::dvec3 want = kBoxCenter + glm::dvec3((px + 0.5 - 7.5) * 2.0, (5.0 - py - 0.5) * 2.0, 0.0);
      expect_vec(o, want, "origin of " + std::to_string(px) + "," + std::to_string(py));
      expect_vec(d, {0, 0, -1}, "direction");
      const glm::dvec2 p = cam.project(o + d * 4.0);
      EXPECT_NEAR(p.x, px + 0.5, 1e-9);
      EXPECT_NEAR(p.y, py + 0.5, 1e-9);
      EXPECT_NEAR(cam.depth(o + d * 4.0), 4.0, 1e-9);
    }
}

}  // namespace
}  // namespace closeup
