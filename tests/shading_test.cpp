// Shaded volume rendering and ghosting of the 3D closeups (kernels/shared/
// shading.h, docs/design-notes.md "Shading and ghosting") on PoCL, at every
// packet width: against the double-precision reference (its own gradients
// and lighting, tests/reference/closeup_reference.cpp) and against closed
// forms on analytic volumes.
#include <gtest/gtest.h>

#include <cmath>

#include "host/core/error.h"
#include "host/gpu/closeup_pass.h"
#include "host/gpu/device_volumes.h"
#include "host/phantom/random.h"
#include "host/phantom/test_volumes.h"
#include "host/scene/session.h"
#include "host/scene/transfer_function.h"
#include "tests/reference/closeup_reference.h"
#include "tests/test_device.h"
#include "tests/test_scenes.h"

namespace closeup {
namespace {

const glm::dvec3 kBackground(CU_CLOSEUP_BACKGROUND_R, CU_CLOSEUP_BACKGROUND_G, CU_CLOSEUP_BACKGROUND_B);

struct PassOutput {
  std::vector<int> ids;
  std::vector<glm::vec4> rgba;
};

PassOutput run_pass(ClContext& cl, const std::vector<const Volume*>& vols, const std::vector<ShownVolume>& shown,
                    const std::vector<Closeup>& cs, const std::vector<std::vector<int>>& sets, int w, int h,
                    double step, int packet) {
  DeviceVolumes dv(cl, vols);
  std::vector<CuCloseup> cus;
  for (size_t i = 0; i < cs.size(); ++i) cus.push_back(make_cu_closeup(cs[i], sets[i], dv, shown, step));
  for (CuCloseup& c : cus) c.refine_bound = 0.0f;  // the fixed step, the reference's lattice
  CloseupPass pass(cl, true, packet);
  pass.run(cus, dv, shown, w, h);
  return {pass.read_ids(), pass.read_rgba()};
}

// Pixels of closeup 0 whose colour differs from the reference by more than
// 1/255 (colour distance), of all its pixels.
struct Diff {
  int pixels = 0, fails = 0;
  double max_err = 0;
};
Diff against_reference(const PassOutput& r, const Closeup& c, const std::vector<const Volume*>& vols,
                       const std::vector<const ShownVolume*>& shown, double step, int w, int h) {
  Diff d;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t o = size_t(y) * w + x;
      if (r.ids[o] != 0) continue;
      const glm::dvec4 ref = reference::closeup_pixel(c, vols, shown, step, x, y, kBackground);
      const double err = glm::length(glm::dvec3(ref) - glm::dvec3(r.rgba[o]));
      EXPECT_TRUE(std::isfinite(r.rgba[o].x) && std::isfinite(r.rgba[o].y) && std::isfinite(r.rgba[o].z));
      ++d.pixels;
      d.max_err = std::max(d.max_err, err);
      d.fails += err > 1.0 / 255.0;
    }
  return d;
}

// The analytic patient of host/phantom/test_volumes.h on a CT-like and a
// PET-like grid, turned and offset against each other (as closeups_test).
struct Patient {
  Volume ct, pt;
  ShownVolume sc, sp;
  Patient() {
    const glm::ivec3 nc(36, 32, 30), np(14, 12, 12);
    ct = sample_world<int16_t>("CT", Modality::CT, nc, centred_affine({1.5, 1.5, 1.6}, 8, 4, {0, 0, 0}, nc),
                               analytic_ct_at);
    pt = sample_world<float>("PT", Modality::PT, np, centred_affine({4.0, 4.2, 4.0}, -12, 0, {1, -1, 0}, np),
                             analytic_pet_at);
    sc.modality = Modality::CT;
    sc.window = {-160, 240};
    sc.tf = make_tf_table(default_tf(Modality::CT, sc.window));
    sp.modality = Modality::PT;
    sp.window = {0, 8000};
    sp.lut = Lut::InvertedGray;
    sp.fused_lut = Lut::Hot;
    sp.tf = make_tf_table(default_tf(Modality::PT, sp.window));
  }
};

// Every shaded style against the reference, with shading settings the
// defaults do not reach: PET shaded too, a strong highlight, gradient-
// magnitude modulation, a sharp ghosting falloff. Tolerance: colour distance
// 1/255 on all but 1% of the pixels (a gradient is a difference of samples,
// so float rounding moves a normal more than a value).
TEST(Shading, ShadedStylesMatchTheReference) {
  ClContext& cl = test_context();
  Patient p;
  ShadingParams strong;
  strong.on = true;
  strong.ambient = 0.2;
  strong.diffuse = 0.6;
  strong.specular = 0.5;
  strong.shininess = 10;
  ShadingParams modulated = strong;
  modulated.gradient_scale = 40;  // HU per mm
  SplitMix64 rng(5);
  for (int variant = 0; variant < 3; ++variant) {
    std::vector<ShownVolume> shown = {p.sc, p.sp};
    if (variant >= 1) shown[0].shading = variant == 1 ? strong : modulated;
    if (variant == 2) shown[1].shading = strong;
    for (Style3D style : {Style3D::Dvr, Style3D::Fusion, Style3D::PetModulatedCt, Style3D::Ghosting}) {
      // Drawn one at a time, so the order of the draws is defined.
      glm::dvec3 centre;
      centre.x = rng.uniform(-4, 4);
      centre.y = rng.uniform(-4, 4);
      centre.z = rng.uniform(-3, 3);
      const double size_mm = 30 + 10 * rng.uniform();
      glm::dvec4 turn(1, 0, 0, 0);
      for (int a = 1; a < 4; ++a) turn[a] = rng.uniform(-1, 1);
      Closeup c = closeup_3d({.style = style,
                              .center_mm = centre,
                              .size_mm = size_mm,
                              .center_px = glm::dvec2(24, 24),
                              .radius_px = 20,
                              .rotation = glm::normalize(turn)});
      if (variant == 2) c.ghosting.falloff_mm = 8.0;
      if (variant == 1) c.ghosting.kappa = 0.7;
      const std::vector<int> set = style == Style3D::Dvr ? std::vector<int>{0} : std::vector<int>{0, 1};
      std::vector<const Volume*> vols = {&p.ct};
      std::vector<const ShownVolume*> sh = {&shown[0]};
      if (set.size() > 1) vols.push_back(&p.pt), sh.push_back(&shown[1]);
      for (int packet : kPacketWidths) {
        SCOPED_TRACE(std::string(style3d_name(style)) + " variant " + std::to_string(variant) + " packet " +
                     std::to_string(packet));
        const PassOutput r = run_pass(cl, {&p.ct, &p.pt}, shown, {c}, {set}, 48, 48, 0.5, packet);
        const Diff d = against_reference(r, c, vols, sh, 0.5, 48, 48);
        EXPECT_GT(d.pixels, 1000);
        EXPECT_LE(d.fails, d.pixels / 100) << "max err " << d.max_err;
      }
    }
  }
}

// Shading off gives back the unshaded images: the reference with shading
// off is the reference before shading existed (its lighting then does
// nothing), so every unshaded style still matches it; and an unshaded image
// differs from the shaded one (shading is not a no-op on this data).
TEST(Shading, ShadingOffReproducesTheUnshadedImage) {
  ClContext& cl = test_context();
  Patient p;
  std::vector<ShownVolume> off = {p.sc, p.sp}, on = {p.sc, p.sp};
  ShadingParams none;  // on = false
  off[0].shading = none;
  off[1].shading = none;
  for (Style3D style : {Style3D::Dvr, Style3D::Fusion, Style3D::PetModulatedCt}) {
    const Closeup c = closeup_3d({.style = style,
                                  .center_mm = glm::dvec3(1, 0, -1),
                                  .size_mm = 36,
                                  .center_px = glm::dvec2(24, 24),
                                  .radius_px = 20,
                                  .rotation = glm::normalize(glm::dvec4(1, 0.3, -0.2, 0.1))});
    const std::vector<int> set = style == Style3D::Dvr ? std::vector<int>{0} : std::vector<int>{0, 1};
    std::vector<const Volume*> vols = {&p.ct};
    std::vector<const ShownVolume*> sh = {&off[0]};
    if (set.size() > 1) vols.push_back(&p.pt), sh.push_back(&off[1]);
    for (int packet : kPacketWidths) {
      SCOPED_TRACE(std::string(style3d_name(style)) + " packet " + std::to_string(packet));
      const PassOutput r = run_pass(cl, {&p.ct, &p.pt}, off, {c}, {set}, 48, 48, 0.5, packet);
      const Diff d = against_reference(r, c, vols, sh, 0.5, 48, 48);
      EXPECT_GT(d.pixels, 1000);
      EXPECT_LE(d.fails, d.pixels / 100) << "max err " << d.max_err;
      const PassOutput s = run_pass(cl, {&p.ct, &p.pt}, on, {c}, {set}, 48, 48, 0.5, packet);
      double most = 0;
      for (size_t o = 0; o < r.rgba.size(); ++o) most = std::max(most, double(glm::length(r.rgba[o] - s.rgba[o])));
      EXPECT_GT(most, 0.05);
    }
  }
}

// A linear ramp (constant world gradient, exact under trilinear
// interpolation and central differences) through a turned, anisotropic
// grid, with a TF of constant colour c: every sample has the same normal n,
// so the shaded colour is c (ambient + diffuse |n.v|) + specular |n.v|^s,
// the same for every sample, and the opacity is the unshaded one. Solved
// from the unshaded image for the accumulated opacity A of each pixel, the
// shaded pixel must be C A + (1 - A) background.
TEST(Shading, ALinearRampIsLitByTheBlinnPhongFactorOfItsGradient) {
  ClContext& cl = test_context();
  const glm::dvec3 gdir = glm::normalize(glm::dvec3(0.5, -0.3, 0.8));
  auto ramp = [&](glm::dvec3 w) { return 500.0 + 30.0 * glm::dot(gdir, w); };  // well past the no-normal band (10 per mm)
  const glm::ivec3 n(40, 34, 26);
  const Volume vol = sample_world<float>("ramp", Modality::CT, n, centred_affine({1.0, 1.3, 1.8}, 25, 15, {0, 0, 0}, n), ramp);
  const glm::dvec3 c(0.9, 0.6, 0.3);
  ShownVolume s;
  s.modality = Modality::CT;
  s.window = {0, 1000};
  s.tf = make_tf_table({{0, float(c.x), float(c.y), float(c.z), 0.04f}, {1000, float(c.x), float(c.y), float(c.z), 0.04f}});
  ShadingParams sp;
  sp.on = true;
  sp.ambient = 0.15;
  sp.diffuse = 0.7;
  sp.specular = 0.3;
  sp.shininess = 5;
  ShownVolume shaded = s, plain = s;
  shaded.shading = sp;
  plain.shading = ShadingParams{};  // off
  const glm::dvec4 q = glm::normalize(glm::dvec4(1, 0.2, 0.4, -0.1));
  const Closeup cu = closeup_3d({.style = Style3D::Dvr,
                                 .center_mm = glm::dvec3(0.5, -0.5, 0.3),
                                 .size_mm = 18,
                                 .center_px = glm::dvec2(16, 16),
                                 .radius_px = 14,
                                 .rotation = q});
  // The camera's forward: the quaternion's -Z column (docs/design.md "3D closeup").
  const double w = q.x, x = q.y, y = q.z, z = q.w;
  const glm::dvec3 forward = -glm::dvec3(2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y));
  const double ndv = std::fabs(glm::dot(gdir, forward));
  const glm::dvec3 C = glm::clamp(c * (sp.ambient + sp.diffuse * ndv) + glm::dvec3(sp.specular * std::pow(ndv, sp.shininess)), 0.0, 1.0);
  for (int packet : kPacketWidths) {
    SCOPED_TRACE("packet " + std::to_string(packet));
    const PassOutput a = run_pass(cl, {&vol}, {shaded}, {cu}, {{0}}, 32, 32, 0.5, packet);
    const PassOutput b = run_pass(cl, {&vol}, {plain}, {cu}, {{0}}, 32, 32, 0.5, packet);
    int checked = 0;
    for (size_t o = 0; o < a.rgba.size(); ++o) {
      if (a.ids[o] != 0) continue;
      const double A = (b.rgba[o].x - kBackground.x) / (c.x - kBackground.x);
      if (A < 0.05) continue;  // rim pixels: too little opacity to tell
      for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(a.rgba[o][ch], C[ch] * A + (1 - A) * kBackground[ch], 2e-4) << o;
      ++checked;
    }
    EXPECT_GT(checked, 400);
  }
}

