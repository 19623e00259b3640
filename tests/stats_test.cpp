// The skip counters: what a frame dispatched, uploaded and
// read back, and what the marching passes sampled and skipped, asserted on
// real kernels at every packet width. Counting must not change a pixel.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "host/frame/frame.h"
#include "host/frame/frame_stats.h"
#include "host/gpu/closeup_pass.h"
#include "host/gpu/device_volumes.h"
#include "host/gpu/overview_pass.h"
#include "host/phantom/demo_scene.h"
#include "host/phantom/phantom.h"
#include "host/phantom/test_volumes.h"
#include "host/scene/camera.h"
#include "host/scene/closeup_geometry.h"
#include "host/io/nifti_io.h"
#include "host/scene/transfer_function.h"
#include "tests/child_process.h"
#include "tests/test_device.h"
#include "tests/test_scenes.h"

#ifndef CLOSEUP_BINARY
#error "CLOSEUP_BINARY must name the built closeup program (tests/CMakeLists.txt)"
#endif

namespace closeup {
namespace {

using Analytic = AnalyticVolumes;

OverviewCamera small_camera(const Volume& v, int w, int h) {
  OverviewSettings s;
  s.azimuth_deg = 25;
  s.elevation_deg = 10;
  return make_overview_camera(s, v, w, h);
}

bool same_bytes(const void* a, const void* b, size_t n) { return std::memcmp(a, b, n) == 0; }

// Counting on and off: the same bytes from the overview (sampled and exact,
// raw and colour-only) and from every closeup style, at every packet width.
TEST(Stats, CountingChangesNoPixel) {
  ClContext& cl = test_context();
  Analytic a;
  DeviceVolumes dv(cl, {&a.ct, &a.pt});
  const OverviewCamera cam = small_camera(a.ct, 40, 36);
  for (int p : kPacketWidths) {
    OverviewPass off(cl, p, true, false), on(cl, p, true, true);
    for (int exact = 0; exact < 3; ++exact)
      for (int raw = 0; raw < 2; ++raw) {
        OverviewRequest req;
        req.window = {-160, 240};
        req.mip = MipMode(exact);
        req.raw = raw;
        off.run(cam, dv, req);
        const OverviewImage x = off.read();
        on.run(cam, dv, req);
        const OverviewImage y = on.read();
        EXPECT_TRUE(same_bytes(x.value.data(), y.value.data(), x.value.size() * sizeof(float))) << p << exact << raw;
        EXPECT_TRUE(same_bytes(x.rgba.data(), y.rgba.data(), x.rgba.size())) << p << exact << raw;
        EXPECT_GT(on.counts().rays, 0u) << p << exact << raw;
        EXPECT_EQ(off.counts().total, 0u);  // no counting build: nothing counted
      }
    CloseupPass coff(cl, true, p, false), con(cl, true, p, true);
    for (int is3d = 0; is3d < 2; ++is3d)
      for (int style = 0; style < (is3d ? 6 : 4); ++style) {
        std::vector<CuCloseup> cus;
        for (int i = 0; i < 3; ++i) {
          Closeup c;
          c.kind = is3d ? CloseupKind::Volume3D : CloseupKind::Slice2D;
          c.center_mm = glm::dvec3(3.0 * i - 3, 2, -1);
          c.size_mm = 30;
          c.center_px = glm::dvec2(18 + 22 * i, 20 + 9 * i);
          if (is3d) {
            c.style3d = Style3D(style);
            c.radius_px = 12;
            c.rotation = glm::normalize(glm::dvec4(1, 0.2 * i, -0.3, 0.1));
            c.iso_value = 300.0;
          } else {
            c.style2d = Style2D(style);
            c.size_px = glm::dvec2(20, 16);
            c.normal = glm::normalize(glm::dvec3(0.2, 1, 0.3 * i));
            c.thickness_mm = style == int(Style2D::Slice) ? 0.0 : 5;
          }
          const std::vector<int> vols = i == 0 ? std::vector<int>{0} : i == 1 ? std::vector<int>{1} : std::vector<int>{0, 1};
          cus.push_back(make_cu_closeup(c, vols, dv, a.shown, 0.5));
        }
        coff.run(cus, dv, a.shown, 72, 48);
        con.run(cus, dv, a.shown, 72, 48);
        const auto x = coff.read_rgba(), y = con.read_rgba();
        EXPECT_TRUE(same_bytes(x.data(), y.data(), x.size() * sizeof(glm::vec4))) << p << " " << is3d << style;
        const SampleCounts& c = con.counts();
        if (is3d) {
          EXPECT_GT(c.rays, 0u) << p << style;
          EXPECT_GT(c.taken, 0u) << p << style;
          EXPECT_LE(c.taken + c.brick, c.total) << p << style;
          EXPECT_EQ(c.pixels_2d, 0u) << p << style;
        } else {
          EXPECT_EQ(c.rays, 0u) << p << style;
          EXPECT_GT(c.pixels_2d, 0u) << p << style;
          EXPECT_GT(c.taken_2d, 0u) << p << style;
          EXPECT_LE(c.taken_2d, c.total_2d) << p << style;
        }
      }
  }
}

// Without the stop at the volume's max, the overview MIP never stops a ray
// early: every sample of every ray is taken or skipped in a brick, and
// without brick skipping all are taken. The totals do not depend on the
// skipping, nor on the packet width.
TEST(Stats, OverviewSamplesAreTakenOrSkippedInBricks) {
  ClContext& cl = test_context();
  Analytic a;
  DeviceVolumes dv(cl, {&a.ct});
  const OverviewCamera cam = small_camera(a.ct, 48, 40);
  OverviewRequest req;
  req.window = {-160, 240};
  req.stop_at_max = false;
  req.mip = MipMode::Sampled;  // lattice samples (the cell walks count cells)
  uint64_t rays = 0, total = 0;
  for (int p : kPacketWidths) {
    OverviewPass skip(cl, p, true, true), all(cl, p, false, true);
    skip.run(cam, dv, req);
    all.run(cam, dv, req);
    const SampleCounts s = skip.counts(), n = all.counts();
    EXPECT_EQ(n.taken, n.total) << p;
    EXPECT_EQ(n.brick, 0u) << p;
    EXPECT_EQ(s.total, n.total) << p;
    EXPECT_EQ(s.rays, n.rays) << p;
    EXPECT_EQ(s.taken + s.brick, s.total) << p;
    EXPECT_GT(s.brick, 0u) << p;  // the analytic CT has empty bricks around the body
    if (rays == 0) {
      rays = s.rays;
      total = s.total;
    }
    EXPECT_EQ(s.rays, rays) << p;
    EXPECT_EQ(s.total, total) << p;
  }
  // Every ray that met the box: the pixels with a value.
  OverviewPass plain(cl, 1);
  plain.run(cam, dv, req);
  const OverviewImage img = plain.read();
  uint64_t hits = 0;
  for (float v : img.value) hits += !std::isnan(v);
  EXPECT_EQ(rays, hits);
}

// Beyond bricks: an overview ray stops once its max
// reaches the volume's max. On a uniform ball (its value is the volume's
// max) the rays through it stop at the ball, and no output changes: values,
// positions and colours have the same bytes as without the stop, sampled
// and exact, at every packet width.
TEST(Stats, OverviewRaysStopAtTheVolumesMaxChangingNothing) {
  ClContext& cl = test_context();
  const Volume ball = ball_volume(40, 1.0, 9.0, 1000.0f);
  DeviceVolumes dv(cl, {&ball});
  const OverviewCamera cam = small_camera(ball, 48, 40);
  for (int p : kPacketWidths) {
    OverviewPass pass(cl, p, true, true);
    for (int exact = 0; exact < 3; ++exact) {
      OverviewRequest req;
      req.window = {0, 1000};
      req.mip = MipMode(exact);
      req.stop_at_max = false;
      pass.run(cam, dv, req);
      const OverviewImage a = pass.read();
      const SampleCounts all = pass.counts();
      req.stop_at_max = true;
      pass.run(cam, dv, req);
      const OverviewImage b = pass.read();
      const SampleCounts stop = pass.counts();
      const size_t n = a.value.size();
      EXPECT_TRUE(same_bytes(a.value.data(), b.value.data(), n * sizeof(float))) << p << exact;
      EXPECT_TRUE(same_bytes(a.position.data(), b.position.data(), n * sizeof(glm::vec4))) << p << exact;
      EXPECT_TRUE(same_bytes(a.rgba.data(), b.rgba.data(), n * 4)) << p << exact;
      EXPECT_EQ(stop.rays, all.rays) << p << exact;
      if (MipMode(exact) == MipMode::Sampled) {
        EXPECT_EQ(all.stopped(), 0u) << p;
        EXPECT_EQ(stop.total, all.total) << p;
        // Rays through the ball's core stop there: a good share of all samples.
        EXPECT_GT(double(stop.stopped()) / double(stop.total), 0.05) << p;
        EXPECT_LT(stop.taken, all.taken) << p;
      } else {
        // The cell walks: once a lane holds the volume's max, every brick
        // ahead is crossed in one step anyway (its max cannot beat it), so
        // the stop saves at most that.
        EXPECT_LE(stop.total, all.total) << p;
      }
    }
  }
}

// Beyond bricks: the coarse level of the brick grid (4^3
// bricks a cell). MIP rays cross empty coarse cells in one look-up, with
// the same outputs to the byte (overview raw and colour-only, sampled and
// by cells; MIP closeups) and the same samples or cells taken, in fewer
// look-ups.
TEST(Stats, CoarseCellsChangeNoPixelAndSaveLookups) {
  ClContext& cl = test_context();
  // 130^3 voxels (9^3 bricks, 3^3 coarse cells over [0, 64), [64, 128) and
  // [128, 130) per axis) with a ball at index (96, 96, 96), inside the
  // middle coarse cell: the others are empty.
  const Volume ball = ball_volume(130, 1.0, 12.0, 1000.0f, glm::dvec3(31.5));
  DeviceVolumes coarse(cl, {&ball}, true), plain(cl, {&ball}, false);
  const OverviewCamera cam = small_camera(ball, 48, 40);
  ShownVolume sv;
  sv.window = {0, 1000};
  sv.tf = make_tf_table(default_tf(Modality::PT, sv.window));
  const std::vector<ShownVolume> shown = {sv};
  Closeup c;
  c.kind = CloseupKind::Volume3D;
  c.style3d = Style3D::Mip;
  c.center_mm = glm::dvec3(20, 25, 30);  // the ball's near side and the empty cells before it
  c.size_mm = 110;
  c.radius_px = 20;
  c.center_px = glm::dvec2(24, 24);
  for (int p : kPacketWidths) {
    OverviewPass pass(cl, p, true, true);
    for (int raw = 0; raw < 2; ++raw)
    for (MipMode mip : {MipMode::Sampled, MipMode::Exact}) {
      OverviewRequest req;
      req.window = {0, 1000};
      req.raw = raw;
      req.mip = mip;
      req.stop_at_max = false;  // every ray marches on: the look-ups are the coarse level's alone
      pass.run(cam, plain, req);
      const OverviewImage a = pass.read();
      const SampleCounts na = pass.counts();
      pass.run(cam, coarse, req);
      const OverviewImage b = pass.read();
      const SampleCounts nb = pass.counts();
      const size_t n = a.value.size();
      EXPECT_TRUE(same_bytes(a.value.data(), b.value.data(), n * sizeof(float))) << p << raw;
      EXPECT_TRUE(same_bytes(a.position.data(), b.position.data(), n * sizeof(glm::vec4))) << p << raw;
      EXPECT_TRUE(same_bytes(a.rgba.data(), b.rgba.data(), n * 4)) << p << raw;
      EXPECT_EQ(nb.taken, na.taken) << p << raw;
      // (The cell walk counts its jumps, which the coarse level makes fewer.)
      if (mip == MipMode::Sampled) {
        EXPECT_EQ(nb.brick, na.brick) << p << raw;
      }
      EXPECT_LT(double(nb.lookups), 0.8 * double(na.lookups)) << p << raw;
    }
    CloseupPass cp(cl, true, p, true);
    cp.run({make_cu_closeup(c, {0}, plain, shown, 0.5)}, plain, shown, 48, 48);
    const auto x = cp.read_rgba();
    const SampleCounts nx = cp.counts();
    cp.run({make_cu_closeup(c, {0}, coarse, shown, 0.5)}, coarse, shown, 48, 48);
    const auto y = cp.read_rgba();
    const SampleCounts ny = cp.counts();
    EXPECT_TRUE(same_bytes(x.data(), y.data(), x.size() * sizeof(glm::vec4))) << p;
    EXPECT_EQ(ny.taken, nx.taken) << p;
    if (p > 1) {
      EXPECT_LT(ny.lookups, nx.lookups) << p;  // the scalar closeup path has no coarse level
    }
  }
}

// An opaque slab in front of a bright target: DVR rays stop at the slab's
// front face, and the samples behind it are counted as stopped, against the
// closed form (within one step per ray). With the cutoff out of reach
// (opacity_cutoff > 1) nothing stops.
TEST(Stats, EarlyTerminationStopsDvrRaysBehindAnOpaqueSlab) {
  ClContext& cl = test_context();
  // 32^3 voxels of 1 mm, centred on the origin: index = world + 15.5.
  // The closeup looks along world -z (its rotation is the identity:
  // forward = -Z), so a ray meets z index 31 first: empty (0) down to 20,
  // the slab (1000) over 16..19, the target (2000) over 0..15.
  const int n = 32;
  std::vector<float> d(size_t(n) * n * n);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) d[(size_t(z) * n + y) * n + x] = z >= 20 ? 0.0f : z >= 16 ? 1000.0f : 2000.0f;
  glm::dmat4 aff(1.0);
  aff[3] = glm::dvec4(-15.5, -15.5, -15.5, 1);
  const Volume vol = make_volume<float>("slab", Modality::Other, {n, n, n}, aff, d.data());
  ShownVolume s;
  s.modality = Modality::Other;
  s.window = {0, 2000};
  // Transparent below 499, opaque (opacity 1 per mm) from 501: a sample is
  // opaque where the interpolant exceeds ~500, at z index < 19.5.
  s.tf = make_tf_table({{0, 1, 1, 1, 0}, {499, 1, 1, 1, 0}, {501, 1, 1, 1, 1}, {2000, 1, 1, 1, 1}});
  Closeup c;
  c.kind = CloseupKind::Volume3D;
  c.style3d = Style3D::Dvr;
  c.center_mm = glm::dvec3(0.0);
  c.size_mm = 60;  // sphere radius 30 mm: every ray through the box crosses its whole depth
  c.radius_px = 30;
  c.center_px = glm::dvec2(32, 32);
  const double step = 0.5, dt = 0.5;  // 1 mm voxels: the step is 0.5 mm
  DeviceVolumes dv(cl, {&vol});
  const std::vector<ShownVolume> shown = {s};
  CuCloseup cu = make_cu_closeup(c, {0}, dv, shown, step);
  ASSERT_NEAR(cu.forward.z, -1.0f, 1e-6f);
  for (int p : kPacketWidths) {
    CloseupPass pass(cl, true, p, true);
    pass.run({cu}, dv, shown, 64, 64);
    const SampleCounts k = pass.counts();
    // The rays through the box's 32 x 32 mm face (1 mm per pixel).
    EXPECT_EQ(k.rays, uint64_t(n * n)) << p;
    // Along a ray: samples over z index [-0.5, 31.5] (the box), 32 / dt of
    // them; the ray stops at its first sample below z = 19.5, so the
    // samples over [-0.5, 19.5) after that one are stopped: 20 / dt - 1.
    const double per_ray = 20.0 / dt - 1.0;
    EXPECT_NEAR(double(k.stopped()), per_ray * double(k.rays), double(k.rays)) << p;
    EXPECT_NEAR(double(k.total), 32.0 / dt * double(k.rays), double(k.rays)) << p;
    EXPECT_EQ(k.taken + k.brick + k.stopped(), k.total) << p;
    // The cutoff out of reach: the rays march on through the target.
    CuCloseup no_stop = cu;
    no_stop.opacity_cutoff = 2.0f;
    pass.run({no_stop}, dv, shown, 64, 64);
    const SampleCounts m = pass.counts();
    EXPECT_EQ(m.stopped(), 0u) << p;
    EXPECT_EQ(m.taken + m.brick, m.total) << p;
    EXPECT_EQ(m.total, k.total) << p;
  }
}

// A closeup marches its own volume domain only (no brick
// outside it is visited): its rays' samples are those of the sphere's
// chords, against the closed form 2 sqrt(R^2 - rho^2) / dt per ray (the
// lattice points of a chord: within one of that; the MIP's cells, within
// the bounds of a cell walk), for every 3D style, with the sphere inside a
// larger volume, at every packet width.
TEST(Stats, CloseupRaysSampleTheirVolumeDomainOnly) {
  ClContext& cl = test_context();
  Analytic a;
  DeviceVolumes dv(cl, {&a.ct, &a.pt});
  const double R = 8.0, k = 0.5, dt = 0.5 * a.ct.min_spacing();  // 16 mm sphere, 0.5 mm per px
  Closeup c;
  c.kind = CloseupKind::Volume3D;
  c.center_mm = glm::dvec3(1, -2, 0);  // well inside both volumes' boxes
  c.size_mm = 2 * R;
  c.radius_px = R / k;
  c.center_px = glm::dvec2(20, 20);
  c.iso_value = 300.0;
  double expected = 0;
  uint64_t rays = 0;
  for (int py = 0; py < 40; ++py)
    for (int px = 0; px < 40; ++px) {
      const double dx = px + 0.5 - 20, dy = 20 - (py + 0.5);
      if (dx * dx + dy * dy > c.radius_px.value() * c.radius_px.value()) continue;
      const double rho = std::sqrt(dx * dx + dy * dy) * k;
      expected += 2 * std::sqrt(R * R - rho * rho) / dt;
      ++rays;
    }
  for (int p : kPacketWidths) {
    CloseupPass pass(cl, true, p, true);
    for (int style = 0; style < 6; ++style) {
      c.style3d = Style3D(style);
      CuCloseup cu = make_cu_closeup(c, {0, 1}, dv, a.shown, 0.5);
      cu.opacity_cutoff = 2.0f;  // no early termination: every ray marches its whole chord
      pass.run({cu}, dv, a.shown, 40, 40);
      const SampleCounts n = pass.counts();
      EXPECT_NEAR(double(n.rays), double(rays), 0.01 * double(rays)) << p << " " << style;
      if (c.style3d == Style3D::Mip) {
        // The MIP walks the chord's cells: at most sqrt(3) per voxel of
        // chord against 2 samples per voxel (dt = 0.5 voxel), +3 face
        // crossings and the border per ray, fewer where it crosses bricks
        // in one step or stops at the window's top; none outside the sphere.
        EXPECT_LE(double(n.total), expected + 4.0 * double(rays)) << p;
        EXPECT_GT(n.taken, 0u) << p;
      } else {
        EXPECT_NEAR(double(n.total), expected, double(rays)) << p << " " << style;
      }
    }
  }
}

// The phantom scene of frame_test at 192x160, with every volume loaded.
struct StatsPhantomScene : PhantomScene {
  StatsPhantomScene() : PhantomScene(192, 160) {}
  int index_of(const std::string& name) const { return scene_index(scene, name); }
};

// An unchanged frame dispatches nothing and moves no byte either way.
TEST(Stats, AnUnchangedFrameDispatchesAndTransfersNothing) {
  ClContext& cl = test_context();
  StatsPhantomScene ps;
  for (int p : kPacketWidths) {
    FrameRenderer fr(cl, true, p);
    const Frame a = fr.render(ps.scene, ps.vols);
    EXPECT_GT(a.stats.total().dispatches, 0u) << p;
    EXPECT_GT(a.stats.volumes.uploaded_bytes, 0u) << p;
    EXPECT_GT(a.stats.total().read_back_bytes, 0u) << p;
    EXPECT_GT(a.stats.overview_samples.taken, 0u) << p;
    EXPECT_GT(a.stats.closeup_samples.taken, 0u) << p;
    const Frame b = fr.render(ps.scene, ps.vols);
    const PassCost t = b.stats.total();
    EXPECT_EQ(t.dispatches, 0u) << p;
    EXPECT_EQ(t.uploaded_bytes, 0u) << p;
    EXPECT_EQ(t.read_back_bytes, 0u) << p;
    EXPECT_FALSE(b.stats.overview_cast) << p;
    EXPECT_FALSE(b.stats.closeups_cast) << p;
    EXPECT_EQ(a.rgba, b.rgba) << p;
  }
}

// A volume no view uses is never uploaded, even when it is loaded: the
// frame uploads exactly what the used volumes' device copy takes.
TEST(Stats, AVolumeNoViewUsesIsNeverUploaded) {
  ClContext& cl = test_context();
  StatsPhantomScene ps;
  // Closeups of the CT and the PET only; the MRI stays in the scene.
  for (Closeup& c : ps.scene.closeups) {
    std::vector<std::string> keep;
    for (const std::string& v : c.volumes)
      if (v != ps.scene.volumes[2].name) keep.push_back(v);
    c.volumes = keep.empty() ? std::vector<std::string>{ps.scene.volumes[0].name} : keep;
  }
  size_t expected = 0, with_mr = 0;
  {
    const size_t before = cl.uploaded_bytes();
    DeviceVolumes used(cl, {&ps.ph.ct, &ps.ph.pet});
    expected = cl.uploaded_bytes() - before;
    DeviceVolumes all(cl, {&ps.ph.ct, &ps.ph.pet, &ps.ph.mr});
    with_mr = cl.uploaded_bytes() - before - expected;
  }
  ASSERT_GT(with_mr, expected);
  ASSERT_EQ(used_volumes(ps.scene).size(), 2u);
  FrameRenderer fr(cl);
  const Frame f = fr.render(ps.scene, ps.vols);
  EXPECT_EQ(f.stats.volumes.uploaded_bytes, expected);
  // Brought into a view, it is uploaded (with the others: one device set).
  ps.scene.closeups[0].volumes = {ps.scene.volumes[2].name};
  const Frame g = fr.render(ps.scene, ps.vols);
  EXPECT_EQ(g.stats.volumes.uploaded_bytes, with_mr);
}

// A scene without 2D closeups runs no 2D work; one with them does.
TEST(Stats, NoTwoDCloseupsMeansNoTwoDSamples) {
  ClContext& cl = test_context();
  StatsPhantomScene ps;
  std::vector<Closeup> only3d, with2d;
  for (const Closeup& c : ps.scene.closeups) (c.kind == CloseupKind::Volume3D ? only3d : with2d).push_back(c);
  ASSERT_FALSE(only3d.empty());
  ASSERT_FALSE(with2d.empty());  // Figure 1 has both kinds
  for (int p : kPacketWidths) {
    FrameRenderer fr(cl, true, p);
    ps.scene.closeups = only3d;
    const Frame a = fr.render(ps.scene, ps.vols);
    EXPECT_TRUE(a.stats.closeups_cast);
    EXPECT_GT(a.stats.closeup_samples.taken, 0u) << p;
    EXPECT_EQ(a.stats.closeup_samples.pixels_2d, 0u) << p;
    EXPECT_EQ(a.stats.closeup_samples.total_2d, 0u) << p;
    ps.scene.closeups = with2d;
    const Frame b = fr.render(ps.scene, ps.vols);
    EXPECT_GT(b.stats.closeup_samples.pixels_2d, 0u) << p;
    EXPECT_GT(b.stats.closeup_samples.taken_2d, 0u) << p;
    EXPECT_EQ(b.stats.closeup_samples.rays, 0u) << p;  // no 3D closeup left
  }
}

// On the phantom, brick skipping (and, for DVR, early termination) skips a
// large share of the samples. Measured on the phantom at 1/4 scale (192 x
// 160, packet widths 1 to 16): overview MIP 54-57% skipped; DVR 67-71%
// (bricks 58-62%, stopped 8.3%). The floors are well below that, so that a
// new phantom passes while a skip that stops working does not.
TEST(Stats, PhantomSkipsMostSamples) {
  ClContext& cl = test_context();
  StatsPhantomScene ps;
  // The overview MIP of the CT (its raw values, exact: no window floor).
  // A DVR closeup of the CT whose volume domain holds the whole trunk and
  // the air around it (the CT's default TF: air transparent, bone nearly
  // opaque), looking through the body from the front: air bricks are
  // skipped, and rays stop in the body.
  Closeup c;
  c.kind = CloseupKind::Volume3D;
  c.style3d = Style3D::Dvr;
  c.volumes = {ps.scene.volumes[0].name};
  c.center_mm = ps.ph.ct.world_bounds().center();
  c.size_mm = 0.9 * ps.ph.ct.world_bounds().diagonal();
  c.rotation = overview_rotation(ps.scene.overview);
  c.radius_px = 60;
  c.center_px = glm::dvec2(96, 80);
  ps.scene.closeups = {c};
  ps.scene.overview.reference = ps.scene.volumes[0].name;
  for (int p : kPacketWidths) {
    FrameRenderer fr(cl, true, p);
    FrameOptions raw;
    raw.read_overview = true;
    raw.run_layout = false;  // the closeup where it was put
    const Frame f = fr.render(ps.scene, ps.vols, raw);
    const SampleCounts& o = f.stats.overview_samples;
    const SampleCounts& cs = f.stats.closeup_samples;
    std::printf("packet %d: overview MIP %.1f%% skipped (bricks %.1f%%); DVR closeups %.1f%% skipped (bricks %.1f%%, "
                "stopped %.1f%%)\n",
                p, 100 * o.skipped_fraction(), 100.0 * double(o.brick) / double(o.total), 100 * cs.skipped_fraction(),
                100.0 * double(cs.brick) / double(cs.total), 100.0 * double(cs.stopped()) / double(cs.total));
    EXPECT_GT(o.skipped_fraction(), 0.30) << p;
    EXPECT_GT(cs.skipped_fraction(), 0.30) << p;
    EXPECT_GT(double(cs.brick) / double(cs.total), 0.20) << p;
    EXPECT_GT(double(cs.stopped()) / double(cs.total), 0.02) << p;  // early termination in the body
  }
}

// `closeup render ... --stats` prints the frame's stats on stdout (one line
// per pass, the skipped fraction of the overview's samples) and nothing on
// stderr; without --stats it prints none of them.
TEST(Stats, RenderStatsPrintsEveryPass) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("closeup_stats_test_" + std::to_string(getpid()));
  fs::create_directories(dir);
  save_nifti(ball_volume(40, 1.0, 9.0, 1000.0f), (dir / "ball.nii").string());
  const std::vector<std::string> args = {CLOSEUP_BINARY, "render", "--volume", "B=" + (dir / "ball.nii").string(),
                                         "--reference", "B", "--size", "64x48", "--out", (dir / "b.png").string()};
  std::vector<std::string> with = args;
  with.push_back("--stats");
  const ChildResult r = run_child(with, {}, dir / "out.txt", dir / "err.txt");
  EXPECT_TRUE(r.exited && r.exit_code == 0) << r.err;
  EXPECT_EQ(r.err, "");
  for (const char* s : {"startup: kernels ", "volumes loaded ", "bricked and uploaded ", "first frame ", "frame: ",
                        "volumes ", "overview ", "closeups ", "composite ", " rays, ", "% skipped"})
    EXPECT_NE(r.out.find(s), std::string::npos) << "no '" << s << "' in\n" << r.out;
  const ChildResult q = run_child(args, {}, dir / "out2.txt", dir / "err2.txt");
  EXPECT_TRUE(q.exited && q.exit_code == 0) << q.err;
  EXPECT_EQ(q.out.find("dispatch"), std::string::npos) << q.out;
  EXPECT_EQ(q.out.find("startup"), std::string::npos) << q.out;
  fs::remove_all(dir);
}

