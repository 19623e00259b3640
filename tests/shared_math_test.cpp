// The pure functions of kernels/shared (ray.h, lut.h, decorations.h,
// closeup_ray.h, shading.h's powers), compiled as C++ exactly as the kernels compile them, against
// double-precision formulas written here from docs/design.md and the headers'
// stated contracts. The references never call the code under test.
//
// Tolerances: the functions run in float (relative rounding 2^-24, about
// 6e-8, per operation, a handful of operations deep), so values are compared
// to 1e-6 relative to the magnitudes involved; integer results (lattice
// indices, hit/miss) must match exactly.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include <glm/glm.hpp>

#include "kernels/shared/classify.h"
#include "kernels/shared/closeup_ray.h"
#include "kernels/shared/decorations.h"
#include "kernels/shared/lut.h"
#include "kernels/shared/ray.h"
#include "kernels/shared/shading.h"

namespace closeup {
namespace {

using glm::dvec3;

constexpr double kRel = 1e-6;  // float rounding, relative to the magnitudes involved

void expect_near3(float3 got, dvec3 want, double tol, const char* what) {
  EXPECT_NEAR(got.x, want.x, tol) << what;
  EXPECT_NEAR(got.y, want.y, tol) << what;
  EXPECT_NEAR(got.z, want.z, tol) << what;
}

float3 f3(dvec3 v) { return float3(float(v.x), float(v.y), float(v.z)); }
dvec3 d3(float3 v) { return dvec3(v.x, v.y, v.z); }

// --- ray.h -----------------------------------------------------------------

// docs/design.md "Overview camera": pixel (px, py) is the ray through
// c + right (px + 0.5 - W/2) s + up (H/2 - py - 0.5) s.
TEST(SharedMath, ImagePlanePointIsTheDesignsPixelCentre) {
  const dvec3 c(12.5, -40.0, 7.25), right(-1, 0, 0), up(0, 0, 1);
  const int W = 64, H = 48;
  const double s = 0.75;
  for (int py : {0, 1, 23, 24, 47})
    for (int px : {0, 1, 31, 32, 63}) {
      const dvec3 want = c + right * ((px + 0.5 - W / 2.0) * s) + up * ((H / 2.0 - py - 0.5) * s);
      const float3 got = image_plane_point(f3(c), f3(right), f3(up), W, H, float(s), px, py);
      expect_near3(got, want, kRel * 64.0, "pixel centre");
    }
  // The image centre lies between the four middle pixels, at c.
  const float3 a = image_plane_point(f3(c), f3(right), f3(up), W, H, float(s), 31, 23);
  const float3 b = image_plane_point(f3(c), f3(right), f3(up), W, H, float(s), 32, 24);
  expect_near3(0.5f * (a + b), c, kRel * 64.0, "image centre");
}

TEST(SharedMath, AffinePointAndVectorApplyTheThreeRows) {
  const double m[3][4] = {{0.5, 0.1, -0.2, 10.0}, {-0.3, 0.8, 0.05, -4.0}, {0.0, 0.25, 1.5, 2.5}};
  const cu_float4 r[3] = {cu_make_float4(0.5f, 0.1f, -0.2f, 10.0f), cu_make_float4(-0.3f, 0.8f, 0.05f, -4.0f),
                          cu_make_float4(0.0f, 0.25f, 1.5f, 2.5f)};
  for (const dvec3 p : {dvec3(0, 0, 0), dvec3(1.5, -2.25, 30.0), dvec3(-100.0, 50.0, 7.0)}) {
    dvec3 wp, wv;
    for (int i = 0; i < 3; ++i) {
      // m's rows as float: the function sees the float matrix.
      const double a = float(m[i][0]), b = float(m[i][1]), cc = float(m[i][2]), t = float(m[i][3]);
      wv[i] = a * p.x + b * p.y + cc * p.z;
      wp[i] = wv[i] + t;
    }
    const double scale = 1.0 + std::abs(p.x) + std::abs(p.y) + std::abs(p.z) + 10.0;
    expect_near3(affine_point(r[0], r[1], r[2], f3(p)), wp, kRel * scale, "point");
    expect_near3(affine_vector(r[0], r[1], r[2], f3(p)), wv, kRel * scale, "vector (no translation)");
  }
}

// The t interval where o + t d lies in [lo, hi] on one axis, in double:
// a zero direction keeps everything when o is in the slab (faces included).
void slab_ref(double o, double d, double lo, double hi, double& t0, double& t1) {
  if (d == 0.0) {
    if (o < lo || o > hi) t0 = 1, t1 = -1;
    return;
  }
  const double a = (lo - o) / d, b = (hi - o) / d;
  t0 = std::max(t0, std::min(a, b));
  t1 = std::min(t1, std::max(a, b));
}

TEST(SharedMath, ClipSlabNarrowsToTheSlabAndHandlesRaysParallelToIt) {
  struct Case {
    double o, d, lo, hi;
  };
  for (const Case k : {Case{-3.0, 2.0, -0.5, 9.5}, Case{12.0, -0.5, -0.5, 9.5}, Case{4.0, 1e-3, -0.5, 9.5},
                       Case{4.0, 0.0, -0.5, 9.5},     // parallel, inside: interval kept
                       Case{-0.5, 0.0, -0.5, 9.5},    // parallel, on the low face: kept
                       Case{9.5, 0.0, -0.5, 9.5},     // parallel, on the high face: kept
                       Case{-0.51, 0.0, -0.5, 9.5},   // parallel, just outside: empty
                       Case{10.0, 0.0, -0.5, 9.5}}) {
    double w0 = -100.0, w1 = 100.0;
    slab_ref(k.o, k.d, k.lo, k.hi, w0, w1);
    float t0 = -100.0f, t1 = 100.0f;
    clip_slab(float(k.o), float(k.d), float(k.lo), float(k.hi), &t0, &t1);
    EXPECT_EQ(t0 <= t1, w0 <= w1) << "o " << k.o << " d " << k.d;
    if (w0 <= w1) {
      EXPECT_NEAR(t0, w0, kRel * (std::abs(w0) + 1.0)) << "o " << k.o << " d " << k.d;
      EXPECT_NEAR(t1, w1, kRel * (std::abs(w1) + 1.0)) << "o " << k.o << " d " << k.d;
    }
  }
}

// Ray against the index box [-0.5, n - 0.5]^3 (docs/design.md "A volume").
TEST(SharedMath, RayIndexBoxMatchesTheBoxInDouble) {
  const int nx = 20, ny = 12, nz = 33;
  const double lo = -0.5, hi[3] = {nx - 0.5, ny - 0.5, nz - 0.5};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int hits = 0, misses = 0;
  for (int i = 0; i < 2000; ++i) {
    dvec3 o(u(rng) * 40 + 10, u(rng) * 30 + 6, u(rng) * 60 + 16), d(u(rng), u(rng), u(rng));
    // Every fourth ray is parallel to a face (a zero direction component),
    // every eighth starts on a face plane.
    if (i % 4 == 0) d[i / 4 % 3] = 0.0;
    if (i % 8 == 0) o[i / 8 % 3] = (i / 8) % 2 ? lo : hi[i / 8 % 3];
    const double tmin = i % 3 ? -1e30 : 0.0, tmax = 1e30;
    // The reference in double from the float inputs the function sees.
    const dvec3 of = d3(f3(o)), df = d3(f3(d));
    double w0 = tmin, w1 = tmax;
    for (int a = 0; a < 3; ++a) slab_ref(of[a], df[a], lo, hi[a], w0, w1);
    float t0, t1;
    const int hit = ray_index_box(f3(o), f3(d), nx, ny, nz, float(tmin), float(tmax), &t0, &t1);
    // Rays that graze an edge within rounding may go either way.
    if (w0 <= w1 && w1 - w0 < 1e-4) continue;
    ASSERT_EQ(hit, w0 <= w1 ? 1 : 0) << "ray " << i;
    if (!hit) {
      ++misses;
      continue;
    }
    ++hits;
    const double scale = 1.0 + (glm::length(of) + 60.0) / std::max(1e-3, glm::length(df));
    EXPECT_NEAR(t0, w0, kRel * scale) << "ray " << i;
    EXPECT_NEAR(t1, w1, kRel * scale) << "ray " << i;
    // The interval's midpoint lies in the box.
    const dvec3 m = of + df * (0.5 * (double(t0) + double(t1)));
    for (int a = 0; a < 3; ++a) EXPECT_TRUE(m[a] >= lo - 1e-3 && m[a] <= hi[a] + 1e-3) << "ray " << i;
  }
  EXPECT_GT(hits, 150);
  EXPECT_GT(misses, 300);
}

TEST(SharedMath, RayAlongAFacePlaneMeetsTheBoxAndJustOutsideMissesIt) {
  float t0, t1;
  // Along +x in the plane y = -0.5 (a face): the whole x extent.
  ASSERT_TRUE(ray_index_box(float3(-10, -0.5f, 3), float3(1, 0, 0), 8, 8, 8, -1e30f, 1e30f, &t0, &t1));
  EXPECT_NEAR(t0, 9.5, kRel * 10);
  EXPECT_NEAR(t1, 17.5, kRel * 20);
  EXPECT_FALSE(ray_index_box(float3(-10, -0.5001f, 3), float3(1, 0, 0), 8, 8, 8, -1e30f, 1e30f, &t0, &t1));
  // A segment that ends before the box does not meet it.
  EXPECT_FALSE(ray_index_box(float3(-10, 3, 3), float3(1, 0, 0), 8, 8, 8, 0.0f, 9.0f, &t0, &t1));
}

// Samples sit at t = k dt: the first k with k dt >= t0, the last with k dt <= t1.
TEST(SharedMath, LatticeIndicesAreTheFirstAndLastSamplesInTheInterval) {
  for (const double dt : {0.5, 0.25, 0.37, 1.3}) {
    for (const double t : {-7.3, -1.0, -0.01, 0.0, 0.01, 2.49, 5.5, 17.77}) {
      const double q = t / dt;
      if (std::abs(q - std::round(q)) < 1e-4 && std::abs(q - std::round(q)) > 0) continue;  // rounding decides
      EXPECT_EQ(lattice_first(float(t), float(dt)), int(std::ceil(q))) << t << " / " << dt;
      EXPECT_EQ(lattice_last(float(t), float(dt)), int(std::floor(q))) << t << " / " << dt;
    }
  }
  // A sample exactly on the boundary belongs to the interval at both ends
  // (steps exact in float, so t / dt is exact).
  for (const float dt : {0.5f, 0.25f, 2.0f}) {
    EXPECT_EQ(lattice_first(3 * dt, dt), 3) << dt;
    EXPECT_EQ(lattice_last(3 * dt, dt), 3) << dt;
    EXPECT_EQ(lattice_first(-3 * dt, dt), -3) << dt;
  }
}

// Resume point after skipping to t_exit: the last sample before the exit,
// minus one for rounding, min(ceil(t_exit / dt) - 1, k_last + 1).
TEST(SharedMath, LatticeBeforeExitIsTheSampleBeforeTheExitCappedPastTheLast) {
  const double dt = 0.5;
  for (const double t_exit : {0.2, 3.0, 3.1, 7.9, 100.0})
    for (const int k_last : {2, 10, 1000}) {
      const double want = std::min(std::ceil(t_exit / dt) - 1.0, k_last + 1.0);
      EXPECT_EQ(lattice_before_exit(float(t_exit), float(dt), k_last), int(want)) << t_exit << " " << k_last;
    }
  // A far exit (beyond the ray) resumes just past the last sample: the march ends.
  EXPECT_EQ(lattice_before_exit(INFINITY, 0.5f, 40), 41);
  // The sample before the exit never lies beyond it.
  for (int i = 1; i < 200; ++i) {
    const float t_exit = 0.173f * float(i);
    EXPECT_LT(double(lattice_before_exit(t_exit, 0.5f, 1 << 20)) * 0.5, double(t_exit)) << i;
  }
  // The cap and the sentinel of "no sample" (the largest int).
  EXPECT_EQ(CU_NO_SAMPLE, 2147483647);
}

// --- lut.h -----------------------------------------------------------------

TEST(SharedMath, WindowMapsLoToZeroHiToOneAndClampsOutside) {
  for (const auto& [lo, hi] : {std::pair{-160.0, 240.0}, std::pair{0.0, 1.0}, std::pair{2.5, 2.75}})
    for (const double f : {-0.5, 0.0, 1e-3, 0.25, 0.5, 0.999, 1.0, 1.5}) {
      const double v = lo + f * (hi - lo);
      const double want = std::clamp((v - lo) / (hi - lo), 0.0, 1.0);
      EXPECT_NEAR(window_unit(float(v), float(lo), float(hi)), want, 1e-5) << v << " in [" << lo << ", " << hi << "]";
    }
  // Window edges exactly.
  EXPECT_NEAR(window_unit(-160.0f, -160.0f, 240.0f), 0.0, 1e-7);
  EXPECT_NEAR(window_unit(240.0f, -160.0f, 240.0f), 1.0, 1e-7);
  // An empty window (hi <= lo) is a threshold at hi: values at or above are 1.
  EXPECT_NEAR(window_unit(5.0f, 5.0f, 5.0f), 1.0, 1e-7);
  EXPECT_NEAR(window_unit(4.9f, 5.0f, 5.0f), 0.0, 1e-7);
  EXPECT_NEAR(window_unit(3.0f, 6.0f, 2.0f), 1.0, 1e-7);
  EXPECT_NEAR(window_unit(1.0f, 6.0f, 2.0f), 0.0, 1e-7);
}

// --- classify.h ------------------------------------------------------------

// opacity_of_depth(tau) is 1 - exp(-tau) to 1e-6 absolute (float rounding
// through five doublings), relative 1e-5 for thin steps, 0 at tau = 0 and
// 1 from CU_OPAQUE_DEPTH on.
TEST(SharedMath, OpacityOfDepthIsOneMinusExpOfMinusTheDepth) {
  double worst = 0;
  for (int i = 0; i <= 40000; ++i) {
    const double tau = double(float(i * 1e-3));
    worst = std::max(worst, std::fabs(double(opacity_of_depth(float(tau))) + std::expm1(-tau)));
  }
  EXPECT_LT(worst, 1e-6);
  EXPECT_EQ(opacity_of_depth(0.0f), 0.0f);
  EXPECT_EQ(opacity_of_depth(CU_OPAQUE_DEPTH), 1.0f);
  EXPECT_EQ(opacity_of_depth(1e6f), 1.0f);
  for (const float tau : {1e-6f, 1e-4f, 1e-2f, 0.1f, 0.5f})
    EXPECT_NEAR(opacity_of_depth(tau), -std::expm1(-double(tau)), 1e-5 * -std::expm1(-double(tau))) << tau;
}

// --- shading.h --------------------------------------------------------------

// The shading model's powers without pow(): log2_positive to 2e-7 absolute
// (times |log2 x| beyond 1) over 1e-30..1, exp2_nonpositive to 1e-6
// relative over -126..0 and 0 below, pow_unit(x, e) to 1e-6 absolute over
// x in [0, 1] for exponents 0 to 128 (0^0 = 1, 0^e = 0), and
// scale_extinction(a, 2), through the depth -ln(1 - a), as 1 - (1 - a)^2 to
// 1e-6 absolute (opacity_of_depth's own bound).
TEST(SharedMath, ShadingPowersMatchTheLibrary) {
  double worst_log = 0, worst_exp = 0, worst_pow = 0, worst_depth = 0;
  for (int i = 0; i <= 20000; ++i) {
    const float x = float(std::pow(10.0, -30.0 * i / 20000.0));
    const double want = std::log2(double(x));
    worst_log = std::max(worst_log, std::fabs(double(log2_positive(x)) - want) / std::max(1.0, std::fabs(want)));
    const float y = float(-126.0 * i / 20000.0);
    worst_exp = std::max(worst_exp, std::fabs(double(exp2_nonpositive(y)) / std::exp2(double(y)) - 1.0));
  }
  EXPECT_LT(worst_log, 2e-7);
  EXPECT_LT(worst_exp, 1e-6);
  EXPECT_EQ(exp2_nonpositive(-127.0f), 0.0f);
  EXPECT_EQ(exp2_nonpositive(0.0f), 1.0f);
  for (const float e : {0.0f, 0.5f, 1.0f, 2.0f, 7.3f, 24.0f, 32.0f, 128.0f}) {
    for (int i = 0; i <= 4000; ++i) {
      const float x = float(i / 4000.0);
      worst_pow = std::max(worst_pow, std::fabs(double(pow_unit(x, e)) - std::pow(double(x), double(e))));
    }
    EXPECT_EQ(pow_unit(1.0f, e), 1.0f) << e;
  }
  EXPECT_LT(worst_pow, 1e-6);
  EXPECT_EQ(pow_unit(0.0f, 0.0f), 1.0f);
  EXPECT_EQ(pow_unit(0.0f, 3.0f), 0.0f);
  for (int i = 0; i <= 10000; ++i) {
    const float a = float(i / 10000.0 * 0.999);
    // f = 1 keeps a as it is: f = 2 doubles the depth, 1 - (1 - a)^2.
    const double want = 1.0 - std::pow(1.0 - double(a), 2.0);
    worst_depth = std::max(worst_depth, std::fabs(double(scale_extinction(a, 2.0f)) - want));
  }
  EXPECT_LT(worst_depth, 1e-6);
  EXPECT_EQ(scale_extinction(0.25f, 1.0f), 0.25f);
}

// The LUTs as piecewise-linear colour ramps through their named colours.
dvec3 ramp(const std::vector<dvec3>& knots, double t) {
  t = std::clamp(t, 0.0, 1.0);
  const double x = t * double(knots.size() - 1);
  const size_t i = std::min(size_t(x), knots.size() - 2);
  const double w = x - double(i);
  return knots[i] * (1.0 - w) + knots[i + 1] * w;
}

TEST(SharedMath, LookupTablesFollowTheirColourRampsToBothEnds) {
  const std::vector<dvec3> gray = {{0, 0, 0}, {1, 1, 1}};
  const std::vector<dvec3> inverted = {{1, 1, 1}, {0, 0, 0}};
  const std::vector<dvec3> hot = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {1, 1, 1}};                 // black red yellow white
  const std::vector<dvec3> rainbow = {{0, 0, 1}, {0, 1, 1}, {0, 1, 0}, {1, 1, 0}, {1, 0, 0}};  // blue cyan green yellow red
  const std::pair<int, const std::vector<dvec3>*> luts[] = {
      {CU_LUT_GRAY, &gray}, {CU_LUT_INVERTED_GRAY, &inverted}, {CU_LUT_HOT, &hot}, {CU_LUT_RAINBOW, &rainbow}};
  for (const auto& [lut, knots] : luts) {
    for (int i = -10; i <= 110; ++i) {
      const double t = i / 100.0;  // beyond both ends too: clamped
      expect_near3(lut_rgb(lut, float(t)), ramp(*knots, t), 1e-5, "lut");
    }
    // Both ends and every knot.
    for (size_t j = 0; j < knots->size(); ++j) {
      const double t = double(j) / double(knots->size() - 1);
      expect_near3(lut_rgb(lut, float(t)), (*knots)[j], 1e-5, "knot");
    }
  }
}

// --- decorations.h ---------------------------------------------------------

TEST(SharedMath, CircleDistanceIsTheDistanceToTheCentreMinusTheRadius) {
  for (const auto& [px, py] : {std::pair{10.0, 10.0}, {13.0, 14.0}, {0.0, 0.0}, {10.0, 5.0}, {10.5, 9.5}}) {
    const double want = std::hypot(px - 10.0, py - 10.0) - 5.0;
    EXPECT_NEAR(sd_circle(float(px), float(py), 10.0f, 10.0f, 5.0f), want, kRel * 20) << px << ", " << py;
  }
}

// Signed distance to a rectangle: inside, minus the distance to the nearest
// edge; outside, the distance to the nearest point of the rectangle.
double box_ref(double px, double py, double cx, double cy, double hx, double hy) {
  const double x0 = cx - hx, x1 = cx + hx, y0 = cy - hy, y1 = cy + hy;
  if (px >= x0 && px <= x1 && py >= y0 && py <= y1) return -std::min({px - x0, x1 - px, py - y0, y1 - py});
  const double qx = std::clamp(px, x0, x1), qy = std::clamp(py, y0, y1);
  return std::hypot(px - qx, py - qy);
}

TEST(SharedMath, BoxDistanceIsSignedDistanceToTheRectangle) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-60.0, 60.0);
  for (int i = 0; i < 500; ++i) {
    const double px = u(rng), py = u(rng);
    EXPECT_NEAR(sd_box(float(px), float(py), 4.0f, -3.0f, 30.0f, 12.5f), box_ref(px, py, 4, -3, 30, 12.5), kRel * 100)
        << px << ", " << py;
  }
  // On an edge, at a corner, at the centre.
  EXPECT_NEAR(sd_box(34.0f, 0.0f, 4.0f, -3.0f, 30.0f, 12.5f), 0.0, 1e-5);
  EXPECT_NEAR(sd_box(34.0f, 9.5f, 4.0f, -3.0f, 30.0f, 12.5f), 0.0, 1e-5);
  EXPECT_NEAR(sd_box(4.0f, -3.0f, 4.0f, -3.0f, 30.0f, 12.5f), -12.5, 1e-5);
}