// A smooth opaque ball, lit with diffuse light only (ambient 0, diffuse 1,
// no highlight), shows the cosine of its normal: about 1 at the centre and
// sqrt(1 - (rho / R)^2) at distance rho from it; unshaded it shows its TF
// colour everywhere.
TEST(Shading, ABallIsBrightAtItsCentreAndDarkTowardsItsSilhouette) {
  ClContext& cl = test_context();
  const double R = 9.0;
  auto ball = [&](glm::dvec3 w) { return 1000.0 / (1.0 + std::exp((glm::length(w) - R) / 0.8)); };
  const glm::ivec3 n(32, 32, 32);
  const Volume vol = sample_world<float>("ball", Modality::CT, n, centred_affine({1, 1, 1}, 10, 5, {0, 0, 0}, n), ball);
  ShownVolume s;
  s.modality = Modality::CT;
  s.window = {0, 1000};
  // Opaque from the surface value 500 on: the first sample past it decides.
  s.tf = make_tf_table({{0, 1, 1, 1, 0}, {480, 1, 1, 1, 0}, {520, 1, 1, 1, 1}, {1000, 1, 1, 1, 1}});
  ShadingParams diffuse;
  diffuse.on = true;
  diffuse.ambient = 0;
  diffuse.diffuse = 1;
  diffuse.specular = 0;
  s.shading = diffuse;
  const Closeup c = closeup_3d({.style = Style3D::Dvr,
                                .center_mm = glm::dvec3(0.0),
                                .size_mm = 28,
                                .center_px = glm::dvec2(16, 16),
                                .radius_px = 14});  // 1 mm per px
  for (int packet : kPacketWidths) {
    SCOPED_TRACE("packet " + std::to_string(packet));
    const PassOutput r = run_pass(cl, {&vol}, {s}, {c}, {{0}}, 32, 32, 0.25, packet);
    int centre = 0, ring = 0;
    for (int py = 0; py < 32; ++py)
      for (int px = 0; px < 32; ++px) {
        const double rho = std::hypot(px + 0.5 - 16, 16 - (py + 0.5));
        const glm::vec4 v = r.rgba[size_t(py) * 32 + px];
        if (rho < 1.5) {
          EXPECT_NEAR(v.x, 1.0, 0.02) << px << "," << py;
          ++centre;
        } else if (std::fabs(rho - 0.8 * R) < 0.5) {
          // The surface point the ray meets lies within about a step of R.
          const double lo = std::sqrt(1 - std::pow(rho / (R - 0.7), 2)), hi = std::sqrt(1 - std::pow(rho / (R + 0.7), 2));
          EXPECT_GE(v.x, lo - 0.03) << px << "," << py;
          EXPECT_LE(v.x, hi + 0.03) << px << "," << py;
          ++ring;
        }
      }
    EXPECT_GE(centre, 4);
    EXPECT_GT(ring, 20);
  }
}

