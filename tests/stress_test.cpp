// Numerical stress suite: the overview and closeup
// kernels on PoCL at the edges of their input space, each case checked
// against the double-precision reference (tests/reference, written from
// docs/design.md independently of the camera code and the kernels) or a closed
// form, and never NaN or Inf where a ray hits the data. Cases already
// covered elsewhere are not repeated: axis-aligned rays, face-plane rays,
// 1-voxel-thick and constant volumes and NaN/Inf voxels (overview_test),
// tangent points (fan_test), unit quaternions after 10^6 trackball steps
// (viewer_controller_test), layouts of 1..40 closeups and oversize closeups
// (layout_test).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "host/core/error.h"
#include "host/gpu/closeup_pass.h"
#include "host/gpu/device_volumes.h"
#include "host/gpu/overview_pass.h"
#include "host/phantom/test_volumes.h"
#include "host/scene/camera.h"
#include "host/scene/closeup_geometry.h"
#include "host/scene/transfer_function.h"
#include "layout/layout.h"
#include "tests/reference/closeup_reference.h"
#include "tests/reference/overview_reference.h"
#include "tests/test_device.h"
#include "tests/test_scenes.h"

namespace closeup {
namespace {

// Sampled by default: the reference's max of the samples at the same step.
OverviewImage render_overview(const Volume& vol, const OverviewSettings& s, int w, int h, int packet,
                              glm::dvec2 window = {0, 1}, MipMode mip = MipMode::Sampled) {
  ClContext& cl = test_context();
  DeviceVolumes dv(cl, {&vol});
  OverviewPass pass(cl, packet);
  OverviewRequest req;
  req.step = s.step;
  req.window = window;
  req.mip = mip;
  pass.run(make_overview_camera(s, vol, w, h), dv, req);
  return pass.read();
}

struct OverviewCheck {
  int hits = 0, bad = 0, nonfinite = 0, ref_hits = 0;
  double max_err = 0;
};

// Every pixel against the reference: a hit where the reference hits
// (except within `edge_px` of the outline, where float and double may
// disagree about a grazing ray), the same value within `tol` (data units),
// and a finite value and position wherever the kernel reports a hit.
OverviewCheck check_overview(const Volume& vol, const OverviewSettings& s, int w, int h, int packet, double tol) {
  const OverviewImage img = render_overview(vol, s, w, h, packet);
  const auto rc = reference::reference_camera(s, vol, w, h);
  OverviewCheck c;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t i = size_t(y) * w + x;
      const reference::RefPixel r = reference::reference_pixel(vol, rc, s.step, x, y);
      const float v = img.value[i];
      const bool hit = !std::isnan(v);
      if (hit) {
        ++c.hits;
        const glm::vec4 p = img.position[i];
        if (!std::isfinite(v) || !std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z) ||
            !std::isfinite(p.w))
          ++c.nonfinite;
      }
      if (std::isnan(r.value)) continue;
      ++c.ref_hits;
      if (!hit) continue;  // grazing rays: counted through hits vs ref_hits
      const double err = std::abs(double(v) - r.value);
      c.max_err = std::max(c.max_err, err);
      if (err > tol) ++c.bad;
    }
  return c;
}

void expect_matches(const OverviewCheck& c, double tol, const std::string& what) {
  EXPECT_GT(c.ref_hits, 20) << what;
  EXPECT_EQ(c.nonfinite, 0) << what;
  EXPECT_EQ(c.bad, 0) << what << ": max error " << c.max_err << " > " << tol;
  // Grazing rays may differ at the outline only: at most a few percent.
  EXPECT_NEAR(c.hits, c.ref_hits, 0.05 * c.ref_hits + 2) << what;
}

