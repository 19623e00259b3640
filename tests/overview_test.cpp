// The overview kernel on PoCL against the double-precision reference and
// against phantoms with known answers.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "host/scene/camera.h"
#include "host/core/error.h"
#include "host/gpu/device_volumes.h"
#include "host/gpu/overview_pass.h"
#include "host/phantom/random.h"
#include "host/phantom/test_volumes.h"
#include "tests/reference/overview_reference.h"
#include "tests/test_device.h"

namespace closeup {
namespace {

TEST(Overview, UniformBallIsItsValueInsideItsOutlineAndNaNOffTheBox) {
  ClContext& cl = test_context();
  const Volume vol = ball_volume(40, 2.0, 12.0, 7.5f);
  DeviceVolumes dv(cl, {&vol});
  OverviewSettings s;
  s.fov_mm = 200.0;  // the box (80 mm) is well inside the image
  for (int packet : kPacketWidths) {
    OverviewPass pass(cl, packet);
    const OverviewCamera cam = make_overview_camera(s, vol, 64, 64);
    pass.run(cam, dv, OverviewRequest{});
    const OverviewImage img = pass.read();
    int inside = 0;
    for (int y = 0; y < 64; ++y)
      for (int x = 0; x < 64; ++x) {
        glm::dvec3 o, d;
        cam.pixel_ray(x, y, o, d);
        // Distance of the ray from the ball centre (the origin), in mm.
        const double dist = glm::length(o - d * glm::dot(o, d));
        const float v = img.value[size_t(y) * 64 + x];
        if (dist < (12.0 - 1.0) * 2.0) {
          EXPECT_NEAR(v, 7.5, 7.5 * 1e-4) << x << "," << y;
          ++inside;
        } else if (std::fabs(o.x) > 41.0 || std::fabs(o.z) > 41.0) {
          EXPECT_TRUE(std::isnan(v)) << x << "," << y;
          EXPECT_EQ(img.rgba[4 * (size_t(y) * 64 + x) + 3], 0);
        }
      }
    EXPECT_GT(inside, 50);
  }
}


struct Comparison {
  int compared = 0, value_fail = 0, pos_fail = 0, miss_mismatch = 0;
  double max_err = 0;
};

// Kernel vs reference: values within tol (data units) on all but a small
// fraction of pixels (rays that graze the box may gain or lose the one
// sample at its face through float rounding of the entry point), and every
// reported position holds the reported value and lies on the pixel's ray.
Comparison compare(const Volume& vol, const OverviewImage& img, const reference::RefCamera& rc,
                   const OverviewCamera& cam, double step, double tol) {
  Comparison c;
  const auto ref = reference::reference_overview(vol, rc, step);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const size_t i = size_t(y) * img.width + x;
      const double kv = img.value[i], rv = ref[i].value;
      if (std::isnan(kv) != std::isnan(rv)) {
        ++c.miss_mismatch;
        continue;
      }
      if (std::isnan(kv)) continue;
      ++c.compared;
      const double err = std::fabs(kv - rv);
      c.max_err = std::max(c.max_err, err);
      if (err > tol) ++c.value_fail;
      const glm::dvec3 p(img.position[i]);
      glm::dvec3 o, d;
      cam.pixel_ray(x, y, o, d);
      const glm::dvec3 w2i_p(vol.world_to_voxel() * glm::dvec4(p, 1.0));
      const double at_p = vol.sample_index(w2i_p);
      const double off_ray = glm::length((p - o) - d * glm::dot(p - o, d));
      const double depth_err = std::fabs(img.position[i].w - glm::dot(p - cam.center, cam.forward));
      if (std::fabs(at_p - kv) > tol || off_ray > 1e-3 * cam.fov_mm || depth_err > 1e-4 * cam.fov_mm) ++c.pos_fail;
    }
  return c;
}

TEST(Overview, MatchesDoublePrecisionReferenceOnRandomCameras) {
  ClContext& cl = test_context();
  const Volume vol = blob_volume({26, 21, 17}, oblique_affine({1.7, 2.1, 3.2}, 23.0, {-20, 15, -30}), 7);
  DeviceVolumes dv(cl, {&vol});
  const double range = vol.max_value() - vol.min_value();
  const double tol = 1e-4 * range;
  SplitMix64 rng(1234);
  auto u = [&rng] { return rng.uniform(); };
  std::vector<std::unique_ptr<OverviewPass>> passes;
  for (int packet : kPacketWidths) passes.push_back(std::make_unique<OverviewPass>(cl, packet));
  for (int trial = 0; trial < 12; ++trial) {
    OverviewSettings s;
    s.view = View(trial % 6);
    s.azimuth_deg = trial < 6 ? 0.0 : 360.0 * u();
    s.elevation_deg = trial < 6 ? 0.0 : 170.0 * u() - 85.0;
    s.perspective = trial % 3 == 2;
    s.step = 0.3 + 0.7 * u();
    const Box3 box = vol.world_bounds();
    s.fov_mm = box.diagonal() * (0.6 + 0.8 * u());
    glm::dvec3 offset;  // one draw per statement: a fixed order
    offset.x = u();
    offset.y = u();
    offset.z = u();
    s.center_mm = box.center() + (offset - 0.5) * 10.0;
    const int w = 37 + trial, h = 29 + 2 * trial;  // not multiples of the packet
    const OverviewCamera cam = make_overview_camera(s, vol, w, h);
    const auto rc = reference::reference_camera(s, vol, w, h);
    for (const auto& pass : passes) {
      OverviewRequest req;
      req.step = s.step;
      req.mip = MipMode::Sampled;  // the reference's max of the samples
      pass->run(cam, dv, req);
      const OverviewImage img = pass->read();
      const Comparison c = compare(vol, img, rc, cam, s.step, tol);
      SCOPED_TRACE("trial " + std::to_string(trial) + " packet " + std::to_string(pass->packet()));
      EXPECT_GT(c.compared, w * h / 10);
      EXPECT_LE(c.miss_mismatch, w * h / 200 + 1);
      EXPECT_LE(c.value_fail, c.compared / 200 + 1) << "max err " << c.max_err;
      EXPECT_LE(c.pos_fail, c.compared / 200 + 1);
    }
  }
}

// The camera conventions: host/scene/camera.cpp against the reference's own
// derivation, and the docs/design.md table's "image right is".
TEST(Overview, CameraMatchesConventions) {
  const Volume vol = ball_volume(8, 1.0, 2.0, 1.0f);
  // right = forward x up: "left" (forward +x, up +z) has image right
  // posterior (-y), "right" has it anterior (+y).
  const struct { View v; glm::dvec3 right; } table[] = {
      {View::Anterior, {-1, 0, 0}}, {View::Posterior, {1, 0, 0}}, {View::Left, {0, -1, 0}},
      {View::Right, {0, 1, 0}}, {View::Superior, {1, 0, 0}}, {View::Inferior, {-1, 0, 0}}};
  for (const auto& row : table) {
    OverviewSettings s;
    s.view = row.v;
    const OverviewCamera cam = make_overview_camera(s, vol, 10, 10);
    EXPECT_NEAR(glm::length(cam.right - row.right), 0.0, 1e-12) << int(row.v);
  }
  SplitMix64 rng(5);
  auto u = [&rng] { return rng.uniform(-180.0, 180.0); };
  for (int i = 0; i < 20; ++i) {
    OverviewSettings s;
    s.view = View(i % 6);
    s.azimuth_deg = u();
    s.elevation_deg = u() / 2;
    const OverviewCamera cam = make_overview_camera(s, vol, 30, 20);
    const auto rc = reference::reference_camera(s, vol, 30, 20);
    EXPECT_NEAR(glm::length(cam.forward - rc.forward), 0.0, 1e-12);
    EXPECT_NEAR(glm::length(cam.up - rc.up), 0.0, 1e-12);
    EXPECT_NEAR(glm::length(cam.right - rc.right), 0.0, 1e-12);
    EXPECT_NEAR(cam.pixel_mm, rc.pixel_mm, 1e-12);
    // A point projects to the pixel whose ray passes through it.
    glm::dvec3 o, d;
    cam.pixel_ray(7, 11, o, d);
    const glm::dvec2 p = cam.project(o + d * 3.0);
    EXPECT_NEAR(p.x, 7.5, 1e-9);
    EXPECT_NEAR(p.y, 11.5, 1e-9);
  }
}

OverviewImage render(ClContext& cl, const Volume& vol, const OverviewSettings& s, int w, int h, int packet,
                     bool skip = true, bool raw = true, glm::dvec2 window = {0, 1}, MipMode mip = MipMode::Refined) {
  DeviceVolumes dv(cl, {&vol});
  OverviewPass pass(cl, packet, skip);
  OverviewRequest req;
  req.step = s.step;
  req.mip = mip;
  req.raw = raw;
  req.window = window;
  pass.run(make_overview_camera(s, vol, w, h), dv, req);
  return pass.read();
}

// Axis-parallel rays through an axis-aligned grid, with the image centred on
// voxel centres: every ray runs exactly along a voxel column, so its max is
// the max of that column's voxels.
TEST(Overview, AxisAlignedRaysGiveColumnMaxima) {
  ClContext& cl = test_context();
  const glm::ivec3 n(12, 10, 9);
  std::vector<int16_t> raw(size_t(n.x) * n.y * n.z);
  for (size_t i = 0; i < raw.size(); ++i) raw[i] = int16_t((i * 7919) % 1000 - 300);
  const Volume vol = make_volume<int16_t>("grid", Modality::CT, n, glm::dmat4(1.0), raw.data());
  for (int packet : kPacketWidths) {
    OverviewSettings s;
    s.view = View::Anterior;  // rays along -y; image right = -x, up = +z
    s.center_mm = glm::dvec3(5.5, 4.5, 4.0);  // between voxel centres for even counts: pixel centres land on voxels
    s.fov_mm = 12.0;  // 1 mm pixels, 12 px wide = the volume's x extent
    const OverviewImage img = render(cl, vol, s, 12, 9, packet);
    for (int py = 0; py < 9; ++py)
      for (int px = 0; px < 12; ++px) {
        const int i = 11 - px, k = 8 - py;  // right = -x, rows down = -z
        double m = -1e9;
        for (int j = 0; j < n.y; ++j) m = std::max(m, vol.value(i, j, k));
        EXPECT_NEAR(img.value[size_t(py) * 12 + px], m, 1e-3) << px << "," << py << " packet " << packet;
      }
  }
}

// A camera direction lying in a face plane: rays along +z through the
// planes x = -0.5 and x = 3.5 (the box's faces) are inside, boundaries
// included; rays beyond them miss.
TEST(Overview, RaysInAFacePlaneAreInside) {
  ClContext& cl = test_context();
  std::vector<uint8_t> raw(64, 10);
  const Volume vol = make_volume<uint8_t>("cube", Modality::Other, {4, 4, 4}, glm::dmat4(1.0), raw.data());
  OverviewSettings s;
  s.view = View::Inferior;  // forward +z, up +y, right = -x
  s.fov_mm = 8.0;           // 1 mm pixels: pixel px has x = -(px + 0.5 - 4) = 3.5 - px
  s.center_mm = glm::dvec3(0.0, 1.5, 1.5);
  for (int packet : kPacketWidths) {
    const OverviewImage img = render(cl, vol, s, 8, 1, packet);
    for (int px = 0; px < 8; ++px) {
      const double x = 3.5 - px;
      const float v = img.value[size_t(px)];
      if (x >= -0.5)
        EXPECT_NEAR(v, 10.0, 1e-4) << "x " << x;
      else
        EXPECT_TRUE(std::isnan(v)) << "x " << x;
    }
  }
}

// A 1-voxel-thick volume seen edge-on and face-on, and a constant volume.
TEST(Overview, ThinAndConstantVolumes) {
  ClContext& cl = test_context();
  std::vector<float> slab(20 * 20);
  for (int i = 0; i < 400; ++i) slab[size_t(i)] = float(i % 20) * 2.0f + float(i / 20) * 0.5f;
  const Volume thin = make_volume<float>("thin", Modality::Other, {20, 20, 1}, glm::dmat4(1.0), slab.data());
  for (int packet : kPacketWidths) {
    for (View v : {View::Superior, View::Anterior, View::Left}) {
      OverviewSettings s;
      s.view = v;
      s.step = 0.25;
      // 25 px: the middle row's rays run through the slab's mid-plane edge-on.
      const OverviewImage img = render(cl, thin, s, 25, 25, packet, true, true, {0, 1}, MipMode::Sampled);
      const auto rc = reference::reference_camera(s, thin, 25, 25);
      const auto ref = reference::reference_overview(thin, rc, 0.25);
      int hits = 0;
      for (size_t i = 0; i < ref.size(); ++i) {
        if (std::isnan(ref[i].value)) continue;
        ++hits;
        EXPECT_NEAR(img.value[i], ref[i].value, 1e-3) << "view " << int(v) << " px " << i;
      }
      EXPECT_GT(hits, 10);
    }
  }
  std::vector<float> flat(8 * 8 * 8, 3.25f);
  const Volume constant = make_volume<float>("flat", Modality::Other, {8, 8, 8}, glm::dmat4(1.0), flat.data());
  OverviewSettings s;
  s.azimuth_deg = 33;
  s.elevation_deg = 21;
  const OverviewImage img = render(cl, constant, s, 16, 16, 0);
  int hits = 0;
  for (float v : img.value)
    if (!std::isnan(v)) {
      EXPECT_NEAR(v, 3.25, 1e-5);
      ++hits;
    }
  EXPECT_GT(hits, 50);
}

// NaN and Inf voxels never raise the MIP: they are counted, warned about and
// stored as the volume's minimum.
TEST(Overview, NonFiniteVoxelsAreIgnored) {
  ClContext& cl = test_context();
  std::vector<float> data(10 * 10 * 10, 1.0f);
  data[22] = NAN;
  data[23] = INFINITY;
  data[24] = -INFINITY;
  for (int k = 4; k < 7; ++k)
    for (int j = 4; j < 7; ++j)
      for (int i = 4; i < 7; ++i) data[size_t(k * 100 + j * 10 + i)] = 4.0f;
  static int warnings = 0;
  warnings = 0;
  auto old = set_warning_sink([](const std::string&) { ++warnings; });
  const Volume vol = make_volume<float>("nan", Modality::PT, {10, 10, 10}, glm::dmat4(1.0), data.data());
  set_warning_sink(old);
  EXPECT_EQ(vol.nonfinite_voxels, 3u);
  EXPECT_EQ(warnings, 1);
  EXPECT_NEAR(vol.max_value(), 4.0, 1e-9);
  OverviewSettings s;
  const OverviewImage img = render(cl, vol, s, 20, 20, 0);
  float m = -1;
  for (float v : img.value)
    if (!std::isnan(v)) {
      EXPECT_TRUE(std::isfinite(v));
      EXPECT_LE(v, 4.0f + 1e-4f);
      m = std::max(m, v);
    }
  EXPECT_NEAR(m, 4.0, 1e-3);
}

// Brick skipping (running max, and the window floor for colour-only
// frames) must not change a result: compare with a kernel that marches every
// sample. Same samples, same arithmetic, so the outputs are identical, in
// every MIP mode (refined and exact solve the same cells: those skipped
// cannot raise the max).
TEST(Overview, BrickSkippingChangesNothing) {
  ClContext& cl = test_context();
  const Volume vol = blob_volume({70, 60, 50}, oblique_affine({1.0, 1.0, 2.0}, 10.0, {0, 0, 0}), 99);
  ASSERT_TRUE(walk_skips_bricks(vol.bricks));  // the cell walk's skipping is exercised too
  const glm::dvec2 win{vol.min_value() + 0.4 * (vol.max_value() - vol.min_value()), vol.max_value()};
  for (int packet : kPacketWidths)
  for (MipMode mip : {MipMode::Sampled, MipMode::Refined, MipMode::Exact}) {
    SCOPED_TRACE(std::string(mip_mode_name(mip)) + " packet " + std::to_string(packet));
    OverviewSettings s;
    s.azimuth_deg = 30;
    s.elevation_deg = 20;
    s.perspective = packet == 1;
    const OverviewImage a = render(cl, vol, s, 64, 48, packet, true, true, win, mip);
    const OverviewImage b = render(cl, vol, s, 64, 48, packet, false, true, win, mip);
    const OverviewImage c = render(cl, vol, s, 64, 48, packet, true, false, win, mip);
    int n = 0;
    for (size_t i = 0; i < a.value.size(); ++i) {
      if (std::isnan(b.value[i])) {
        EXPECT_TRUE(std::isnan(a.value[i]));
        continue;
      }
      ++n;
      EXPECT_EQ(a.value[i], b.value[i]) << i;
      EXPECT_EQ(a.position[i].x, b.position[i].x) << i;
      EXPECT_EQ(a.position[i].w, b.position[i].w) << i;
    }
    EXPECT_GT(n, 1000);
    EXPECT_EQ(a.rgba, b.rgba);
    EXPECT_EQ(a.rgba, c.rgba);  // colour-only: floor skipping keeps every colour
  }
}

// The cell walk looks bricks up where the brick grid says it pays: bricks
// certain to be skippable (a max at or below another brick's min), or a grid
// large enough for rays to leave bricks behind their running max; not on a
// small grid whose bricks all overlap in value.
TEST(Overview, TheCellWalkSkipsBricksWhereTheGridSaysItPays) {
  BrickGrid small;
  small.dims = {3, 3, 2};
  for (int i = 0; i < 18; ++i) {
    small.min.push_back(uint16_t(10 + i));   // noise: every brick reaches low ...
    small.max.push_back(uint16_t(500 + i));  // ... and high
  }
  EXPECT_FALSE(walk_skips_bricks(small));
  BrickGrid with_air = small;
  with_air.min[5] = 600;  // a brick entirely above the others' maxima
  EXPECT_TRUE(walk_skips_bricks(with_air));
  BrickGrid large;
  large.dims = {4, 4, 4};
  large.min.assign(64, 10);
  large.max.assign(64, 500);
  EXPECT_TRUE(walk_skips_bricks(large));
  EXPECT_FALSE(walk_skips_bricks(BrickGrid{}));
  // On the device: the choice travels with each volume.
  const Volume ball = ball_volume(20, 2.0, 6.0, 7.5f);  // 2^3 bricks, all holding the ball and the space around it
  const Volume blob = blob_volume({70, 60, 50}, oblique_affine({1.0, 1.0, 2.0}, 10.0, {0, 0, 0}), 99);
  ASSERT_EQ(ball.bricks.max.size(), 8u);
  DeviceVolumes dv(test_context(), {&ball, &blob});
  EXPECT_EQ(dv.cu()[0].walk_skips_bricks, walk_skips_bricks(ball.bricks) ? 1 : 0);
  EXPECT_EQ(dv.cu()[1].walk_skips_bricks, 1);
}
}  // namespace
}  // namespace closeup