// Where the gradient vanishes (a uniform block) there is no normal: the
// sample is lit as if it faced the viewer, ambient + diffuse and no
// highlight, and nothing is NaN. The DVR of the block is then the closed
// form of closeups_test's uniform block with its colour scaled by
// ambient + diffuse.
TEST(Shading, AUniformBlockIsLitAsFacingWithoutNaN) {
  ClContext& cl = test_context();
  const UniformBlock block(Modality::CT);
  const Volume& vol = block.vol;
  ShownVolume s = block.shown;
  const double a = UniformBlock::kOpacity;
  ShadingParams sp;
  sp.on = true;
  sp.ambient = 0.25;
  sp.diffuse = 0.5;
  sp.specular = 0.8;  // must not show: there is no normal
  sp.gradient_scale = 0;
  s.shading = sp;
  const Closeup c = closeup_3d({.style = Style3D::Dvr,
                                .center_mm = glm::dvec3(0.0),
                                .size_mm = 30,
                                .center_px = glm::dvec2(16, 16),
                                .radius_px = 15,
                                .rotation = glm::normalize(glm::dvec4(1, 0.4, 0.1, -0.3))});
  for (int packet : kPacketWidths) {
    SCOPED_TRACE("packet " + std::to_string(packet));
    const PassOutput r = run_pass(cl, {&vol}, {s}, {c}, {{0}}, 32, 32, 0.25, packet);
    int n = 0;
    for (int py = 0; py < 32; ++py)
      for (int px = 0; px < 32; ++px) {
        const size_t o = size_t(py) * 32 + px;
        if (r.ids[o] != 0) continue;
        const glm::vec4 v = r.rgba[o];
        ASSERT_TRUE(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z)) << px << "," << py;
        // A from the blue channel (colour 1.0 * 0.75); red must then agree.
        const double A = (v.z - kBackground.z) / (0.75 - kBackground.z);
        EXPECT_NEAR(v.x, 0.2 * 0.75 * A + (1 - A) * kBackground.x, 1e-4) << px << "," << py;
        const double rho = std::hypot(px + 0.5 - 16, 16 - (py + 0.5));
        if (rho < 13) {
          const double chord = 2 * std::sqrt(15.0 * 15.0 - rho * rho);
          EXPECT_GE(A, std::min(0.99, 1 - std::pow(1 - a, chord - 0.25)) - 1e-3);
          EXPECT_LE(A, 1 - std::pow(1 - a, chord + 0.25) + 1e-3);
          ++n;
        }
      }
    EXPECT_GT(n, 400);
  }
}

