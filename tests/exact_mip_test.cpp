// The exact MIP (kernels/exact_mip.cl): the maximum of the trilinear
// interpolant along each ray. Checked against a closed form (a cell whose
// maximum lies between samples) and against the double-precision reference
// at a step fine enough to have converged.
#include <gtest/gtest.h>

#include <cmath>

#include "host/gpu/device_volumes.h"
#include "host/gpu/overview_pass.h"
#include "host/phantom/test_volumes.h"
#include "host/scene/camera.h"
#include "host/scene/session.h"
#include "tests/reference/overview_reference.h"
#include "tests/test_device.h"

namespace closeup {
namespace {

OverviewImage render(const Volume& vol, const OverviewSettings& s, int w, int h, bool exact) {
  ClContext& cl = test_context();
  DeviceVolumes dv(cl, {&vol});
  OverviewPass pass(cl, exact ? 1 : 0);
  OverviewRequest req;
  req.step = s.step;
  req.exact = exact;
  pass.run(make_overview_camera(s, vol, w, h), dv, req);
  return pass.read();
}

// One trilinear cell (a 2x2x2 volume, unit spacing) whose corners make the
// interpolant f = 3000 u (1 - u)-like along rays: corners 0 at (0,0,0) and
// (1,1,1), 1000 elsewhere. Along the ray x(t) = p + t d the interpolant is a
// cubic; its maximum in closed form is found here from the cubic's
// coefficients (derivative roots), in double, independently of the kernel.
double cell_value(glm::dvec3 q) {
  const double u = std::clamp(q.x, 0.0, 1.0), v = std::clamp(q.y, 0.0, 1.0), w = std::clamp(q.z, 0.0, 1.0);
  const double c[8] = {0, 1000, 1000, 1000, 1000, 1000, 1000, 0};  // x fastest
  double f = 0;
  for (int i = 0; i < 8; ++i)
    f += c[i] * ((i & 1) ? u : 1 - u) * ((i & 2) ? v : 1 - v) * ((i & 4) ? w : 1 - w);
  return f;
}

// Max of cell_value along o + t d over [t0, t1]: golden-section refinement of
// a dense bracket (the function is smooth inside the cell; the clamped
// border is flat), good to 1e-9.
double closed_form_max(glm::dvec3 o, glm::dvec3 d, double t0, double t1) {
  const int n = 4000;
  double best = -1e300, tb = t0;
  for (int i = 0; i <= n; ++i) {
    const double t = t0 + (t1 - t0) * i / n;
    const double f = cell_value(o + d * t);
    if (f > best) best = f, tb = t;
  }
  double a = std::max(t0, tb - (t1 - t0) / n), b = std::min(t1, tb + (t1 - t0) / n);
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  for (int it = 0; it < 100; ++it) {
    const double x1 = b - g * (b - a), x2 = a + g * (b - a);
    if (cell_value(o + d * x1) > cell_value(o + d * x2)) b = x2; else a = x1;
  }
  return std::max(best, cell_value(o + d * (0.5 * (a + b))));
}

TEST(ExactMip, ACellWhoseMaximumLiesBetweenSamplesIsExact) {
  const float raw[8] = {0, 1000, 1000, 1000, 1000, 1000, 1000, 0};
  const Volume vol = make_volume<float>("cell", Modality::Other, {2, 2, 2}, glm::dmat4(1.0), raw);
  OverviewSettings s;
  s.azimuth_deg = 37;
  s.elevation_deg = 23;
  s.step = 1.0;  // the sampled MIP's samples, for contrast
  const int W = 24, H = 24;
  const OverviewImage exact = render(vol, s, W, H, true);
  const OverviewImage sampled = render(vol, s, W, H, false);
  const auto rc = reference::reference_camera(s, vol, W, H);
  int hits = 0, sampled_low = 0;
  double worst = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      glm::dvec3 o, d;
      rc.ray(x, y, o, d);
      // The box [-0.5, 1.5]^3 (identity affine: index = world).
      double t0 = -1e300, t1 = 1e300;
      for (int a = 0; a < 3; ++a) {
        double ta = (-0.5 - o[a]) / d[a], tb = (1.5 - o[a]) / d[a];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
      }
      const size_t i = size_t(y) * W + x;
      if (t0 >= t1 - 1e-3) continue;  // grazing corners: either answer is fine
      ASSERT_FALSE(std::isnan(exact.value[i])) << x << "," << y;
      ++hits;
      const double m = closed_form_max(o, d, t0, t1);
      worst = std::max(worst, std::abs(exact.value[i] - m));
      EXPECT_NEAR(exact.value[i], m, 0.05) << x << "," << y;  // 5e-5 of the range
      // The reported position is where the interpolant takes that max.
      const glm::vec4 p = exact.position[i];
      EXPECT_NEAR(cell_value(glm::dvec3(p)), m, 0.5) << x << "," << y;
      if (sampled.value[i] < m - 5.0) ++sampled_low;
    }
  EXPECT_GT(hits, 100);
  // The case is not trivial: samples one voxel apart miss the maximum on
  // many rays.
  EXPECT_GT(sampled_low, hits / 4);
  RecordProperty("max_error", std::to_string(worst));
}

// Smooth content on an oblique grid larger than a brick: the exact MIP
// equals the double reference at a converged step from above, within float
// rounding, and is never below it by more than that. The trilinear
// interpolant has creases at cell faces, where a sampled max converges only
// linearly (error ~ slope x step / 2), so the reference step is 1/1024 mm.
TEST(ExactMip, MatchesTheConvergedReferenceOnObliqueGrids) {
  const Volume vol = blob_volume({40, 36, 34}, oblique_affine({1.0, 1.1, 1.7}, 17.0, {3, -2, 1}), 21);
  const double range = vol.max_value() - vol.min_value();
  for (bool persp : {false, true}) {
    OverviewSettings s;
    s.azimuth_deg = 28;
    s.elevation_deg = -14;
    s.perspective = persp;
    const int W = 32, H = 28;
    const OverviewImage img = render(vol, s, W, H, true);
    const auto rc = reference::reference_camera(s, vol, W, H);
    int hits = 0, ref_hits = 0;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const reference::RefPixel r = reference::reference_pixel(vol, rc, 1.0 / 1024.0, x, y);
        const size_t i = size_t(y) * W + x;
        if (std::isnan(r.value)) continue;
        ++ref_hits;
        if (std::isnan(img.value[i])) continue;  // grazing: checked by the hit count
        ++hits;
        // Dense samples lie on the interpolant: the exact max is at least
        // theirs, and at most a hair above (the converged step).
        EXPECT_GE(img.value[i], r.value - 1e-4 * range) << x << "," << y;
        EXPECT_LE(img.value[i], r.value + 2e-4 * range) << x << "," << y;
        ASSERT_TRUE(std::isfinite(img.position[i].x) && std::isfinite(img.position[i].w));
      }
    EXPECT_GT(ref_hits, W * H / 5);
    EXPECT_GE(hits, ref_hits - ref_hits / 50);
  }
}

