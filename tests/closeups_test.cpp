// The closeup pass on PoCL: every style against the double-precision
// reference, and known answers.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "host/camera.h"
#include "host/closeup_geometry.h"
#include "host/closeup_pass.h"
#include "host/device_volumes.h"
#include "host/overview_pass.h"
#include "host/transfer_function.h"
#include "tests/reference/closeup_reference.h"
#include "tests/test_device.h"

namespace closeup {
namespace {

const glm::dvec3 kBackground(0.06, 0.06, 0.07);  // CloseupPass's closeup background

glm::dmat4 grid_affine(glm::dvec3 spacing, double yaw_deg, double pitch_deg, glm::dvec3 center, glm::ivec3 n) {
  const double a = glm::radians(yaw_deg), b = glm::radians(pitch_deg);
  const glm::dmat3 rz(glm::dvec3(std::cos(a), std::sin(a), 0), glm::dvec3(-std::sin(a), std::cos(a), 0), glm::dvec3(0, 0, 1));
  const glm::dmat3 rx(glm::dvec3(1, 0, 0), glm::dvec3(0, std::cos(b), std::sin(b)), glm::dvec3(0, -std::sin(b), std::cos(b)));
  const glm::dmat3 r = rz * rx;
  glm::dmat4 m(1.0);
  for (int c = 0; c < 3; ++c) m[c] = glm::dvec4(r[c] * spacing[c], 0.0);
  const glm::dvec3 half = glm::dvec3(n - 1) * 0.5;
  m[3] = glm::dvec4(center - r * (half * spacing), 1.0);
  return m;
}

// An analytic "patient" in world mm: a body ellipsoid, a dense shell and a
// hot lesion, sampled on each volume's own grid.
double ct_at(glm::dvec3 w) {
  const double body = glm::length(w / glm::dvec3(25, 20, 22));
  const double bone = std::fabs(glm::length(w - glm::dvec3(5, 0, 0)) - 9.0);
  double hu = body < 1 ? 40.0 : -1000.0;
  if (bone < 2.0) hu = 900.0;
  return hu + 30.0 * std::sin(w.x * 0.3) * std::cos(w.y * 0.2);
}
double pet_at(glm::dvec3 w) {
  const double lesion = glm::length(w - glm::dvec3(-6, 3, 2));
  return 1000.0 + 9000.0 * std::exp(-lesion * lesion / (2 * 16.0)) + 300.0 * std::sin(w.z * 0.25);
}

template <class T, class F>
Volume sample_grid(const char* name, Modality m, glm::ivec3 n, const glm::dmat4& a, F f) {
  std::vector<T> data(size_t(n.x) * n.y * n.z);
  for (int k = 0; k < n.z; ++k)
    for (int j = 0; j < n.y; ++j)
      for (int i = 0; i < n.x; ++i)
        data[(size_t(k) * n.y + j) * n.x + i] = T(f(glm::dvec3(a * glm::dvec4(i, j, k, 1))));
  return make_volume<T>(name, m, n, a, data.data());
}

struct Fixture {
  Volume ct, pt;
  std::vector<ShownVolume> shown;
  Fixture() {
    const glm::ivec3 nc(36, 32, 30), np(14, 12, 12);
    ct = sample_grid<int16_t>("CT", Modality::CT, nc, grid_affine({1.5, 1.5, 1.6}, 8, 4, {0, 0, 0}, nc), ct_at);
    pt = sample_grid<float>("PT", Modality::PT, np, grid_affine({4.0, 4.2, 4.0}, -12, 0, {1, -1, 0}, np), pet_at);
    ShownVolume sc;
    sc.modality = Modality::CT;
    sc.window = {-160, 240};
    sc.lut = sc.fused_lut = Lut::Gray;
    sc.tf = make_tf_table(default_tf(Modality::CT, sc.window));
    ShownVolume sp;
    sp.modality = Modality::PT;
    sp.window = {0, 8000};
    sp.lut = Lut::InvertedGray;
    sp.fused_lut = Lut::Hot;
    sp.tf = make_tf_table(default_tf(Modality::PT, sp.window));
    shown = {sc, sp};
  }
};

Closeup random_closeup(std::mt19937& rng, bool is3d, int style, int width) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Closeup c;
  c.kind = is3d ? CloseupKind::Volume3D : CloseupKind::Slice2D;
  c.center_mm = glm::dvec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5) * 16.0;
  c.size_mm = 25 + 30 * u(rng);
  c.center_px = glm::dvec2(width * (0.3 + 0.4 * u(rng)), width * (0.3 + 0.4 * u(rng)));
  if (is3d) {
    c.style3d = Style3D(style);
    c.radius_px = 8 + 10 * u(rng);
    c.rotation = glm::dvec4(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
    c.iso_value = 300.0;
  } else {
    c.style2d = Style2D(style);
    c.size_px = glm::dvec2(14 + 14 * u(rng), 12 + 14 * u(rng));
    c.alignment = Alignment(int(u(rng) * 4) % 4);
    c.normal = glm::normalize(glm::dvec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5));
    c.thickness_mm = style == int(Style2D::Slice) ? 0.0 : 6 * u(rng);
  }
  return c;
}

struct Diff {
  int pixels = 0, fails = 0;
  double max_err = 0;
};

Diff compare_closeups(ClContext& cl, const Fixture& fx, const std::vector<Closeup>& cs,
                      const std::vector<std::vector<int>>& vol_sets, int w, int h, double step, double tol,
                      bool skip = true) {
  DeviceVolumes dv(cl, {&fx.ct, &fx.pt});
  std::vector<CuCloseup> cus;
  for (size_t i = 0; i < cs.size(); ++i) cus.push_back(make_cu_closeup(cs[i], vol_sets[i], dv, fx.shown, step));
  CloseupPass pass(cl, skip);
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
  std::mt19937 rng(2024);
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
        const Diff d = compare_closeups(cl, fx, cs, sets, w, h, 0.5, 1.0 / 255.0);
        SCOPED_TRACE(std::string(is3d ? "3d " : "2d ") + (is3d ? style3d_name(Style3D(style)) : style2d_name(Style2D(style))) +
                     " volumes " + std::to_string(vols));
        EXPECT_GT(d.pixels, 300);
        EXPECT_LE(d.fails, d.pixels * (iso ? 3 : 1) / 100) << "max err " << d.max_err;
      }
    }
  }
}

}  // namespace
}  // namespace closeup
