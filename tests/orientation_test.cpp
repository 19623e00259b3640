// Orientation and scale marks (host/frame/orientation.h):
// the markers agree with where the camera actually puts each patient
// direction on the screen, for every named view and random azimuths and
// elevations; the 2D presets read in the radiological convention; a slice
// tilted by 1 degree from a preset turns by 1 degree (no flip, no jump);
// the triad follows the closeup's rotation; scale bars are round lengths.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <glm/gtc/quaternion.hpp>

#include "host/frame/orientation.h"
#include "host/phantom/random.h"
#include "host/scene/camera.h"
#include "host/scene/closeup_geometry.h"

namespace closeup {
namespace {

// The six patient directions and their letters (RAS+).
const glm::dvec3 kDirs[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
const char kLetters[6] = {'R', 'L', 'A', 'P', 'S', 'I'};

Volume box_volume() {
  Volume v;
  v.dims = {50, 60, 70};
  v.index_to_world = glm::dmat4(glm::dvec4(2, 0, 0, 0), glm::dvec4(0, 2, 0, 0), glm::dvec4(0, 0, 2, 0),
                                glm::dvec4(-50, -60, -70, 1));
  return v;
}

// The letter of the patient direction that the camera moves furthest
// towards screen direction `screen` (unit, px, y down), from the camera's
// own projection of points, not from its axes.
char furthest_towards(const OverviewCamera& cam, glm::dvec2 screen) {
  const glm::dvec2 c = cam.project(cam.center);
  double best = -1e300;
  char letter = '?';
  for (int i = 0; i < 6; ++i) {
    const double d = glm::dot(cam.project(cam.center + 50.0 * kDirs[i]) - c, screen);
    if (d > best) {
      best = d;
      letter = kLetters[i];
    }
  }
  return letter;
}

void expect_markers_agree(const OverviewSettings& s, const std::string& what) {
  const Volume v = box_volume();
  const OverviewCamera cam = make_overview_camera(s, v, 200, 200);
  const EdgeMarkers m = edge_markers(cam.right, cam.up);
  ASSERT_FALSE(m.right.empty()) << what;
  EXPECT_EQ(m.right[0], furthest_towards(cam, {1, 0})) << what << " right edge " << m.right;
  EXPECT_EQ(m.left[0], furthest_towards(cam, {-1, 0})) << what << " left edge " << m.left;
  EXPECT_EQ(m.top[0], furthest_towards(cam, {0, -1})) << what << " top edge " << m.top;
  EXPECT_EQ(m.bottom[0], furthest_towards(cam, {0, 1})) << what << " bottom edge " << m.bottom;
}

double angle_deg(const glm::dvec3& a, const glm::dvec3& b) {
  return glm::degrees(std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b)));
}

}  // namespace

// docs/design.md's table of named views: "image right is ..." names the right
// edge; every view but superior/inferior has the head at the top.
TEST(Orientation, NamedViewMarkersFollowTheDesignTable) {
  struct Row {
    View view;
    EdgeMarkers m;
  };
  const Row rows[] = {
      {View::Anterior, {"R", "L", "S", "I"}}, {View::Posterior, {"L", "R", "S", "I"}},
      {View::Left, {"A", "P", "S", "I"}},     {View::Right, {"P", "A", "S", "I"}},
      {View::Superior, {"L", "R", "A", "P"}}, {View::Inferior, {"R", "L", "A", "P"}},
  };
  const Volume v = box_volume();
  for (const Row& r : rows) {
    OverviewSettings s;
    s.view = r.view;
    const OverviewCamera cam = make_overview_camera(s, v, 100, 100);
    const EdgeMarkers m = edge_markers(cam.right, cam.up);
    EXPECT_EQ(m.left, r.m.left) << view_name(r.view);
    EXPECT_EQ(m.right, r.m.right) << view_name(r.view);
    EXPECT_EQ(m.top, r.m.top) << view_name(r.view);
    EXPECT_EQ(m.bottom, r.m.bottom) << view_name(r.view);
    expect_markers_agree(s, view_name(r.view));
  }
}