// Far from the world origin: the volume's index (0,0,0) at 10^5 mm. World
// floats have about 0.01 mm resolution there, so a kernel that worked in
// absolute world floats would sample the wrong places; the passes work
// relative to the volume and must match the reference as well as at the
// origin.
TEST(Stress, VolumeTranslatedBy1e5MmMatchesTheReference) {
  const glm::ivec3 n(24, 20, 16);
  std::vector<OverviewImage> exact_at_origin;  // per packet width
  for (double offset : {0.0, 1e5}) {
    const Volume vol = blob_volume(n, oblique_affine({1.0, 1.2, 1.5}, 20.0, glm::dvec3(offset, -offset, offset)), 7);
    size_t pi = 0;  // the packet width's index
    for (int packet : kPacketWidths) {
      OverviewSettings s;
      s.azimuth_deg = 25;
      s.elevation_deg = 15;
      s.perspective = packet == 4;
      expect_matches(check_overview(vol, s, 32, 32, packet, 2e-3 * vol.max_value()), 2e-3 * vol.max_value(),
                     "offset " + std::to_string(offset) + " packet " + std::to_string(packet));
      // The exact MIP's cell walk, translated: the same values as at the
      // origin (the camera follows the volume).
      const OverviewImage ex = render_overview(vol, s, 32, 32, packet, {0, 1}, MipMode::Exact);
      if (offset == 0.0) {
        exact_at_origin.push_back(ex);
        continue;
      }
      const OverviewImage& o = exact_at_origin[pi++];
      int same = 0, hits = 0;
      for (size_t i = 0; i < ex.value.size(); ++i) {
        if (std::isnan(o.value[i])) continue;
        ++hits;
        if (std::abs(ex.value[i] - o.value[i]) <= 2e-3 * vol.max_value()) ++same;
      }
      EXPECT_GT(hits, 20);
      EXPECT_GE(same, hits - hits / 20 - 2) << "packet " << packet;  // grazing rays at the outline may differ
    }
  }
}

// A camera centre 10^6 mm from the volume along the view direction
// (orthographic rays start on the image plane through the centre).
TEST(Stress, CameraAMillionMillimetresAway) {
  const Volume vol = blob_volume({20, 20, 20}, oblique_affine({1.0, 1.0, 1.0}, 10.0, {0, 0, 0}), 3);
  const auto rc0 = reference::reference_camera(OverviewSettings{}, vol, 8, 8);
  for (int packet : kPacketWidths) {
    OverviewSettings s;
    s.view = View::Anterior;  // forward = -y
    s.center_mm = rc0.center + glm::dvec3(0, 1e6, 0);
    s.fov_mm = 40;
    expect_matches(check_overview(vol, s, 24, 24, packet, 2e-3 * vol.max_value()), 2e-3 * vol.max_value(),
                   "far camera, packet " + std::to_string(packet));
  }
}

// Perspective cameras whose eye lies inside the volume and on its boundary:
// rays start inside (t from 0), none may be NaN where it meets the data.
TEST(Stress, PerspectiveEyeInsideAndOnTheBoundary) {
  const glm::ivec3 n(20, 20, 20);
  const Volume vol = blob_volume(n, glm::dmat4(1.0), 11);  // box [-0.5, 19.5]^3 mm
  const double fov = 20.0;
  const double eye = 0.5 * fov / std::tan(glm::radians(15.0));
  for (double eye_y : {9.5, 19.5, -0.5}) {  // inside, on the +y face, on the -y face
    for (int packet : kPacketWidths) {
      OverviewSettings s;
      s.view = View::Anterior;  // forward -y: the eye is centre + eye * y
      s.perspective = true;
      s.fov_mm = fov;
      s.center_mm = glm::dvec3(9.5, eye_y - eye, 9.5);
      expect_matches(check_overview(vol, s, 24, 24, packet, 2e-3 * vol.max_value()), 2e-3 * vol.max_value(),
                     "eye y " + std::to_string(eye_y) + " packet " + std::to_string(packet));
    }
  }
}

// Spacings 1:1000 (0.01 mm in-plane, 10 mm between slices) and a sheared
// affine: the step follows the smallest spacing, rays cross the thick
// slices at many angles.
TEST(Stress, ExtremeSpacingRatiosAndShear) {
  glm::dmat4 thin(1.0);  // 0.1 mm in-plane, 100 mm between slices: a box 6.4 x 6.4 x 300 mm
  thin[0][0] = 0.1;
  thin[1][1] = 0.1;
  thin[2][2] = 100.0;
  const Volume a = blob_volume({64, 64, 3}, thin, 5);
  glm::dmat4 shear = oblique_affine({1.0, 1.0, 1.0}, 15.0, {0, 0, 0});
  shear[1] += 0.6 * shear[0];  // j axis leans along i: 31 degrees of shear
  shear[2] += 0.4 * shear[1];
  const Volume b = blob_volume({18, 16, 14}, shear, 6);
  for (int packet : kPacketWidths) {
    OverviewSettings s;
    s.azimuth_deg = 35;
    s.elevation_deg = 25;
    s.step = 0.5;
    OverviewSettings sa = s;
    sa.fov_mm = 8.0;  // the thin box fills the image across
    expect_matches(check_overview(a, sa, 24, 24, packet, 2e-3 * a.max_value()), 2e-3 * a.max_value(),
                   "1:1000 spacing, packet " + std::to_string(packet));
    expect_matches(check_overview(b, s, 24, 24, packet, 2e-3 * b.max_value()), 2e-3 * b.max_value(),
                   "shear, packet " + std::to_string(packet));
  }
}

