// host/scene/transfer_function.h: the table through the control points, the
// opacity step correction and the prefix counts that transparent-brick
// skipping reads, against values computed here in double precision.
#include <gtest/gtest.h>

#include <cmath>

#include "host/core/error.h"
#include "host/scene/transfer_function.h"
#include "kernels/shared/params.h"

namespace closeup {
namespace {

// Entry i covers value lo + (hi - lo) i / 255; between control points the
// colour and opacity are linear in the value. Entries are floats: 1e-6.
TEST(TransferFunction, TableInterpolatesTheControlPoints) {
  // Given out of order: the table sorts by value.
  const TfTable t = make_tf_table({{200, 1.0f, 1.0f, 1.0f, 0.5f}, {-100, 0.0f, 0.2f, 0.4f, 0.0f}, {50, 0.5f, 0.0f, 1.0f, 1.0f}});
  ASSERT_EQ(t.entries.size(), size_t(CU_TF_ENTRIES));
  EXPECT_EQ(t.lo, -100.0f);
  EXPECT_EQ(t.hi, 200.0f);
  for (int i = 0; i < CU_TF_ENTRIES; ++i) {
    const double v = -100.0 + 300.0 * i / (CU_TF_ENTRIES - 1);
    glm::dvec4 want;
    if (v <= 50) {
      const double w = (v + 100) / 150;
      want = glm::dvec4(0.0, 0.2, 0.4, 0.0) * (1 - w) + glm::dvec4(0.5, 0.0, 1.0, 1.0) * w;
    } else {
      const double w = (v - 50) / 150;
      want = glm::dvec4(0.5, 0.0, 1.0, 1.0) * (1 - w) + glm::dvec4(1.0, 1.0, 1.0, 0.5) * w;
    }
    const glm::dvec4 got(t.entries[size_t(i)]);
    EXPECT_NEAR(glm::length(got - want), 0.0, 1e-6) << "entry " << i;
  }
}

TEST(TransferFunction, OnePointIsConstantAndNoPointIsAnError) {
  const TfTable t = make_tf_table({{7, 0.25f, 0.5f, 0.75f, 0.3f}});
  EXPECT_GT(t.hi, t.lo);  // a non-empty range, so lookups stay finite
  for (const glm::vec4& e : t.entries) EXPECT_NEAR(glm::length(glm::dvec4(e) - glm::dvec4(0.25, 0.5, 0.75, 0.3)), 0.0, 1e-7);
  EXPECT_THROW(make_tf_table({}), Error);
}

TEST(TransferFunction, OpacityIsClampedToOne) {
  const TfTable t = make_tf_table({{0, 1, 1, 1, 0.0f}, {1, 1, 1, 1, 3.0f}});
  for (const glm::vec4& e : t.entries) {
    EXPECT_GE(e.w, 0.0f);
    EXPECT_LE(e.w, 1.0f);
  }
  EXPECT_EQ(t.entries.back().w, 1.0f);
}

// Opacity per mm a becomes 1 - (1 - a)^dt for a step of dt mm; colours stay.
// Float pow against double: 2e-6 absolute.
TEST(TransferFunction, StepCorrectionMatchesDoublePrecision) {
  const TfTable t = make_tf_table({{0, 0.1f, 0.2f, 0.3f, 0.0f}, {100, 0.9f, 0.8f, 0.7f, 1.0f}});
  for (double dt : {0.1, 0.5, 1.0, 2.7}) {
    const std::vector<glm::vec4> c = step_corrected(t, dt);
    ASSERT_EQ(c.size(), t.entries.size());
    for (size_t i = 0; i < c.size(); ++i) {
      const double a = t.entries[i].w;
      const double want = a >= 1 ? 1.0 : 1.0 - std::pow(1.0 - a, dt);
      EXPECT_NEAR(c[i].w, want, 2e-6) << "dt " << dt << " entry " << i;
      EXPECT_EQ(c[i].x, t.entries[i].x);  // colours are copied, not recomputed
    }
  }
  // dt = 1 mm is the table itself; a = 0 stays transparent at any step.
  const std::vector<glm::vec4> one = step_corrected(t, 1.0);
  for (size_t i = 0; i < one.size(); ++i) EXPECT_NEAR(one[i].w, t.entries[i].w, 1e-6);
  EXPECT_EQ(step_corrected(t, 3.0).front().w, 0.0f);
}

// prefix[i] counts the entries before i with non-zero opacity, so a brick
// whose values map to entries [a, b] is transparent when
// prefix[b + 1] == prefix[a]. Transparent up to value 50 of 0..100: entry i
// (value 100 i / 255) is transparent for i <= 127 (49.8) and opaque from 128
// (50.2) on.
TEST(TransferFunction, PrefixCountsTheVisibleEntries) {
  const TfTable t = make_tf_table({{0, 1, 1, 1, 0.0f}, {50, 1, 1, 1, 0.0f}, {100, 1, 1, 1, 1.0f}});
  ASSERT_EQ(t.prefix.size(), size_t(CU_TF_ENTRIES + 1));
  for (int i = 0; i <= CU_TF_ENTRIES; ++i) EXPECT_EQ(t.prefix[size_t(i)], float(std::max(0, i - 128))) << i;
}

// The variation prefix (the adaptive step's measure) on a table that is
// transparent up to value 50, then a grey ramp whose opacity rises from 0
// to 1 (straight colour 0.5): the interpolated premultiplied grey 0.5 a
// changes by half as much as the opacity, so each interval adds its
// opacity change and v[i] sums to entry i's opacity: 0 over the
// transparent entries (up to 127, value 49.8), the last value repeated.
TEST(TransferFunction, VariationPrefixBoundsTheChangeOverEntries) {
  const TfTable t = make_tf_table({{0, 0.5f, 0.5f, 0.5f, 0.0f}, {50, 0.5f, 0.5f, 0.5f, 0.0f}, {100, 0.5f, 0.5f, 0.5f, 1.0f}});
  const std::vector<float> v = variation_prefix(t.entries);
  ASSERT_EQ(v.size(), size_t(CU_TF_ENTRIES + 1));
  for (int i = 0; i <= 127; ++i) EXPECT_EQ(v[size_t(i)], 0.0f) << i;
  for (int i = 128; i < CU_TF_ENTRIES; ++i) EXPECT_NEAR(v[size_t(i)], t.entries[size_t(i)].w, 1e-5) << i;
  EXPECT_EQ(v[CU_TF_ENTRIES], v[CU_TF_ENTRIES - 1]);
  EXPECT_NEAR(v[CU_TF_ENTRIES], 1.0, 1e-5);
}

}  // namespace
}  // namespace closeup