// Distance to a segment: to the foot of the perpendicular where it falls on
// the segment, else to the nearer end.
double seg_ref(double px, double py, double ax, double ay, double bx, double by) {
  const double ex = bx - ax, ey = by - ay, len = std::hypot(ex, ey);
  const double da = std::hypot(px - ax, py - ay), db = std::hypot(px - bx, py - by);
  if (len == 0.0) return da;
  const double along = ((px - ax) * ex + (py - ay) * ey) / len;
  if (along <= 0.0 || along >= len) return std::min(da, db);
  return std::abs((px - ax) * ey - (py - ay) * ex) / len;
}

TEST(SharedMath, SegmentDistanceIsToTheFootOrTheNearerEnd) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-50.0, 50.0);
  for (int i = 0; i < 500; ++i) {
    const double px = u(rng), py = u(rng), ax = u(rng), ay = u(rng), bx = u(rng), by = u(rng);
    EXPECT_NEAR(seg_dist(float(px), float(py), float(ax), float(ay), float(bx), float(by)),
                seg_ref(px, py, ax, ay, bx, by), kRel * 200) << i;
  }
  // A degenerate segment (a point) and a point on the segment.
  EXPECT_NEAR(seg_dist(3.0f, 4.0f, 0.0f, 0.0f, 0.0f, 0.0f), 5.0, 1e-5);
  EXPECT_NEAR(seg_dist(2.0f, 1.0f, 0.0f, 0.0f, 4.0f, 2.0f), 0.0, 1e-5);
}