TEST(Orientation, MarkersAgreeWithTheCameraForRandomViews) {
  SplitMix64 rng(12);
  for (int i = 0; i < 200; ++i) {
    OverviewSettings s;
    s.view = View(rng.next() % 6);
    s.azimuth_deg = rng.uniform(-180.0, 180.0);
    s.elevation_deg = rng.uniform(-89.0, 89.0);
    expect_markers_agree(s, std::string(view_name(s.view)) + " az " + std::to_string(s.azimuth_deg) + " el " +
                                std::to_string(s.elevation_deg));
  }
  // Half way between two directions both are named, the larger first.
  EXPECT_EQ(direction_letters({-0.8, 0.6, 0}), "LA");
  EXPECT_EQ(direction_letters({-0.8, 0.3, 0.1}), "L");
}

// Radiological convention: patient right on image left in axial and
// coronal slices, anterior on the left in sagittal ones.
TEST(Orientation, SlicePresetsReadRadiologically) {
  auto markers = [](Alignment a) {
    const CloseupAxes ax = slice_axes(a, alignment_normal(a));
    return edge_markers(ax.right, ax.up);
  };
  const EdgeMarkers ax = markers(Alignment::Axial), co = markers(Alignment::Coronal), sa = markers(Alignment::Sagittal);
  EXPECT_EQ(ax.left + ax.right + ax.top + ax.bottom, "RLAP");
  EXPECT_EQ(co.left + co.right + co.top + co.bottom, "RLSI");
  EXPECT_EQ(sa.left + sa.right + sa.top + sa.bottom, "APSI");
}

// A tilt of 1 degree from each preset, about every direction in its plane,
// turns the basis by 1 degree at most and by 1 degree in total: no flip
// (a mirrored or 90-degree-turned basis) and no jump; the markers stay.
TEST(Orientation, OneDegreeTiltTurnsTheBasisByOneDegree) {
  for (Alignment a : {Alignment::Axial, Alignment::Coronal, Alignment::Sagittal}) {
    const glm::dvec3 n0 = alignment_normal(a);
    const CloseupAxes p = slice_axes(a, n0);
    const EdgeMarkers m0 = edge_markers(p.right, p.up);
    for (int sign : {1, -1})
      for (int k = 0; k < 16; ++k) {
        const double phi = 2.0 * M_PI * k / 16.0;
        const glm::dvec3 about = std::cos(phi) * p.right + std::sin(phi) * p.up;  // in the slice plane
        const glm::dvec3 n = glm::angleAxis(glm::radians(1.0), about) * (double(sign) * n0);
        const CloseupAxes t = slice_axes(Alignment::Oblique, n);
        const std::string what = std::string(alignment_name(a)) + " sign " + std::to_string(sign) + " phi " +
                                 std::to_string(phi);
        const double dr = angle_deg(t.right, p.right), du = angle_deg(t.up, p.up);
        EXPECT_LE(dr, 1.0 + 1e-9) << what;
        EXPECT_LE(du, 1.0 + 1e-9) << what;
        // The basis turned by the tilt: right and up together moved by 1 degree.
        EXPECT_NEAR(std::hypot(dr, du), 1.0, 0.02) << what;
        const EdgeMarkers m = edge_markers(t.right, t.up);
        EXPECT_EQ(m.left + m.right + m.top + m.bottom, m0.left + m0.right + m0.top + m0.bottom) << what;
      }
  }
}