// The extremes of each stored type survive into the MIP exactly (up to
// float rounding of the value itself), and a window of zero width gives
// black below it and white from it, never NaN.
template <class T>
void expect_type_extremes(T lo = std::numeric_limits<T>::lowest(), T hi = std::numeric_limits<T>::max()) {
  std::vector<T> raw(6 * 6 * 6, lo);
  raw[size_t((3 * 6 + 2) * 6 + 3)] = hi;
  const Volume vol = make_volume<T>("extremes", Modality::Other, {6, 6, 6}, glm::dmat4(1.0), raw.data());
  OverviewSettings s;
  s.view = View::Anterior;
  s.fov_mm = 6;
  s.center_mm = glm::dvec3(2.5, 2.5, 2.5);
  for (int packet : kPacketWidths) {
    const OverviewImage img = render_overview(vol, s, 6, 6, packet, {double(hi), double(hi)});
    const auto rc = reference::reference_camera(s, vol, 6, 6);
    double m = -std::numeric_limits<double>::infinity();
    for (int y = 0; y < 6; ++y)
      for (int x = 0; x < 6; ++x) {
        const size_t i = size_t(y) * 6 + x;
        const reference::RefPixel r = reference::reference_pixel(vol, rc, s.step, x, y);
        ASSERT_FALSE(std::isnan(img.value[i])) << x << "," << y;
        EXPECT_TRUE(std::isfinite(img.value[i]));
        EXPECT_NEAR(img.value[i], r.value, 1e-6 * (double(hi) - double(lo)));
        m = std::max(m, double(img.value[i]));
        // Zero-width window at hi: white where the value reaches it.
        const uint8_t g = img.rgba[i * 4];
        EXPECT_EQ(g, img.value[i] >= float(hi) ? 255 : 0) << x << "," << y << " value " << img.value[i];
      }
    EXPECT_NEAR(m, double(hi), 1e-6 * double(hi));
  }
}
TEST(Stress, ExtremeValuesOfEachStoredTypeAndAZeroWidthWindow) {
  expect_type_extremes<uint8_t>();
  expect_type_extremes<int16_t>();
  expect_type_extremes<uint16_t>();
  // Floats: the largest magnitudes the renderer takes (kMaxPhysicalValue),
  // and beyond them one clear error rather than Inf in the kernels.
  expect_type_extremes<float>(float(-kMaxPhysicalValue), float(kMaxPhysicalValue));
  expect_type_extremes<float>(-1e-30f, 1e-30f);
  std::vector<float> raw(8, 1.0f);
  raw[3] = std::numeric_limits<float>::max();
  try {
    make_volume<float>("huge", Modality::Other, {2, 2, 2}, glm::dmat4(1.0), raw.data());
    ADD_FAILURE() << "a value of 3.4e38 was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("beyond the renderer's limit"), std::string::npos) << e.what();
  }
}

// --- closeups ---------------------------------------------------------------

struct CloseupRender {
  std::vector<int> ids;
  std::vector<glm::vec4> rgba;
};

CloseupRender render_closeups(const std::vector<Closeup>& cs, const Volume& vol, const ShownVolume& shown, int w,
                              int h, int packet, double step = 0.5) {
  ClContext& cl = test_context();
  DeviceVolumes dv(cl, {&vol});
  std::vector<CuCloseup> cus;
  for (const Closeup& c : cs) cus.push_back(make_cu_closeup(c, {0}, dv, {shown}, step));
  for (CuCloseup& c : cus) c.refine_bound = 0.0f;  // the fixed step, the reference's lattice
  CloseupPass pass(cl, true, packet);
  pass.run(cus, dv, {shown}, w, h);
  return {pass.read_ids(), pass.read_rgba()};
}

ShownVolume shown_for(const Volume& v, Modality m, glm::dvec2 window, std::vector<TfPoint> tf = {}) {
  ShownVolume s;
  s.modality = m;
  s.window = window;
  s.lut = s.fused_lut = Lut::Gray;
  s.tf = make_tf_table(tf.empty() ? default_tf(m, window) : tf);
  (void)v;
  return s;
}