// Inside a triangle: the same side of all three edges (either winding).
double triangle_ref(double px, double py, const double t[6]) {
  double d = 1e300;
  int pos = 0, neg = 0;
  for (int e = 0; e < 3; ++e) {
    const double ax = t[2 * e], ay = t[2 * e + 1], bx = t[(2 * e + 2) % 6], by = t[(2 * e + 3) % 6];
    d = std::min(d, seg_ref(px, py, ax, ay, bx, by));
    const double side = (bx - ax) * (py - ay) - (by - ay) * (px - ax);
    pos += side > 0, neg += side < 0;
  }
  return pos == 0 || neg == 0 ? -d : d;
}

TEST(SharedMath, TriangleDistanceIsNegativeInsideForEitherWinding) {
  const double ccw[6] = {0, 0, 40, 5, 10, 30}, cw[6] = {0, 0, 10, 30, 40, 5};
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-20.0, 60.0);
  int inside = 0;
  for (const double* t : {ccw, cw})
    for (int i = 0; i < 400; ++i) {
      const double px = u(rng), py = u(rng);
      const double want = triangle_ref(px, py, t);
      inside += want < 0;
      EXPECT_NEAR(sd_triangle(float(px), float(py), float(t[0]), float(t[1]), float(t[2]), float(t[3]), float(t[4]),
                              float(t[5])),
                  want, kRel * 200) << px << ", " << py;
    }
  EXPECT_GT(inside, 50);
  // A vertex is on the outline.
  EXPECT_NEAR(sd_triangle(40.0f, 5.0f, 0, 0, 40, 5, 10, 30), 0.0, 1e-5);
}

