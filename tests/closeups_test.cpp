// The closeup pass on PoCL: every style against the double-precision
// reference, and known answers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "host/scene/camera.h"
#include "host/scene/closeup_geometry.h"
#include "host/gpu/closeup_pass.h"
#include "host/gpu/device_volumes.h"
#include "host/gpu/overview_pass.h"
#include "host/phantom/random.h"
#include "host/phantom/test_volumes.h"
#include "host/scene/transfer_function.h"
#include "kernels/shared/classify.h"
#include "tests/reference/closeup_reference.h"
#include "tests/test_device.h"
#include "tests/test_scenes.h"

namespace closeup {
namespace {

const glm::dvec3 kBackground(CU_CLOSEUP_BACKGROUND_R, CU_CLOSEUP_BACKGROUND_G, CU_CLOSEUP_BACKGROUND_B);

using Fixture = AnalyticVolumes;

// Draws happen one per statement, in a fixed order (the order in which a
// function's arguments are evaluated is unspecified).
Closeup random_closeup(SplitMix64& rng, bool is3d, int style, int width) {
  auto u = [&rng] { return rng.uniform(); };
  auto u3 = [&u] {
    glm::dvec3 v;
    v.x = u();
    v.y = u();
    v.z = u();
    return v;
  };
  auto u2 = [&u] {
    glm::dvec2 v;
    v.x = u();
    v.y = u();
    return v;
  };
  Closeup c;
  c.kind = is3d ? CloseupKind::Volume3D : CloseupKind::Slice2D;
  c.center_mm = (u3() - 0.5) * 16.0;
  c.size_mm = 25 + 30 * u();
  c.center_px = glm::dvec2(width) * (0.3 + 0.4 * u2());
  if (is3d) {
    c.style3d = Style3D(style);
    c.radius_px = 8 + 10 * u();
    const glm::dvec3 xyz = u3() - 0.5;
    c.rotation = glm::dvec4(u() - 0.5, xyz);
    c.iso_value = 300.0;
  } else {
    c.style2d = Style2D(style);
    c.size_px = glm::dvec2(14, 12) + 14.0 * u2();
    c.alignment = Alignment(int(u() * 4) % 4);
    c.normal = glm::normalize(u3() - 0.5);
    c.thickness_mm = style == int(Style2D::Slice) ? 0.0 : 6 * u();
  }
  return c;
}

struct Diff {
  int pixels = 0, fails = 0;
  double max_err = 0;
};

Diff compare_closeups(ClContext& cl, const Fixture& fx, const std::vector<Closeup>& cs,
                      const std::vector<std::vector<int>>& vol_sets, int w, int h, double step, double tol,
                      bool skip = true, int packet = 0) {
  DeviceVolumes dv(cl, {&fx.ct, &fx.pt});
  std::vector<CuCloseup> cus;
  for (size_t i = 0; i < cs.size(); ++i) cus.push_back(make_cu_closeup(cs[i], vol_sets[i], dv, fx.shown, step));
  for (CuCloseup& c : cus) c.refine_bound = 0.0f;  // the fixed step, the reference's lattice
  CloseupPass pass(cl, skip, packet);
  pass.run(cus, dv, fx.shown, w, h);
  const auto ids = pass.read_ids();
  const auto rgba = pass.read_rgba();
  Diff d;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t o = size_t(y) * w + x;
      const int id = reference::closeup_id(cs, x, y);
      EXPECT_EQ(ids[o], id) << x << "," << y;
      if (id < 0) continue;
      std::vector<const Volume*> vols;
      std::vector<const ShownVolume*> shown;
      for (int v : vol_sets[size_t(id)]) {
        vols.push_back(v == 0 ? &fx.ct : &fx.pt);
        shown.push_back(&fx.shown[size_t(v)]);
      }
      const glm::dvec4 ref = reference::closeup_pixel(cs[size_t(id)], vols, shown, step, x, y, kBackground);
      const double err = glm::length(glm::dvec3(ref) - glm::dvec3(rgba[o]));
      ++d.pixels;
      d.max_err = std::max(d.max_err, err);
      if (err > tol) ++d.fails;
    }
  return d;
}

// Every style against the reference on random closeups. Tolerance: colour
// distance 1/255 (float output) on all but 1% of the pixels; iso surfaces
// may move by a bisection step at grazing hits, so they allow 3%.
TEST(Closeups, EveryStyleMatchesTheReference) {
  ClContext& cl = test_context();
  Fixture fx;
  SplitMix64 rng(2024);
  const int w = 96, h = 96;
  for (int is3d = 0; is3d < 2; ++is3d) {
    const int styles = is3d ? 6 : 4;
    for (int style = 0; style < styles; ++style) {
      for (int vols = 0; vols < 3; ++vols) {
        std::vector<Closeup> cs;
        std::vector<std::vector<int>> sets;
        for (int i = 0; i < 3; ++i) {
          cs.push_back(random_closeup(rng, is3d, style, w));
          sets.push_back(vols == 0 ? std::vector<int>{0} : vols == 1 ? std::vector<int>{1} : std::vector<int>{0, 1});
        }
        const bool iso = is3d && style == int(Style3D::Iso);
        for (int packet : kPacketWidths) {
          const Diff d = compare_closeups(cl, fx, cs, sets, w, h, 0.5, 1.0 / 255.0, true, packet);
          SCOPED_TRACE(std::string(is3d ? "3d " : "2d ") +
                       (is3d ? style3d_name(Style3D(style)) : style2d_name(Style2D(style))) + " volumes " +
                       std::to_string(vols) + " packet " + std::to_string(packet));
          EXPECT_GT(d.pixels, 300);
          EXPECT_LE(d.fails, d.pixels * (iso ? 3 : 1) / 100) << "max err " << d.max_err;
        }
      }
    }
  }
}


// Picking inside a closeup (CloseupPass::position_at) runs the marches that
// render the closeup, at every packet width: against the reference's pick,
// on random 3D closeups of each kind of march (MIP, iso, DVR, a blend of two
// volumes) and a 2D one, at every second pixel. The point lies on the
// pixel's ray at w (1e-3 mm); MIP: its value is the ray's max (to 1e-3 of
// the volume's range: a near-tie may pick another sample); iso: the
// crossing to dt / 64; the emission-absorption styles: the same sample or a
// neighbour (a tie at the half-opacity threshold). A pixel shows something
// to both or to neither. At most 2% of the pixels may fail.
TEST(Closeups, PickingFindsWhatEachStyleShows) {
  ClContext& cl = test_context();
  Fixture fx;
  SplitMix64 rng(77);
  const int w = 64, h = 64;
  const double step = 0.5, dt = step * std::min(fx.ct.min_spacing(), fx.pt.min_spacing());
  const glm::dmat4 w2i = glm::inverse(fx.ct.voxel_to_world());
  const double range = fx.ct.max_value() - fx.ct.min_value();
  auto value = [&](glm::dvec3 p) { return fx.ct.sample_index(glm::dvec3(w2i * glm::dvec4(p, 1.0))); };
  const int kinds[] = {int(Style3D::Mip), int(Style3D::Iso), int(Style3D::Dvr), int(Style3D::Fusion), -1};
  for (int style : kinds) {
    const Closeup c = random_closeup(rng, style >= 0, std::max(style, 0), w);
    const std::vector<int> set = style == int(Style3D::Fusion) ? std::vector<int>{0, 1} : std::vector<int>{0};
    std::vector<const Volume*> vols = {&fx.ct};
    std::vector<const ShownVolume*> shown = {&fx.shown[0]};
    if (set.size() > 1) vols.push_back(&fx.pt), shown.push_back(&fx.shown[1]);
    for (int packet : kPacketWidths) {
      SCOPED_TRACE((style >= 0 ? style3d_name(Style3D(style)) : "2d") + std::string(" packet ") + std::to_string(packet));
      DeviceVolumes dv(cl, {&fx.ct, &fx.pt});
      CloseupPass pass(cl, true, packet);
      pass.run({make_cu_closeup(c, set, dv, fx.shown, step)}, dv, fx.shown, w, h);
      const std::vector<int> ids = pass.read_ids();
      int n = 0, hits = 0, fails = 0;
      for (int y = 0; y < h; y += 2)
        for (int x = 0; x < w; x += 2) {
          if (ids[size_t(y) * w + x] != 0) continue;
          ++n;
          const glm::dvec4 got(pass.position_at(dv, x, y));
          const glm::dvec4 want = reference::closeup_position(c, vols, shown, step, x, y);
          if (std::isnan(got.w) || std::isnan(want.w)) {
            fails += std::isnan(got.w) != std::isnan(want.w);
            continue;
          }
          ++hits;
          bool ok = std::fabs(glm::length(glm::dvec3(got) - glm::dvec3(want)) - std::fabs(got.w - want.w)) <= 1e-3;
          if (style == int(Style3D::Mip)) ok = ok && value(glm::dvec3(got)) >= value(glm::dvec3(want)) - 1e-3 * range;
          else if (style == int(Style3D::Iso)) ok = ok && std::fabs(got.w - want.w) <= dt / 64;
          else if (style >= 0) ok = ok && std::fabs(got.w - want.w) <= 1.001 * dt;
          else ok = ok && got.w == 0.0;
          fails += !ok;
        }
      EXPECT_GT(n, 40);
      EXPECT_GT(hits, n / 4);
      EXPECT_LE(fails, n / 50) << "of " << n << " pixels, " << hits << " showing something";
    }
  }
}


// Runs the pass for closeups over a list of volumes shown in gray over
// their [min, max] (so a colour is a value) and returns the float colours.
struct PassOutput {
  std::vector<int> ids;
  std::vector<glm::vec4> rgba;
};
std::vector<ShownVolume> gray_over_range(const std::vector<const Volume*>& vols) {
  std::vector<ShownVolume> shown;
  for (const Volume* v : vols) {
    ShownVolume s;
    s.modality = v->modality;
    s.window = {v->min_value(), v->max_value()};
    s.tf = make_tf_table(default_tf(v->modality, s.window));
    shown.push_back(s);
  }
  return shown;
}
PassOutput run_pass(ClContext& cl, const std::vector<const Volume*>& vols, const std::vector<ShownVolume>& shown,
             const std::vector<Closeup>& cs, const std::vector<std::vector<int>>& sets, int w, int h, double step,
             bool skip = true, int packet = 0) {
  DeviceVolumes dv(cl, vols);
  std::vector<CuCloseup> cus;
  for (size_t i = 0; i < cs.size(); ++i) cus.push_back(make_cu_closeup(cs[i], sets[i], dv, shown, step));
  for (CuCloseup& c : cus) c.refine_bound = 0.0f;  // the fixed step, the reference's lattice
  CloseupPass pass(cl, skip, packet);
  pass.run(cus, dv, shown, w, h);
  return {pass.read_ids(), pass.read_rgba()};
}
double as_value(const glm::vec4& c, const ShownVolume& s) { return s.window.x + c.x * (s.window.y - s.window.x); }

// A 3D MIP closeup with the overview's rotation at magnification 1 (and the
// overview's centre, so both sample the same lattice) shows the overview's
// values inside its sphere's footprint when the sphere holds the content.
TEST(Closeups, MipAtMagnificationOneShowsTheOverview) {
  ClContext& cl = test_context();
  const Volume vol = ball_volume(40, 2.0, 10.0, 5.0f, glm::dvec3(2, -1, 3));
  OverviewSettings os;
  os.azimuth_deg = 25;
  os.elevation_deg = 15;
  const int W = 80, H = 80;
  const OverviewCamera cam = make_overview_camera(os, vol, W, H);
  DeviceVolumes dv(cl, {&vol});
  OverviewPass op(cl);
  OverviewRequest req;
  op.run(cam, dv, req);
  const OverviewImage ov = op.read();

  Closeup c;
  c.kind = CloseupKind::Volume3D;
  c.style3d = Style3D::Mip;
  c.center_mm = cam.center;
  c.rotation = overview_rotation(os);
  // The sphere's diameter is the box diagonal (the default field of view):
  // it holds the whole volume, so its chords see all the overview sees.
  c.radius_px = 40;
  c.size_mm = 2 * 40 * cam.pixel_mm;  // k = s: magnification 1
  c.center_px = glm::dvec2(W / 2.0, H / 2.0);
  const auto shown = gray_over_range({&vol});
  const PassOutput r = run_pass(cl, {&vol}, shown, {c}, {{0}}, W, H, 0.5);
  EXPECT_NEAR(closeup_magnification(c, cam), 1.0, 1e-12);
  int n = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const size_t o = size_t(y) * W + x;
      if (r.ids[o] != 0) continue;
      if (std::isnan(ov.value[o])) {  // off the volume: the closeup shows its background
        EXPECT_NEAR(r.rgba[o].x, kBackground.x, 1e-6);
        continue;
      }
      ++n;
      EXPECT_NEAR(as_value(r.rgba[o], shown[0]), ov.value[o], 1e-3 * 5.0) << x << "," << y;
    }
  EXPECT_GT(n, 2500);
}