// The ghosting scene: a ball of PET uptake (radius 5 mm, on a 2 mm grid)
// inside a shell of bone (radii 8 to 13 mm, on a 1 mm grid) in air, both
// smooth (edges of about 1.2 mm). Shown unshaded, so that a colour tells
// the opacity (shaded ghosting is checked against the reference above).
struct ShellScene {
  Volume ct, pt;
  std::vector<ShownVolume> shown;
  ShellScene() {
    auto smooth_step = [](double x) { return 1.0 / (1.0 + std::exp(-x / 1.2)); };
    auto shell = [&](glm::dvec3 w) {
      const double r = glm::length(w);
      return -1000.0 + 3000.0 * smooth_step(r - 8.0) * smooth_step(13.0 - r);
    };
    auto uptake = [&](glm::dvec3 w) { return 8000.0 * smooth_step(5.0 - glm::length(w)); };
    const glm::ivec3 nc(34, 34, 34), np(20, 20, 20);
    ct = sample_world<int16_t>("CT", Modality::CT, nc, centred_affine({1, 1, 1}, 7, 3, {0, 0, 0}, nc), shell);
    pt = sample_world<float>("PT", Modality::PT, np, centred_affine({2, 2, 2}, -5, 0, {0, 0, 0}, np), uptake);
    ShownVolume sc;
    sc.modality = Modality::CT;
    sc.window = {-160, 240};
    sc.tf = make_tf_table(default_tf(Modality::CT, sc.window));
    sc.shading = ShadingParams{};  // off
    ShownVolume sp;
    sp.modality = Modality::PT;
    sp.window = {0, 8000};
    sp.fused_lut = Lut::Hot;
    sp.tf = make_tf_table(default_tf(Modality::PT, sp.window));
    shown = {sc, sp};
  }
};