// One-pixel anti-aliasing: a pixel centre at signed distance d is covered
// by 1/2 - d, clamped to [0, 1] (half covered on the outline).
TEST(SharedMath, CoverageRampsAcrossOnePixelAboutTheOutline) {
  for (const double d : {-3.0, -0.5, -0.25, 0.0, 0.1, 0.25, 0.5, 0.75, 4.0})
    EXPECT_NEAR(coverage(float(d)), std::clamp(0.5 - d, 0.0, 1.0), 1e-7) << d;
}

// --- closeup_ray.h ---------------------------------------------------------

// docs/design.md "3D closeup": dx = px + 0.5 - cx, dy_up = cy - (py + 0.5).
TEST(SharedMath, CloseupPixelOffsetIsFromTheScreenCentreWithYUp) {
  for (const auto& [cx, cy] : {std::pair{100.0, 80.0}, {37.25, 411.5}})
    for (const auto& [px, py] : {std::pair{0, 0}, {99, 79}, {100, 80}, {37, 411}, {1023, 767}}) {
      const float2 off = closeup_pixel_offset(px, py, float(cx), float(cy));
      EXPECT_NEAR(off.x, px + 0.5 - cx, kRel * 1024) << px << ", " << py;
      EXPECT_NEAR(off.y, cy - (py + 0.5), kRel * 1024) << px << ", " << py;
    }
}