// A uniform ball at the centre of a 3D MIP closeup looks the same from every
// rotation: a disc of its value.
TEST(Closeups, RotatingABallLeavesTheMipUnchanged) {
  ClContext& cl = test_context();
  const Volume vol = ball_volume(32, 1.0, 8.0, 3.0f);
  const auto shown = gray_over_range({&vol});
  SplitMix64 rng(11);
  auto u = [&rng] { return rng.uniform(-1.0, 1.0); };
  std::vector<glm::vec4> first;
  for (int i = 0; i < 5; ++i) {
    Closeup c;
    c.kind = CloseupKind::Volume3D;
    c.center_mm = glm::dvec3(0.0);
    c.size_mm = 30;
    c.radius_px = 20;
    c.center_px = glm::dvec2(32, 32);
    c.rotation = glm::dvec4(1, 0, 0, 0);
    if (i > 0)
      for (int e = 0; e < 4; ++e) c.rotation[e] = u();
    const PassOutput r = run_pass(cl, {&vol}, shown, {c}, {{0}}, 64, 64, 0.5);
    if (i == 0) {
      first = r.rgba;
      continue;
    }
    // k = 30 / 40 = 0.75 mm per px: the ball's outline is a circle of
    // 8 / 0.75 px. Away from its voxelised rim (2 px either side) the image
    // must not change at all.
    int compared = 0;
    for (int y = 0; y < 64; ++y)
      for (int x = 0; x < 64; ++x) {
        const double rpx = std::hypot(x + 0.5 - 32, y + 0.5 - 32);
        if (std::fabs(rpx - 8.0 / 0.75) < 2.0) continue;
        const size_t o = size_t(y) * 64 + x;
        EXPECT_NEAR(first[o].x, r.rgba[o].x, 1e-3) << "rotation " << i << " at " << x << "," << y;
        ++compared;
      }
    EXPECT_GT(compared, 3500);
  }
}

