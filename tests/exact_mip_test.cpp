// The refined and exact MIP (kernels/mip_refine.h): the maximum of the
// trilinear interpolant along each ray, in the samples' cells (refined) or
// in every cell (exact). Checked against a closed form (a cell whose
// maximum lies between samples), against the double-precision reference at
// a step fine enough to have converged, and refined against exact, at every
// packet width.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "host/core/error.h"
#include "host/gpu/device_volumes.h"
#include "host/gpu/overview_pass.h"
#include "host/phantom/random.h"
#include "host/phantom/test_volumes.h"
#include "host/scene/camera.h"
#include "host/scene/session.h"
#include "tests/reference/overview_reference.h"
#include "tests/test_device.h"

namespace closeup {
namespace {

OverviewImage render(const Volume& vol, const OverviewSettings& s, int w, int h, MipMode mode, int packet) {
  ClContext& cl = test_context();
  DeviceVolumes dv(cl, {&vol});
  OverviewPass pass(cl, packet);
  OverviewRequest req;
  req.step = s.step;
  req.mip = mode;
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

// That cell as a volume.
Volume cell_volume() {
  const float raw[8] = {0, 1000, 1000, 1000, 1000, 1000, 1000, 0};
  return make_volume<float>("cell", Modality::Other, {2, 2, 2}, glm::dmat4(1.0), raw);
}

// The ray's chord [t0, t1] through the cell volume's box [-0.5, 1.5]^3
// (identity affine: index = world).
void cell_chord(glm::dvec3 o, glm::dvec3 d, double& t0, double& t1) {
  t0 = -1e300, t1 = 1e300;
  for (int a = 0; a < 3; ++a) {
    double ta = (-0.5 - o[a]) / d[a], tb = (1.5 - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
}

// Exact finds it on every ray, refined within its tolerance.
TEST(ExactMip, ACellWhoseMaximumLiesBetweenSamplesIsFound) {
  const Volume vol = cell_volume();
  OverviewSettings s;
  s.azimuth_deg = 37;
  s.elevation_deg = 23;
  const int W = 24, H = 24;
  const auto rc = reference::reference_camera(s, vol, W, H);
  for (int packet : kPacketWidths)
    for (MipMode mode : {MipMode::Refined, MipMode::Exact}) {
      SCOPED_TRACE(std::string(mip_mode_name(mode)) + " packet " + std::to_string(packet));
      s.step = 1.0;  // samples a voxel apart, for contrast
      const OverviewImage sampled = render(vol, s, W, H, MipMode::Sampled, packet);
      // The step only places the lattice that decides misses.
      const OverviewImage img = render(vol, s, W, H, mode, packet);
      const double tol = 0.05 + (mode == MipMode::Refined ? kRefineTolerance * 1000.0 : 0.0);
      int hits = 0, sampled_low = 0, off = 0;
      double worst = 0;
      for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
          glm::dvec3 o, d;
          rc.ray(x, y, o, d);
          double t0, t1;
          cell_chord(o, d, t0, t1);
          const size_t i = size_t(y) * W + x;
          if (t0 >= t1 - 1.0) continue;  // grazing corners with at most one sample: either answer is fine
          ASSERT_FALSE(std::isnan(img.value[i])) << x << "," << y;
          ++hits;
          const double m = closed_form_max(o, d, t0, t1);
          worst = std::max(worst, std::abs(img.value[i] - m));
          if (std::abs(img.value[i] - m) > tol) ++off;  // 5e-5 of the range (+ refined's tolerance)
          // The reported position is where the interpolant takes the reported value.
          EXPECT_NEAR(cell_value(glm::dvec3(img.position[i])), img.value[i], 0.5) << x << "," << y;
          if (sampled.value[i] < m - 5.0) ++sampled_low;
        }
      EXPECT_GT(hits, 100);
      // The case is not trivial: samples one voxel apart miss the maximum
      // on many rays.
      EXPECT_GT(sampled_low, hits / 4);
      EXPECT_EQ(off, 0) << "max error " << worst;
    }
}

// Smooth content on an oblique grid larger than a brick: the exact MIP
// equals the double reference at a converged step from above, within float
// rounding, and is never below it by more than that, at every packet width.
// The trilinear interpolant has creases at cell faces, where a sampled max
// converges only linearly (error ~ slope x step / 2), so the reference step
// is 1/1024 mm.
TEST(ExactMip, MatchesTheConvergedReferenceOnObliqueGrids) {
  const Volume vol = blob_volume({40, 36, 34}, oblique_affine({1.0, 1.1, 1.7}, 17.0, {3, -2, 1}), 21);
  const double range = vol.max_value() - vol.min_value();
  for (bool persp : {false, true}) {
    OverviewSettings s;
    s.azimuth_deg = 28;
    s.elevation_deg = -14;
    s.perspective = persp;
    const int W = 32, H = 28;
    const auto rc = reference::reference_camera(s, vol, W, H);
    std::vector<double> ref(size_t(W) * H);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) ref[size_t(y) * W + x] = reference::reference_pixel(vol, rc, 1.0 / 1024.0, x, y).value;
    for (int packet : kPacketWidths) {
      SCOPED_TRACE("packet " + std::to_string(packet) + (persp ? " perspective" : ""));
      const OverviewImage img = render(vol, s, W, H, MipMode::Exact, packet);
      int hits = 0, ref_hits = 0;
      for (size_t i = 0; i < ref.size(); ++i) {
        if (std::isnan(ref[i])) continue;
        ++ref_hits;
        if (std::isnan(img.value[i])) continue;  // grazing: checked by the hit count
        ++hits;
        // Dense samples lie on the interpolant: the exact max is at least
        // theirs, and at most a hair above (the converged step).
        EXPECT_GE(img.value[i], ref[i] - 1e-4 * range) << i;
        EXPECT_LE(img.value[i], ref[i] + 2e-4 * range) << i;
        ASSERT_TRUE(std::isfinite(img.position[i].x) && std::isfinite(img.position[i].w));
      }
      EXPECT_GT(ref_hits, W * H / 5);
      EXPECT_GE(hits, ref_hits - ref_hits / 50);
    }
  }
}

// Independent uniform voxels in [0, 1000): every cell sharp.
Volume random_volume(glm::ivec3 n, const glm::dmat4& affine, std::uint64_t seed) {
  SplitMix64 rng(seed);
  std::vector<float> raw(size_t(n.x) * n.y * n.z);
  for (float& v : raw) v = float(1000.0 * rng.uniform());
  return make_volume<float>("random", Modality::Other, n, affine, raw.data());
}

// A random volume of sharp voxels on an oblique grid, rotated cameras:
// refined is within 0.1% of the range of exact at the 99th percentile (and
// within its tolerance everywhere) and never above it, at every packet
// width; sampled is far off (the case is not trivial). The stored value at each reported position equals the reported
// value, in every mode.
TEST(ExactMip, RefinedMatchesExactAndPositionsHoldTheirValues) {
  const Volume vol = random_volume({23, 19, 17}, oblique_affine({1.3, 0.9, 2.2}, 31.0, {4, -3, 2}), 5);
  const double range = vol.max_value() - vol.min_value();
  for (int trial = 0; trial < 2; ++trial) {
    OverviewSettings s;
    s.azimuth_deg = 23 + 71 * trial;
    s.elevation_deg = 17 - 40 * trial;
    s.perspective = trial == 1;
    const int W = 40, H = 36;
    const OverviewCamera cam = make_overview_camera(s, vol, W, H);
    for (int packet : kPacketWidths) {
      SCOPED_TRACE("trial " + std::to_string(trial) + " packet " + std::to_string(packet));
      const OverviewImage ex = render(vol, s, W, H, MipMode::Exact, packet);
      const OverviewImage re = render(vol, s, W, H, MipMode::Refined, packet);
      const OverviewImage sa = render(vol, s, W, H, MipMode::Sampled, packet);
      std::vector<double> err, err_sampled;
      for (size_t i = 0; i < ex.value.size(); ++i) {
        if (std::isnan(ex.value[i]) || std::isnan(re.value[i])) {
          EXPECT_EQ(std::isnan(ex.value[i]), std::isnan(re.value[i])) << i;
          continue;
        }
        EXPECT_LE(re.value[i], ex.value[i] + 1e-5 * range) << i;
        EXPECT_GE(re.value[i], ex.value[i] - (kRefineTolerance + 1e-5) * range) << i;
        err.push_back(ex.value[i] - re.value[i]);
        err_sampled.push_back(ex.value[i] - sa.value[i]);
        for (const OverviewImage* img : {&ex, &re, &sa}) {
          const glm::dvec3 p(img->position[i]);
          const double at_p = vol.sample_index(glm::dvec3(vol.world_to_voxel() * glm::dvec4(p, 1.0)));
          EXPECT_NEAR(at_p, img->value[i], 2e-4 * range) << i;
          glm::dvec3 o, d;
          cam.pixel_ray(int(i % W), int(i / W), o, d);
          EXPECT_LT(glm::length((p - o) - d * glm::dot(p - o, d)), 1e-4 * cam.fov_mm) << i;  // on the ray
        }
      }
      ASSERT_GT(err.size(), size_t(W * H / 4));
      std::sort(err.begin(), err.end());
      std::sort(err_sampled.begin(), err_sampled.end());
      const double p99 = err[size_t(0.99 * double(err.size() - 1))];
      EXPECT_LE(p99, 1e-3 * range);
      EXPECT_GT(err_sampled[size_t(0.99 * double(err.size() - 1))], 1e-2 * range);
      RecordProperty("refined_p99_pct", std::to_string(100.0 * p99 / range));
    }
  }
}

// The exact double reference (reference_pixel_exact: the interpolant's max
// piece by piece in closed form, its own camera and trilinear) checked on
// its own, then against the kernels on sharp data: it equals the closed
// form on one cell, is never below dense samples (they lie on the
// interpolant) and never far above them; exact matches it within float
// rounding and refined within its tolerance, at every packet width.
TEST(ExactMip, MatchesTheExactReferenceOnSharpVolumes) {
  {
    const Volume cell = cell_volume();
    OverviewSettings s;
    s.azimuth_deg = 37;
    s.elevation_deg = 23;
    const auto rc = reference::reference_camera(s, cell, 24, 24);
    int n = 0;
    for (int y = 0; y < 24; ++y)
      for (int x = 0; x < 24; ++x) {
        const reference::RefPixel r = reference::reference_pixel_exact(cell, rc, 1e-3, x, y);
        if (std::isnan(r.value)) continue;
        glm::dvec3 o, d;
        rc.ray(x, y, o, d);
        double t0, t1;
        cell_chord(o, d, t0, t1);
        ++n;
        EXPECT_NEAR(r.value, closed_form_max(o, d, t0, t1), 1e-6) << x << "," << y;
        EXPECT_NEAR(cell_value(r.position), r.value, 1e-6) << x << "," << y;
      }
    EXPECT_GT(n, 200);
  }
  const Volume vol = random_volume({13, 11, 9}, oblique_affine({1.3, 0.9, 2.2}, 31.0, {4, -3, 2}), 8);
  const double range = vol.max_value() - vol.min_value();
  OverviewSettings s;
  s.azimuth_deg = 41;
  s.elevation_deg = -27;
  s.step = 0.5;
  const int W = 36, H = 32;
  const auto rc = reference::reference_camera(s, vol, W, H);
  std::vector<double> ref(size_t(W) * H);
  int below = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const size_t i = size_t(y) * W + x;
      ref[i] = reference::reference_pixel_exact(vol, rc, s.step, x, y).value;
      if (std::isnan(ref[i])) continue;
      const double dense = reference::reference_pixel(vol, rc, 1.0 / 256.0, x, y).value;
      EXPECT_GE(ref[i], dense - 1e-9 * range) << i;
      // Dense samples 1/256 voxel apart are within slope x step of the max.
      EXPECT_LE(ref[i], dense + 1000.0 / 256.0) << i;
      if (ref[i] > dense + 1e-4 * range) ++below;
    }
  EXPECT_GT(below, 0);  // sharp creases: dense samples do fall short of the max
  for (int packet : kPacketWidths)
    for (MipMode mode : {MipMode::Exact, MipMode::Refined}) {
      SCOPED_TRACE(std::string(mip_mode_name(mode)) + " packet " + std::to_string(packet));
      const OverviewImage img = render(vol, s, W, H, mode, packet);
      int hits = 0;
      for (size_t i = 0; i < ref.size(); ++i) {
        if (std::isnan(ref[i]) || std::isnan(img.value[i])) continue;  // grazing rays: counted below
        ++hits;
        EXPECT_LE(img.value[i], ref[i] + 1e-5 * range) << i;
        const double tol = mode == MipMode::Exact ? 1e-5 : kRefineTolerance + 1e-5;
        EXPECT_GE(img.value[i], ref[i] - tol * range) << i;
      }
      EXPECT_GT(hits, W * H / 4);
    }
}

Scene session_with(const std::string& overview) {
  return parse_session(R"({"closeup_session": 1, "volumes": [{"name": "PT", "path": "pt.nii", "modality": "PT"}],
      "overview": {"reference": "PT")" + overview + "}}",
                       "/tmp", "session.json", false);
}

// The session's overview key "mip" round-trips; absent means refined; the
// older "exact_mip": true still reads as exact; a bad name is an error
// that names the key.
TEST(ExactMip, SessionKeysRoundTrip) {
  EXPECT_EQ(session_with("").overview.mip, MipMode::Refined);
  EXPECT_EQ(session_with(R"(, "exact_mip": true)").overview.mip, MipMode::Exact);
  EXPECT_EQ(session_with(R"(, "exact_mip": false)").overview.mip, MipMode::Refined);
  for (MipMode m : {MipMode::Sampled, MipMode::Refined, MipMode::Exact}) {
    const Scene s = session_with(std::string(R"(, "mip": ")") + mip_mode_name(m) + "\"");
    EXPECT_EQ(s.overview.mip, m);
    const std::string out = session_to_json(s, "/tmp");
    EXPECT_NE(out.find(std::string("\"mip\": \"") + mip_mode_name(m) + "\""), std::string::npos) << out;
    EXPECT_EQ(parse_session(out, "/tmp", "session.json", false).overview.mip, m);
  }
  try {
    session_with(R"(, "mip": "fast")");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("mip"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace closeup