// o = c + right dx k + up dy_up k; with the 3D closeup's k = d / (2 r).
TEST(SharedMath, CloseupPlanePointMapsTheOffsetOntoThePlane) {
  const dvec3 c(-20.0, 35.5, 110.0);
  const dvec3 right = glm::normalize(dvec3(0.8, -0.6, 0.0)), up = glm::normalize(dvec3(0.0, 0.1, 1.0));
  const double d = 60.0, r = 90.0, k = d / (2 * r);
  for (const auto& [dx, dy] : {std::pair{0.5, 0.5}, {-89.5, 0.5}, {30.25, -60.75}, {63.5, 63.5}}) {
    const dvec3 want = c + d3(f3(right)) * (dx * k) + d3(f3(up)) * (dy * k);
    const float3 got = closeup_plane_point(f3(c), f3(right), f3(up), float2(float(dx), float(dy)), float(k));
    expect_near3(got, want, kRel * 200, "plane point");
  }
}

// The chord of the sphere of radius R about c along the plane's normal
// through a point at distance rho from c: t in [-h, h], h = sqrt(R^2 - rho^2).
TEST(SharedMath, CloseupSphereChordIsAnalyticToTheRim) {
  const double k = 0.25, R = 20.0;  // sphere radius 80 px on screen
  int inside = 0;
  for (int py = 0; py < 180; py += 3)
    for (int px = 0; px < 180; px += 3) {
      const double dx = px + 0.5 - 90.0, dy = 90.0 - (py + 0.5);
      const double rho2 = (dx * dx + dy * dy) * k * k;
      if (std::abs(std::sqrt(rho2) - R) < 1e-4) continue;  // on the rim within rounding: either way
      float h = -1.0f;
      const int hit = closeup_sphere_chord(float2(float(dx), float(dy)), float(k), float(R), &h);
      ASSERT_EQ(hit, rho2 <= R * R ? 1 : 0) << px << ", " << py;
      if (!hit) continue;
      ++inside;
      const double want = std::sqrt(R * R - rho2);
      // Near the rim h = sqrt(R^2 - rho^2) amplifies the rounding of R^2 - rho^2.
      EXPECT_NEAR(h, want, kRel * R + 1e-6 * R * R / std::max(want, 1e-3)) << px << ", " << py;
      // The chord's ends lie on the sphere.
      EXPECT_NEAR(std::sqrt(rho2 + double(h) * double(h)), R, kRel * R * 10) << px << ", " << py;
    }
  EXPECT_GT(inside, 1000);
  // A pixel exactly on the rim (rho = R: offset (3, 4) at k = 1, R = 5) meets
  // the sphere in one point; just outside it misses.
  float h = -1.0f;
  ASSERT_TRUE(closeup_sphere_chord(float2(3.0f, 4.0f), 1.0f, 5.0f, &h));
  EXPECT_NEAR(h, 0.0, 1e-6);
  EXPECT_FALSE(closeup_sphere_chord(float2(3.0f, 4.0f), 1.0f, 4.999f, &h));
  // The centre sees the whole diameter.
  ASSERT_TRUE(closeup_sphere_chord(float2(0.0f, 0.0f), 1.0f, 5.0f, &h));
  EXPECT_NEAR(h, 5.0, kRel * 5);
}

}  // namespace
}  // namespace closeup