// A 2D axial slice through voxel centres shows exactly that slice's values
// at voxel centres, and a slab MIP equals the max of its single slices.
TEST(Closeups, AxialSliceShowsVoxelValuesAndSlabMipIsTheMaxOfSlices) {
  ClContext& cl = test_context();
  const glm::ivec3 n(24, 20, 16);
  std::vector<int16_t> raw(size_t(n.x) * n.y * n.z);
  for (size_t i = 0; i < raw.size(); ++i) raw[i] = int16_t((i * 2654435761u) % 2000 - 1000);
  glm::dmat4 a(1.0);
  a[0][0] = 2.0;  // 2 mm voxels along x, 1 mm along y, 3 mm along z
  a[2][2] = 3.0;
  const Volume vol = make_volume<int16_t>("ct", Modality::CT, n, a, raw.data());
  const auto shown = gray_over_range({&vol});
  Closeup c;
  c.kind = CloseupKind::Slice2D;
  c.style2d = Style2D::Slice;
  c.alignment = Alignment::Axial;  // right = -x, up = +y
  c.center_mm = glm::dvec3(23.0, 10.0, 3.0 * 7);  // plane z = slice 7
  c.size_px = glm::dvec2(24, 20);
  c.size_mm = 48;                                // 2 mm per px: one pixel per voxel along x
  c.center_px = glm::dvec2(12, 10);
  // y: 1 mm voxels but 2 mm pixels: pixel centres hit every other voxel row.
  const PassOutput r = run_pass(cl, {&vol}, shown, {c}, {{0}}, 24, 20, 0.5);
  int checked = 0;
  for (int py = 0; py < 20; ++py)
    for (int px = 0; px < 24; ++px) {
      // Pixel offset -> world (right = -x, up = +y, 2 mm per px).
      const double x = 23.0 - (px + 0.5 - 12) * 2.0, y = 10.0 + (10 - py - 0.5) * 2.0;
      const int i = int(std::lround(x / 2.0)), j = int(std::lround(y));
      if (std::fabs(x / 2.0 - i) > 1e-9 || std::fabs(y - j) > 1e-9 || i < 0 || i >= n.x || j < 0 || j >= n.y) continue;
      ++checked;
      EXPECT_NEAR(as_value(r.rgba[size_t(py) * 24 + px], shown[0]), vol.value(i, j, 7), 2000 * 1e-5);
    }
  EXPECT_GT(checked, 100);

  // Slab MIP over 4 slab samples either side vs the max of single slices.
  Closeup slab = c;
  slab.style2d = Style2D::Mip;
  const double step = 0.5;               // units of the smallest spacing (1 mm)
  slab.thickness_mm = 4.0;               // samples at -2, -1.5, ..., +2 mm
  const PassOutput rs = run_pass(cl, {&vol}, shown, {slab}, {{0}}, 24, 20, step);
  std::vector<float> mx(24 * 20, -1e9f);
  for (int s = -4; s <= 4; ++s) {
    Closeup one = c;
    one.center_mm.z += s * 0.5;
    const PassOutput r1 = run_pass(cl, {&vol}, shown, {one}, {{0}}, 24, 20, step);
    for (size_t o = 0; o < mx.size(); ++o) mx[o] = std::max(mx[o], r1.rgba[o].x);
  }
  for (size_t o = 0; o < mx.size(); ++o) EXPECT_NEAR(rs.rgba[o].x, mx[o], 1e-6) << o;
}