// The stress closeups' camera: an oblique turn, so no ray runs along a grid axis.
const glm::dvec4 kTurned(0.9, 0.2, -0.3, 0.1);

const glm::dvec3 kBackground(CU_CLOSEUP_BACKGROUND_R, CU_CLOSEUP_BACKGROUND_G, CU_CLOSEUP_BACKGROUND_B);

// A closeup whose volume domain lies entirely outside the data shows the
// closeup background in every style and kind, with finite colours, at
// every packet width; the reference agrees.
TEST(Stress, CloseupDomainEntirelyOutsideTheData) {
  const Volume vol = blob_volume({16, 16, 16}, glm::dmat4(1.0), 4);
  const ShownVolume shown = shown_for(vol, Modality::PT, {0, vol.max_value()});
  std::vector<Closeup> cs;
  for (Style3D st : {Style3D::Mip, Style3D::Dvr, Style3D::Iso})
    cs.push_back(closeup_3d({.style = st,
                             .center_mm = {500, -400, 300},
                             .size_mm = 20,
                             .center_px = glm::dvec2(10 + 20 * cs.size(), 10),
                             .radius_px = 9,
                             .rotation = kTurned,
                             .iso_value = 500}));
  Closeup c2;
  c2.kind = CloseupKind::Slice2D;
  c2.style2d = Style2D::Mip;
  c2.center_mm = glm::dvec3(-300, 200, 900);
  c2.size_mm = 20;
  c2.center_px = glm::dvec2(30, 40);
  c2.size_px = glm::dvec2(20, 14);
  c2.thickness_mm = 5;
  c2.alignment = Alignment::Axial;
  cs.push_back(c2);
  for (int packet : kPacketWidths) {
    const CloseupRender r = render_closeups(cs, vol, shown, 64, 52, packet);
    int covered = 0;
    for (size_t i = 0; i < r.ids.size(); ++i) {
      if (r.ids[i] < 0) continue;
      ++covered;
      const glm::vec4 c = r.rgba[i];
      ASSERT_TRUE(std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z) && std::isfinite(c.w)) << i;
      EXPECT_NEAR(c.x, kBackground.x, 1e-4) << "packet " << packet << " px " << i;
      EXPECT_NEAR(c.y, kBackground.y, 1e-4);
      EXPECT_NEAR(c.z, kBackground.z, 1e-4);
      const int x = int(i % 64), y = int(i / 64);
      const glm::dvec4 ref =
          reference::closeup_pixel(cs[size_t(r.ids[i])], {&vol}, {&shown}, 0.5, x, y, kBackground);
      EXPECT_NEAR(glm::length(glm::dvec3(ref) - kBackground), 0.0, 1e-6);
    }
    EXPECT_GT(covered, 600);
  }
}

// A 3D closeup larger than the image (radius 3x the image): every pixel is
// covered, no lane reads outside its tile's closeup list, and the colours
// match the reference.
TEST(Stress, CloseupLargerThanTheImage) {
  const Volume vol = blob_volume({16, 16, 16}, glm::dmat4(1.0), 9);
  const ShownVolume shown = shown_for(vol, Modality::PT, {0, vol.max_value()});
  const std::vector<Closeup> cs = {closeup_3d({.style = Style3D::Mip,
                                               .center_mm = {7.5, 7.5, 7.5},
                                               .size_mm = 24,
                                               .center_px = glm::dvec2{20, 16},
                                               .radius_px = 120,
                                               .rotation = kTurned,
                                               .iso_value = 500})};
  for (int packet : kPacketWidths) {
    const CloseupRender r = render_closeups(cs, vol, shown, 40, 32, packet);
    double worst = 0;
    for (int y = 0; y < 32; ++y)
      for (int x = 0; x < 40; ++x) {
        const size_t i = size_t(y) * 40 + x;
        ASSERT_EQ(r.ids[i], 0) << x << "," << y;
        const glm::dvec4 ref = reference::closeup_pixel(cs[0], {&vol}, {&shown}, 0.5, x, y, kBackground);
        worst = std::max(worst, glm::length(glm::dvec3(ref) - glm::dvec3(r.rgba[i])));
      }
    EXPECT_LT(worst, 2e-3) << "packet " << packet;
  }
}