// In the paper's sense: the centre pixel shows the PET ball through the
// shell's front (its colour that of the PET ball alone, within 0.1, where
// fusion shows the bone), the rim of the shell stays (opaque, as fusion
// shows it). And against the reference.
TEST(Ghosting, TheFocusShowsThroughTheShellWhoseRimStays) {
  ClContext& cl = test_context();
  const ShellScene sc;
  const glm::dvec4 q = glm::normalize(glm::dvec4(1, 0.2, -0.1, 0.15));
  const Closeup ghost = closeup_3d({.style = Style3D::Ghosting,
                                    .center_mm = glm::dvec3(0.0),
                                    .size_mm = 30,
                                    .center_px = glm::dvec2(16, 16),
                                    .radius_px = 15,
                                    .rotation = q});  // 1 mm per px
  Closeup fusion = ghost;
  fusion.style3d = Style3D::Fusion;
  for (int packet : kPacketWidths) {
    SCOPED_TRACE("packet " + std::to_string(packet));
    const PassOutput g = run_pass(cl, {&sc.ct, &sc.pt}, sc.shown, {ghost}, {{0, 1}}, 32, 32, 0.5, packet);
    const PassOutput f = run_pass(cl, {&sc.ct, &sc.pt}, sc.shown, {fusion}, {{0, 1}}, 32, 32, 0.5, packet);
    const PassOutput pet = run_pass(cl, {&sc.ct, &sc.pt}, sc.shown, {ghost}, {{1}}, 32, 32, 0.5, packet);
    int centre = 0, rim = 0;
    for (int py = 0; py < 32; ++py)
      for (int px = 0; px < 32; ++px) {
        const size_t o = size_t(py) * 32 + px;
        const double rho = std::hypot(px + 0.5 - 16, 16 - (py + 0.5));
        if (rho < 2.0) {
          EXPECT_LT(glm::length(g.rgba[o] - pet.rgba[o]), 0.1) << px << "," << py;
          EXPECT_GT(glm::length(f.rgba[o] - pet.rgba[o]), 0.3) << px << "," << py;
          ++centre;
        } else if (rho > 11.0 && rho < 11.5) {
          // Past the PET ball, through the shell's rim: as opaque as unghosted.
          const double opacity_f = glm::length(glm::dvec3(f.rgba[o]) - kBackground);
          const double opacity_g = glm::length(glm::dvec3(g.rgba[o]) - kBackground);
          EXPECT_GT(opacity_g, 0.85 * opacity_f) << px << "," << py;
          EXPECT_GT(opacity_g, 0.5) << px << "," << py;
          ++rim;
        }
      }
    EXPECT_GE(centre, 8);
    EXPECT_GT(rim, 12);
    const Diff d = against_reference(g, ghost, {&sc.ct, &sc.pt}, {&sc.shown[0], &sc.shown[1]}, 0.5, 32, 32);
    EXPECT_LE(d.fails, d.pixels / 100) << "max err " << d.max_err;
  }
}