// DVR of a uniform block with constant colour c and opacity a per mm: a ray
// that samples n points at spacing dt accumulates 1 - (1 - a)^(n dt); the
// chord of the sphere is 2 sqrt(R^2 - rho^2), so n dt = chord within dt.
TEST(Closeups, DvrOfAUniformBlockMatchesTheClosedForm) {
  ClContext& cl = test_context();
  const UniformBlock block(Modality::Other);
  const Volume& vol = block.vol;
  const ShownVolume s = block.shown;
  const double a = UniformBlock::kOpacity;
  Closeup c;
  c.kind = CloseupKind::Volume3D;
  c.style3d = Style3D::Dvr;
  c.center_mm = glm::dvec3(0.0);
  c.size_mm = 30;  // sphere inside the block
  c.radius_px = 15;
  c.center_px = glm::dvec2(16, 16);
  const double step = 0.25, dt = 0.25;
  const PassOutput r = run_pass(cl, {&vol}, {s}, {c}, {{0}}, 32, 32, step);
  int n = 0;
  for (int py = 0; py < 32; ++py)
    for (int px = 0; px < 32; ++px) {
      const double dx = px + 0.5 - 16, dy = 16 - (py + 0.5);
      const double rho = std::sqrt(dx * dx + dy * dy) * 1.0;  // k = 30 / 30 = 1 mm per px
      if (rho >= 14.0) continue;
      const double chord = 2 * std::sqrt(15.0 * 15.0 - rho * rho);
      const double lo = std::min(0.99, 1 - std::pow(1 - a, chord - dt)), hi = 1 - std::pow(1 - a, chord + dt);
      // Red channel: 0.2 * A + (1 - A) * background.r; solve for A.
      const double A = (r.rgba[size_t(py) * 32 + px].x - kBackground.x) / (0.2 - kBackground.x);
      EXPECT_GE(A, lo - 1e-4) << px << "," << py;
      EXPECT_LE(A, std::min(hi, 0.99 + 0.03) + 1e-4) << px << "," << py;
      ++n;
    }
  EXPECT_GT(n, 400);
}