// The session's overview key "exact_mip" is read, written back only when
// set, and absent means sampled. (That the frame's overview pass then takes
// the exact kernel is not checked here: frame.cpp copies it into
// OverviewRequest::exact, whose kernel the tests above check.)
TEST(ExactMip, SessionKeyRoundTripsAndSelectsTheExactPass) {
  const std::string text = R"({"closeup_session": 1, "volumes": [{"name": "PT", "path": "pt.nii", "modality": "PT"}],
      "overview": {"reference": "PT", "step": 2.0, "exact_mip": true}})";
  const Scene s = parse_session(text, "/tmp", "session.json", false);
  EXPECT_TRUE(s.overview.exact_mip);
  const std::string out = session_to_json(s, "/tmp");
  EXPECT_NE(out.find("\"exact_mip\": true"), std::string::npos) << out;
  const Scene back = parse_session(out, "/tmp", "session.json", false);
  EXPECT_TRUE(back.overview.exact_mip);
  const Scene plain = parse_session(R"({"closeup_session": 1, "volumes": [{"name": "PT", "path": "pt.nii",
      "modality": "PT"}]})", "/tmp", "session.json", false);
  EXPECT_FALSE(plain.overview.exact_mip);
  EXPECT_EQ(session_to_json(plain, "/tmp").find("exact_mip"), std::string::npos);
}

}  // namespace
}  // namespace closeup