// Step invariance: the ghosting factor scales the extinction per mm before
// the step correction, so steps of 0.25 and 1 voxel give the same image up
// to the quadrature of the volume along the ray. That quadrature error is
// measured on the focus alone (the PET ball's plain DVR, whose opacity
// correction is exact, so what differs is quadrature only). Tolerance:
// colour distance at most 0.04 on every pixel and 0.005 on average, and
// ghosting adds at most 0.01 to the focus's largest and 0.003 to its mean
// distance (measured: 0.026 and 0.0034 against 0.035 and 0.0016).
// (Scaling the step-corrected opacity, as ghosting did before, gives
// 0.3 (1 - (1 - a)^dt) per step: for bone of 0.53 per mm that is 17% per mm
// at a step of 1 mm and 21% per mm at 0.25 mm, so the bone's rim would
// differ by far more than this.)
TEST(Ghosting, TheImageDoesNotDependOnTheStep) {
  ClContext& cl = test_context();
  const ShellScene sc;
  const glm::dvec4 q = glm::normalize(glm::dvec4(1, -0.3, 0.25, 0.1));
  const Closeup ghost = closeup_3d({.style = Style3D::Ghosting,
                                    .center_mm = glm::dvec3(0.5, 0, -0.5),
                                    .size_mm = 30,
                                    .center_px = glm::dvec2(16, 16),
                                    .radius_px = 15,
                                    .rotation = q});
  struct StepDiff {
    double worst = 0, mean = 0;
  };
  auto step_diff = [&](const std::vector<int>& set, int packet) {
    const PassOutput fine = run_pass(cl, {&sc.ct, &sc.pt}, sc.shown, {ghost}, {set}, 32, 32, 0.25, packet);
    const PassOutput coarse = run_pass(cl, {&sc.ct, &sc.pt}, sc.shown, {ghost}, {set}, 32, 32, 1.0, packet);
    StepDiff d;
    int n = 0;
    for (size_t o = 0; o < fine.rgba.size(); ++o) {
      if (fine.ids[o] != 0) continue;
      const double e = glm::length(fine.rgba[o] - coarse.rgba[o]);
      d.worst = std::max(d.worst, e);
      d.mean += e;
      ++n;
    }
    EXPECT_GT(n, 600);
    d.mean /= std::max(n, 1);
    return d;
  };
  for (int packet : kPacketWidths) {
    SCOPED_TRACE("packet " + std::to_string(packet));
    const StepDiff focus = step_diff({1}, packet), ghosted = step_diff({0, 1}, packet);
    EXPECT_LE(ghosted.worst, 0.04);
    EXPECT_LE(ghosted.mean, 0.005);
    EXPECT_LE(ghosted.worst, focus.worst + 0.01);
    EXPECT_LE(ghosted.mean, focus.mean + 0.003);
  }
}

