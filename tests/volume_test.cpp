// Volumes: 16-bit storage (exact for integer sources, bounded quantisation
// for the others), the brick min/max grid with its apron, world bounds and
// the double-precision trilinear sampler.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "host/core/error.h"
#include "host/core/volume.h"

namespace closeup {
namespace {

TEST(Volume, IntegerSourcesAreStoredExactly) {
  std::vector<int16_t> raw = {-1024, -1000, 0, 40, 3071, 12, -5, 7};
  const Volume v = make_volume<int16_t>("ct", Modality::CT, {2, 2, 2}, glm::dmat4(1.0), raw.data(), 1.0, 0.0);
  for (size_t i = 0; i < raw.size(); ++i) EXPECT_DOUBLE_EQ(v.value(i), raw[i]);
  // Slope and intercept (and a negative slope) keep exactness.
  const Volume w = make_volume<int16_t>("s", Modality::CT, {2, 2, 2}, glm::dmat4(1.0), raw.data(), -0.5, 10.0);
  for (size_t i = 0; i < raw.size(); ++i) EXPECT_NEAR(w.value(i), -0.5 * raw[i] + 10.0, 1e-12);
  EXPECT_GT(w.value_scale, 0.0);
}

TEST(Volume, IntegerVoxelsWhosePhysicalValueOverflowsAreIgnored) {
  // Integer sources take their range in their own type; a voxel whose
  // physical value is not finite (slope * raw overflows) is still left out
  // of it, as a NaN of a float source is.
  std::vector<int32_t> raw = {0, 0, 0, 0, 0, 0, 0, 1000000000};
  const Volume v = make_volume<int32_t>("i", Modality::Other, {2, 2, 2}, glm::dmat4(1.0), raw.data(), 1e300, 0.0);
  EXPECT_EQ(v.nonfinite_voxels, 1u);
  for (size_t i = 0; i + 1 < raw.size(); ++i) EXPECT_DOUBLE_EQ(v.value(i), 0.0);
  // A range that needs more than 16 bits is quantised from the same range.
  std::vector<uint32_t> wide = {0, 70000, 140000, 35000, 1, 2, 3, 4};
  const Volume w = make_volume<uint32_t>("w", Modality::Other, {2, 2, 2}, glm::dmat4(1.0), wide.data(), 1.0, 0.0);
  EXPECT_DOUBLE_EQ(w.value_offset, 0.0);
  EXPECT_DOUBLE_EQ(w.value_scale, 140000.0 / 65535.0);
  for (size_t i = 0; i < wide.size(); ++i) EXPECT_NEAR(w.value(i), double(wide[i]), 0.5 * w.value_scale);
}

TEST(Volume, FloatSourcesAreQuantisedWithinHalfAStep) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-3.0f, 250.0f);
  std::vector<float> raw(9 * 7 * 5);
  for (float& x : raw) x = u(rng);
  const Volume v = make_volume<float>("pet", Modality::PT, {9, 7, 5}, glm::dmat4(1.0), raw.data());
  const double step = (v.max_value() - v.min_value()) / 65535.0;
  for (size_t i = 0; i < raw.size(); ++i) EXPECT_LE(std::fabs(v.value(i) - raw[i]), 0.5 * step + 1e-9) << i;
}

// Every trilinear sample whose cell lies in a brick is bounded by the
// brick's min and max: that is what makes skipping exact.
TEST(Volume, BrickGridBoundsEverySampleOfItsCells) {
  const glm::ivec3 n(37, 20, 18);
  std::vector<float> raw(size_t(n.x) * n.y * n.z);
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (float& x : raw) x = u(rng) < 0.02f ? 100.0f * u(rng) : 0.0f;
  const Volume v = make_volume<float>("b", Modality::Other, n, glm::dmat4(1.0), raw.data());
  EXPECT_EQ(v.bricks.dims, glm::ivec3(3, 2, 2));
  std::uniform_real_distribution<double> px(-0.5, n.x - 0.5), py(-0.5, n.y - 0.5), pz(-0.5, n.z - 0.5);
  for (int i = 0; i < 20000; ++i) {
    const glm::dvec3 p(px(rng), py(rng), pz(rng));
    const glm::dvec3 q = glm::clamp(p, glm::dvec3(0), glm::dvec3(n - 1));
    const glm::ivec3 b = glm::ivec3(glm::floor(q)) / kBrickSize;
    const size_t bi = (size_t(b.z) * v.bricks.dims.y + b.y) * v.bricks.dims.x + b.x;
    const double s = v.sample_index(p);
    EXPECT_LE(s, v.physical(v.bricks.max[bi]) + 1e-9);
    EXPECT_GE(s, v.physical(v.bricks.min[bi]) - 1e-9);
  }
}