// The adaptive step (kernels/shared/classify.h) on a sharp-edged volume: a
// CT ball of bone-like 200 in a 4 mm shell of 60, in air, voxels of
// 1.5-1.6 mm, seen by DVR, fusion (with the analytic PET) and PET-modulated
// CT as a frame at step 0.5 casts them (closeup_step: the lattice at twice
// the step, refined where the opacity changes fast, the default bound),
// against the reference at step 0.05 (converged: it differs from step
// 0.0125 by 2e-4 at p99 here). Tolerance: the 99th percentile of the
// colour distance (three channels) 0.006, and at most half the fixed step
// 0.5's (0.010-0.021 here; the default 0.0037-0.0045), at every packet width.
TEST(Closeups, TheAdaptiveStepFollowsAFineReferenceOnASharpEdge) {
  ClContext& cl = test_context();
  Fixture fx;
  const glm::ivec3 nc(36, 32, 30);
  const Volume ct = sample_world<int16_t>("CT", Modality::CT, nc, centred_affine({1.5, 1.5, 1.6}, 8, 4, {0, 0, 0}, nc),
                                          [](glm::dvec3 p) {
                                            const double r = glm::length(p - glm::dvec3(1, -2, 0.5));
                                            return r < 9.0 ? 200.0 : r < 13.0 ? 60.0 : -1000.0;
                                          });
  const int w = 48, h = 48;
  const double step = 0.5, fine = 0.05;
  DeviceVolumes dv(cl, {&ct, &fx.pt});
  for (Style3D style : {Style3D::Dvr, Style3D::Fusion, Style3D::PetModulatedCt}) {
    Closeup3d spec;
    spec.style = style;
    spec.center_mm = glm::dvec3(2, -1, 0);
    spec.size_mm = 32;
    spec.center_px = glm::dvec2(24, 24);
    spec.radius_px = 22;
    spec.rotation = glm::normalize(glm::dvec4(1, 0.3, -0.2, 0.1));
    const Closeup c = closeup_3d(spec);
    const std::vector<int> set = style == Style3D::Dvr ? std::vector<int>{0} : std::vector<int>{0, 1};
    std::vector<const Volume*> vols = {&ct};
    std::vector<const ShownVolume*> shown = {&fx.shown[0]};
    if (set.size() > 1) vols.push_back(&fx.pt), shown.push_back(&fx.shown[1]);
    std::vector<glm::dvec3> ref(size_t(w) * h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        ref[size_t(y) * w + x] = glm::dvec3(reference::closeup_pixel(c, vols, shown, fine, x, y, kBackground));
    for (int packet : kPacketWidths) {
      SCOPED_TRACE(std::string(style3d_name(style)) + " packet " + std::to_string(packet));
      double p99[2];
      for (int adaptive = 0; adaptive < 2; ++adaptive) {
        CuCloseup cu = make_cu_closeup(c, set, dv, fx.shown, adaptive ? closeup_step(c, step) : step);
        if (!adaptive) cu.refine_bound = 0.0f;
        CloseupPass pass(cl, true, packet);
        pass.run({cu}, dv, fx.shown, w, h);
        const auto ids = pass.read_ids();
        const auto rgba = pass.read_rgba();
        std::vector<double> err;
        for (size_t o = 0; o < ids.size(); ++o)
          if (ids[o] == 0) err.push_back(glm::length(ref[o] - glm::dvec3(rgba[o])));
        ASSERT_GT(err.size(), 1000u);
        std::sort(err.begin(), err.end());
        p99[adaptive] = err[size_t(0.99 * double(err.size() - 1))];
      }
      EXPECT_LE(p99[1], 0.006) << "fixed step: " << p99[0];
      EXPECT_LE(p99[1], 0.5 * p99[0]) << "adaptive " << p99[1] << ", fixed " << p99[0];
    }
  }
}

// Two volumes of different grids and orientations holding the same linear
// function of world position (which trilinear interpolation reproduces)
// show the same values in the same 2D closeup: each is sampled through its
// own affine.
TEST(Closeups, VolumesWithDifferentAffinesSampleTheSameWorldPoint) {
  ClContext& cl = test_context();
  auto f = [](glm::dvec3 w) { return 500.0 + 3.0 * w.x - 2.0 * w.y + 1.5 * w.z; };
  const glm::ivec3 na(30, 30, 30), nb(13, 11, 12);
  const Volume va = sample_world<float>("A", Modality::Other, na, centred_affine({1.2, 1.2, 1.2}, 0, 0, {0, 0, 0}, na), f);
  const Volume vb = sample_world<float>("B", Modality::Other, nb, centred_affine({3.5, 3.9, 3.3}, 33, 17, {1, 1, -1}, nb), f);
  std::vector<ShownVolume> shown = gray_over_range({&va, &vb});
  shown[1].window = shown[0].window;
  Closeup c;
  c.kind = CloseupKind::Slice2D;
  c.alignment = Alignment::Oblique;
  c.normal = glm::normalize(glm::dvec3(0.3, -0.5, 0.8));
  c.center_mm = glm::dvec3(1, -1, 0.5);
  c.size_mm = 14;
  c.size_px = glm::dvec2(28, 28);
  c.center_px = glm::dvec2(16, 16);
  const PassOutput ra = run_pass(cl, {&va, &vb}, shown, {c}, {{0}}, 32, 32, 0.5);
  const PassOutput rb = run_pass(cl, {&va, &vb}, shown, {c}, {{1}}, 32, 32, 0.5);
  const CloseupAxes ax = closeup_axes(c);
  int n = 0;
  for (int py = 0; py < 32; ++py)
    for (int px = 0; px < 32; ++px) {
      const size_t o = size_t(py) * 32 + px;
      if (ra.ids[o] != 0) continue;
      const glm::dvec3 p = c.center_mm + ax.right * ((px + 0.5 - 16) * 0.5) + ax.up * ((16 - py - 0.5) * 0.5);
      const double range = shown[0].window.y - shown[0].window.x;
      EXPECT_NEAR(as_value(ra.rgba[o], shown[0]), f(p), 1e-4 * range);
      EXPECT_NEAR(as_value(rb.rgba[o], shown[1]), f(p), 1e-4 * range);
      ++n;
    }
  EXPECT_GT(n, 600);
}

// Brick skipping (transparent bricks in DVR-like styles, bricks that cannot
// hold the iso value, bricks below the running max) changes nothing.
TEST(Closeups, BrickSkippingChangesNothing) {
  ClContext& cl = test_context();
  Fixture fx;
  SplitMix64 rng(77);
  for (int style = 0; style < 6; ++style) {
    std::vector<Closeup> cs;
    std::vector<std::vector<int>> sets;
    for (int i = 0; i < 3; ++i) {
      cs.push_back(random_closeup(rng, true, style, 80));
      sets.push_back({0, 1});
    }
    // On CPUs MIP and DVR take the single-volume packet path; fusion,
    // PET-modulated CT and ghosting keep their two volumes and take the
    // lockstep multi-volume packet path (multi_march), whose brick skipping
    // must hold for both volumes at once.
    if (style == int(Style3D::Mip) || style == int(Style3D::Dvr))
      for (auto& set : sets) set = {0};
    for (int packet : kPacketWidths) {
      const PassOutput a = run_pass(cl, {&fx.ct, &fx.pt}, fx.shown, cs, sets, 80, 80, 0.5, true, packet);
      const PassOutput b = run_pass(cl, {&fx.ct, &fx.pt}, fx.shown, cs, sets, 80, 80, 0.5, false, packet);
      double max_diff = 0;
      for (size_t o = 0; o < a.rgba.size(); ++o)
        max_diff = std::max(max_diff, double(glm::length(a.rgba[o] - b.rgba[o])));
      // Iso refines from the samples either side of a crossing, which may lie
      // across a skipped brick: allow a small change there, none elsewhere.
      EXPECT_LE(max_diff, style == int(Style3D::Iso) ? 0.05 : 0.0)
          << style3d_name(Style3D(style)) << " packet " << packet;
    }
  }
}

// No extrusion: a PET with a short axial field over a long
// CT. Where a 3D closeup's rays lie beyond the PET's box the PET is absent,
// not its edge slice (here a high uptake that would light up PET-modulated
// CT and tint fusion): fusion there is the CT's DVR, PET-modulated CT shows
// nothing. A closeup straddling the PET's edge matches the reference, which
// takes nothing from a volume outside its box either.
TEST(Closeups, AShortPetIsAbsentBeyondItsFieldNotExtruded) {
  ClContext& cl = test_context();
  auto block = [](const char* name, Modality m, glm::ivec3 n, float value) {
    std::vector<float> d(size_t(n.x) * n.y * n.z);
    for (size_t i = 0; i < d.size(); ++i) d[i] = value + float(i % 7);  // a little texture
    glm::dmat4 a(1.0);
    a[3] = glm::dvec4(-0.5 * (n.x - 1), -0.5 * (n.y - 1), -0.5 * (n.z - 1), 1);  // centred, 1 mm voxels
    return make_volume<float>(name, m, n, a, d.data());
  };
  const Volume ct = block("CT", Modality::CT, {24, 24, 64}, 100.0f);  // z in [-32, 32] mm
  const Volume pt = block("PT", Modality::PT, {24, 24, 16}, 6000.0f);  // z in [-8, 8] mm
  ShownVolume sc;
  sc.modality = Modality::CT;
  sc.window = {-160, 240};
  sc.tf = make_tf_table({{-160, 0.9f, 0.8f, 0.7f, 0.0f}, {240, 0.9f, 0.8f, 0.7f, 0.02f}});
  ShownVolume sp;
  sp.modality = Modality::PT;
  sp.window = {0, 8000};
  sp.fused_lut = Lut::Hot;
  sp.tf = make_tf_table({{0, 1.0f, 0.3f, 0.0f, 0.0f}, {8000, 1.0f, 0.3f, 0.0f, 0.2f}});
  const std::vector<ShownVolume> shown = {sc, sp};
  auto closeup_at = [](double z, Style3D style) {
    Closeup c;
    c.kind = CloseupKind::Volume3D;
    c.style3d = style;
    c.center_mm = glm::dvec3(0, 0, z);
    c.size_mm = 18;
    c.radius_px = 14;
    c.center_px = glm::dvec2(16, 16);
    c.rotation = glm::normalize(glm::dvec4(1, 0.3, 0.2, 0));  // oblique rays
    return c;
  };
  for (int packet : kPacketWidths) {
    SCOPED_TRACE("packet " + std::to_string(packet));
    // Beyond the PET's field (sphere z in [11, 29] mm, the PET ends at 8).
    const PassOutput dvr = run_pass(cl, {&ct, &pt}, shown, {closeup_at(20, Style3D::Dvr)}, {{0}}, 32, 32, 0.5, true, packet);
    const PassOutput fus = run_pass(cl, {&ct, &pt}, shown, {closeup_at(20, Style3D::Fusion)}, {{0, 1}}, 32, 32, 0.5, true, packet);
    const PassOutput pct =
        run_pass(cl, {&ct, &pt}, shown, {closeup_at(20, Style3D::PetModulatedCt)}, {{0, 1}}, 32, 32, 0.5, true, packet);
    int inside = 0, lit = 0;
    for (size_t o = 0; o < dvr.rgba.size(); ++o) {
      if (dvr.ids[o] != 0) continue;
      ++inside;
      if (dvr.rgba[o].x > kBackground.x + 0.05) ++lit;  // the CT is visible
      EXPECT_NEAR(glm::length(fus.rgba[o] - dvr.rgba[o]), 0.0, 1e-5) << o;
      EXPECT_NEAR(glm::length(glm::dvec3(pct.rgba[o]) - kBackground), 0.0, 1e-6) << o;
    }
    EXPECT_GT(inside, 500);
    EXPECT_GT(lit, inside / 2);
    // Straddling the PET's edge: every multi-volume style and iso (tinted by
    // the PET) against the reference.
    for (Style3D style : {Style3D::Fusion, Style3D::PetModulatedCt, Style3D::Ghosting, Style3D::Iso}) {
      Closeup c = closeup_at(8, style);
      c.iso_value = 103.0;
      const PassOutput r = run_pass(cl, {&ct, &pt}, shown, {c}, {{0, 1}}, 32, 32, 0.5, true, packet);
      int n = 0, fails = 0;
      double worst = 0;
      for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) {
          const size_t o = size_t(y) * 32 + x;
          if (r.ids[o] != 0) continue;
          const glm::dvec4 ref = reference::closeup_pixel(c, {&ct, &pt}, {&shown[0], &shown[1]}, 0.5, x, y, kBackground);
          const double err = glm::length(glm::dvec3(ref) - glm::dvec3(r.rgba[o]));
          worst = std::max(worst, err);
          fails += err > 1.0 / 255.0;
          ++n;
        }
      EXPECT_GT(n, 500);
      EXPECT_LE(fails, style == Style3D::Iso ? n * 3 / 100 : n / 100) << style3d_name(style) << " max err " << worst;
    }
  }
}
}  // namespace
}  // namespace closeup