// The session format: "shading" per volume and per closeup display,
// "ghosting" per 3D closeup, each key optional; written back only when
// given; a session without them (every session before them) loads with
// the defaults. A bad value is one clear error.
TEST(Shading, SessionKeysRoundTripAndOldSessionsLoad) {
  const std::string text = R"({"closeup_session": 1,
      "volumes": [{"name": "CT", "path": "ct.nii", "modality": "CT", "shading": {"specular": 0.5, "shininess": 8}},
                  {"name": "PT", "path": "pt.nii", "modality": "PT"}],
      "overview": {"reference": "PT"},
      "closeups": [{"kind": "3d", "volumes": ["CT", "PT"], "style": "ghosting", "center_mm": [0, 0, 0],
                    "ghosting": {"kappa": 3, "falloff_mm": 25},
                    "display": {"CT": {"shading": {"on": false}}, "PT": {"shading": {"on": true, "ambient": 0.5}}}}]})";
  const Scene s = parse_session(text, "/tmp", "session.json", false);
  ASSERT_EQ(s.volumes.size(), 2u);
  EXPECT_EQ(s.volumes[0].shading.specular, 0.5);
  EXPECT_FALSE(s.volumes[0].shading.on);
  EXPECT_TRUE(s.volumes[1].shading.empty());
  const ShadingParams ct = resolve_shading(shading_defaults(Modality::CT), s.volumes[0].shading);
  EXPECT_TRUE(ct.on);
  EXPECT_EQ(ct.shininess, 8.0);
  EXPECT_EQ(ct.ambient, ShadingParams{}.ambient);
  EXPECT_FALSE(shading_defaults(Modality::PT).on);
  EXPECT_TRUE(shading_defaults(Modality::MR).on);
  ASSERT_EQ(s.closeups.size(), 1u);
  const Closeup& c = s.closeups[0];
  EXPECT_EQ(c.ghosting.kappa, 3.0);
  EXPECT_EQ(c.ghosting.falloff_mm, 25.0);
  EXPECT_EQ(c.display.at("CT").shading.on, false);
  EXPECT_EQ(c.display.at("PT").shading.ambient, 0.5);
  const Scene back = parse_session(session_to_json(s, "/tmp"), "/tmp", "session.json", false);
  EXPECT_EQ(back.volumes[0].shading.shininess, 8.0);
  EXPECT_TRUE(back.volumes[1].shading.empty());
  EXPECT_EQ(back.closeups[0].ghosting.kappa, 3.0);
  EXPECT_EQ(back.closeups[0].ghosting.falloff_mm, 25.0);
  EXPECT_EQ(back.closeups[0].display.at("PT").shading.on, true);

  const Scene old = parse_session(R"({"closeup_session": 1, "volumes": [{"name": "CT", "path": "ct.nii",
      "modality": "CT"}], "overview": {"reference": "CT"}, "closeups": [{"kind": "3d", "volumes": ["CT"],
      "style": "dvr", "center_mm": [0, 0, 0]}]})", "/tmp", "session.json", false);
  EXPECT_TRUE(old.volumes[0].shading.empty());
  EXPECT_FALSE(old.closeups[0].ghosting.kappa);
  const std::string out = session_to_json(old, "/tmp");
  EXPECT_EQ(out.find("shading"), std::string::npos) << out;
  EXPECT_EQ(out.find("ghosting"), std::string::npos) << out;

  auto error_of = [](const std::string& t) {
    try {
      parse_session(t, "/tmp", "session.json", false);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error_of(R"({"closeup_session": 1, "volumes": [{"name": "CT", "path": "ct.nii", "modality": "CT",
      "shading": {"diffuse": -1}}]})").find("volumes[0].shading.diffuse must be >= 0"), std::string::npos);
  EXPECT_NE(error_of(R"({"closeup_session": 1, "volumes": [{"name": "CT", "path": "ct.nii", "modality": "CT"}],
      "closeups": [{"kind": "2d", "volumes": ["CT"], "center_mm": [0, 0, 0], "ghosting": {"kappa": 1}}]})")
                .find("applies to 3D closeups only"), std::string::npos);
}

}  // namespace
}  // namespace closeup