TEST(Volume, WorldBoundsAndSpacingFollowTheAffine) {
  glm::dmat4 a(1.0);
  a[0] = glm::dvec4(0, 2, 0, 0);   // i along +y, 2 mm
  a[1] = glm::dvec4(-3, 0, 0, 0);  // j along -x, 3 mm
  a[2] = glm::dvec4(0, 0, 1.5, 0);
  a[3] = glm::dvec4(10, 20, 30, 1);
  std::vector<uint8_t> raw(4 * 5 * 6, 1);
  const Volume v = make_volume<uint8_t>("a", Modality::Other, {4, 5, 6}, a, raw.data());
  EXPECT_NEAR(v.spacing().x, 2.0, 1e-12);
  EXPECT_NEAR(v.spacing().y, 3.0, 1e-12);
  EXPECT_NEAR(v.min_spacing(), 1.5, 1e-12);
  const Box3 b = v.world_bounds();
  EXPECT_NEAR(b.lo.x, 10 - 3 * 4.5, 1e-12);
  EXPECT_NEAR(b.hi.x, 10 + 3 * 0.5, 1e-12);
  EXPECT_NEAR(b.lo.y, 20 - 2 * 0.5, 1e-12);
  EXPECT_NEAR(b.hi.y, 20 + 2 * 3.5, 1e-12);
  EXPECT_NEAR(b.hi.z, 30 + 1.5 * 5.5, 1e-12);
}

TEST(Volume, TrilinearSamplingIsExactForLinearFunctionsAndClampsAtEdges) {
  const glm::ivec3 n(5, 4, 3);
  std::vector<double> raw(size_t(n.x) * n.y * n.z);
  for (int k = 0; k < n.z; ++k)
    for (int j = 0; j < n.y; ++j)
      for (int i = 0; i < n.x; ++i) raw[(size_t(k) * n.y + j) * n.x + i] = 2.0 * i - 3.0 * j + 5.0 * k;
  const Volume v = make_volume<double>("lin", Modality::Other, n, glm::dmat4(1.0), raw.data());
  const double step = (v.max_value() - v.min_value()) / 65535.0;
  EXPECT_NEAR(v.sample_index({1.25, 2.5, 0.75}), 2.5 - 7.5 + 3.75, step);
  // Clamped: beyond the last voxel centre the edge value holds.
  EXPECT_NEAR(v.sample_index({4.4, 0.0, 0.0}), 8.0, step);
  EXPECT_NEAR(v.sample_index({-0.4, -0.4, -0.4}), 0.0, step);
}

TEST(Volume, BadGeometryIsAnError) {
  std::vector<uint8_t> raw(8, 0);
  EXPECT_THROW(make_volume<uint8_t>("z", Modality::Other, {0, 2, 2}, glm::dmat4(1.0), raw.data()), Error);
  glm::dmat4 singular(1.0);
  singular[2] = glm::dvec4(0.0);
  EXPECT_THROW(make_volume<uint8_t>("s", Modality::Other, {2, 2, 2}, singular, raw.data()), Error);
  glm::dmat4 nan_affine(1.0);
  nan_affine[3][0] = NAN;
  EXPECT_THROW(make_volume<uint8_t>("n", Modality::Other, {2, 2, 2}, nan_affine, raw.data()), Error);
  EXPECT_THROW(validate_geometry("huge", {100000, 100000, 1000}, glm::dmat4(1.0)), Error);
}

}  // namespace
}  // namespace closeup