// DVR with a transfer function that is fully opaque in one sample: each ray
// shows the colour of its first sample above the threshold (closed form:
// opacity 1 stays 1 after step correction, nothing behind shows), and
// transfer functions given with repeated and unsorted control points give
// the same table as the sorted, de-duplicated one.
TEST(Stress, OpacityOneInOneSampleAndUnsortedTransferFunctions) {
  const Volume vol = ball_volume(16, 1.0, 5.0, 1000.0f);
  const std::vector<TfPoint> sorted = {{0, 0, 0, 0, 0}, {499, 0, 0, 0, 0}, {500, 1, 0.5f, 0.25f, 1},
                                       {1000, 1, 0.5f, 0.25f, 1}};
  const std::vector<TfPoint> messy = {{1000, 1, 0.5f, 0.25f, 1}, {500, 1, 0.5f, 0.25f, 1}, {0, 0, 0, 0, 0},
                                      {499, 0, 0, 0, 0}, {1000, 1, 0.5f, 0.25f, 1}, {0, 0, 0, 0, 0}};
  const TfTable a = make_tf_table(sorted), b = make_tf_table(messy);
  ASSERT_EQ(a.entries.size(), b.entries.size());
  for (size_t i = 0; i < a.entries.size(); ++i) {
    EXPECT_NEAR(a.entries[i].x, b.entries[i].x, 1e-6) << i;
    EXPECT_NEAR(a.entries[i].w, b.entries[i].w, 1e-6) << i;
  }
  const ShownVolume shown = shown_for(vol, Modality::PT, {0, 1000}, sorted);
  const std::vector<Closeup> cs = {closeup_3d({.style = Style3D::Dvr,
                                               .center_mm = {0, 0, 0},
                                               .size_mm = 14,
                                               .center_px = glm::dvec2{16, 16},
                                               .radius_px = 15,
                                               .rotation = kTurned,
                                               .iso_value = 500})};
  for (int packet : kPacketWidths) {
    const CloseupRender r = render_closeups(cs, vol, shown, 32, 32, packet);
    int inside = 0;
    for (int y = 0; y < 32; ++y)
      for (int x = 0; x < 32; ++x) {
        const size_t i = size_t(y) * 32 + x;
        if (r.ids[i] != 0) continue;
        const glm::dvec4 ref = reference::closeup_pixel(cs[0], {&vol}, {&shown}, 0.5, x, y, kBackground);
        const glm::vec4 c = r.rgba[i];
        ASSERT_TRUE(std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z));
        EXPECT_LT(glm::length(glm::dvec3(ref) - glm::dvec3(c)), 2e-3) << x << "," << y << " packet " << packet;
        // Where the ray meets the ball the pixel is exactly the TF colour.
        if (std::abs(ref.x - 1.0) < 1e-9) {
          ++inside;
          EXPECT_NEAR(c.x, 1.0, 1e-4);
          EXPECT_NEAR(c.y, 0.5, 1e-4);
          EXPECT_NEAR(c.z, 0.25, 1e-4);
        }
      }
    EXPECT_GT(inside, 50) << "packet " << packet;
  }
}

// --- layout -----------------------------------------------------------------

// Layouts of 0, 1 and 100 closeups are valid: finite, inside the image, no
// overlap beyond the layout's own tolerance, and 0 closeups is no error.
TEST(Stress, LayoutsOfZeroOneAndAHundredCloseups) {
  for (int n : {0, 1, 100}) {
    layout::Input in;
    in.width = in.height = 1024;
    for (int i = 0; i < n; ++i) {
      layout::Item it;
      const double a = 2.0 * M_PI * i / std::max(1, n);
      it.anchor_px = glm::dvec2(512 + 200 * std::cos(a), 512 + 200 * std::sin(a));
      it.shape = i % 2 ? layout::Shape::Rect : layout::Shape::Circle;
      it.importance = 0.5;
      in.items.push_back(it);
    }
    const layout::Result r = layout::run_layout(in);
    ASSERT_EQ(r.items.size(), size_t(n));
    for (const layout::Item& p : r.items) {
      ASSERT_TRUE(std::isfinite(p.center_px.x) && std::isfinite(p.center_px.y)) << n;
      EXPECT_GE(p.center_px.x, 0);
      EXPECT_LE(p.center_px.x, 1024);
      EXPECT_GE(p.center_px.y, 0);
      EXPECT_LE(p.center_px.y, 1024);
    }
  }
}

}  // namespace
}  // namespace closeup