// The stats print as one line per pass, with the skipped fraction.
TEST(Stats, FormatNamesEveryPass) {
  FrameStats s;
  s.overview_cast = s.closeups_cast = s.samples_counted = true;
  s.overview.dispatches = 1;
  s.overview_samples.rays = 10;
  s.overview_samples.total = 200;
  s.overview_samples.taken = 50;
  s.overview_samples.brick = 150;
  s.closeup_samples.total = 100;
  s.closeup_samples.taken = 40;
  s.closeup_samples.brick = 20;
  const std::vector<std::string> lines = format_frame_stats(s);
  std::string all;
  for (const std::string& l : lines) all += l + "\n";
  EXPECT_NE(all.find("overview"), std::string::npos) << all;
  EXPECT_NE(all.find("closeups"), std::string::npos) << all;
  EXPECT_NE(all.find("composite"), std::string::npos) << all;
  EXPECT_NE(all.find("75.0% skipped"), std::string::npos) << all;  // (200 - 50) / 200
  EXPECT_NE(all.find("40 stopped early (40.0%)"), std::string::npos) << all;  // 100 - 40 - 20
  EXPECT_NE(all.find("60.0% skipped"), std::string::npos) << all;
}

// The viewer's host frame times: nearest-rank percentiles of what it holds.
TEST(Stats, FramePercentilesAreNearestRank) {
  std::vector<double> ms;
  for (int i = 100; i >= 1; --i) ms.push_back(double(i));
  EXPECT_EQ(format_frame_percentiles(ms), "frames: p50 50.0 ms, p95 95.0 ms, max 100.0 ms (of the last 100)");
  EXPECT_EQ(format_frame_percentiles({7.25}), "frames: p50 7.2 ms, p95 7.2 ms, max 7.2 ms (of the last 1)");
  EXPECT_EQ(format_frame_percentiles({}), "");
  StartupCost s{812.4, 640.0, 95.2, 310.6};
  EXPECT_EQ(format_startup(s),
            "startup: kernels 812 ms, volumes loaded 640 ms, bricked and uploaded 95 ms, first frame 311 ms");
}

}  // namespace
}  // namespace closeup