// The triad's arms are world +x, +y, +z seen through the closeup's
// rotation q (camera -> world): in camera coordinates q^-1 e, whose x goes
// right and y up on the screen.
TEST(Orientation, TriadFollowsTheCloseupsRotation) {
  SplitMix64 rng(7);
  for (int i = 0; i < 50; ++i) {
    glm::dquat q(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    q = glm::normalize(q);
    const auto triad = axis_triad(rotation_axes({q.w, q.x, q.y, q.z}), 20.0);
    const glm::dvec3 e[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    for (int a = 0; a < 3; ++a) {
      const glm::dvec3 cam = glm::inverse(q) * e[a];
      EXPECT_NEAR(triad[size_t(a)].tip_px.x, 20.0 * cam.x, 1e-9);
      EXPECT_NEAR(triad[size_t(a)].tip_px.y, -20.0 * cam.y, 1e-9);
    }
    EXPECT_EQ(std::string() + triad[0].letter + triad[1].letter + triad[2].letter, "RAS");
  }
  // Seen from the front (the default overview), R points to screen left
  // and S up; A points into the screen (no length).
  OverviewSettings s;
  const auto front = axis_triad(rotation_axes(overview_rotation(s)), 10.0);
  EXPECT_NEAR(front[0].tip_px.x, -10.0, 1e-9);
  EXPECT_NEAR(front[2].tip_px.y, -10.0, 1e-9);
  EXPECT_NEAR(glm::length(front[1].tip_px), 0.0, 1e-9);
}

TEST(Orientation, ScaleBarsAreRoundLengths) {
  struct Case {
    double mm_per_px, max_px, mm;
    const char* text;
  };
  for (const Case& c : {Case{0.5, 100, 50, "50 mm"}, Case{0.37, 100, 20, "20 mm"}, Case{1.953125, 256, 500, "500 mm"},
                        Case{0.011, 100, 1, "1 mm"}, Case{0.004, 100, 0.2, "0.2 mm"}, Case{2.0, 50, 100, "100 mm"}}) {
    const ScaleBar b = scale_bar(c.mm_per_px, c.max_px);
    EXPECT_NEAR(b.length_mm, c.mm, 1e-12) << c.mm_per_px;
    EXPECT_NEAR(b.length_px, c.mm / c.mm_per_px, 1e-9) << c.mm_per_px;
    EXPECT_LE(b.length_px, c.max_px + 1e-9);
    EXPECT_GT(b.length_px, 0.4 * c.max_px);  // the longest round length that fits
    EXPECT_EQ(b.text, c.text);
  }
  EXPECT_EQ(scale_bar(0.0, 100).length_px, 0.0);
}

// Every overview gets four markers and a bar; a 2D closeup four markers and
// a bar; a 3D closeup a triad and a bar; small closeups none.
TEST(Orientation, MarksOnEveryImage) {
  const Volume v = box_volume();
  const OverviewCamera cam = make_overview_camera(OverviewSettings{}, v, 400, 300);
  Closeup c2;
  c2.kind = CloseupKind::Slice2D;
  c2.center_px = glm::dvec2(100, 100);
  c2.size_px = glm::dvec2(120, 100);
  Closeup c3;
  c3.kind = CloseupKind::Volume3D;
  c3.rotation = overview_rotation(OverviewSettings{});
  c3.center_px = glm::dvec2(300, 150);
  c3.radius_px = 70;
  Closeup tiny = c3;
  tiny.radius_px = 20;
  const OrientationMarks m = orientation_marks(cam, {c2, c3, tiny}, 400, 300, 12);
  // Overview: R L S I + "... mm"; 2D: R L A P + bar text; 3D: R and S (A is
  // along the view) + bar text.
  std::string letters;
  int bars = 0;
  for (const TextRun& r : m.runs) {
    if (r.text.find(" mm") != std::string::npos) ++bars;
    else letters += r.text;
  }
  EXPECT_EQ(letters, "RLSIRLAPRS");
  EXPECT_EQ(bars, 3);
  // Segments: a bar and two ticks each, two triad arms.
  EXPECT_EQ(m.segments.size(), 3u * 3u + 2u);
  for (const Segment& s : m.segments)
    for (const glm::dvec2& p : {s.a, s.b}) {
      EXPECT_GE(p.x, 0.0);
      EXPECT_LE(p.x, 400.0);
      EXPECT_GE(p.y, 0.0);
      EXPECT_LE(p.y, 300.0);
    }
}

}  // namespace closeup
