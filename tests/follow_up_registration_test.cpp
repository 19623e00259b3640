// Registration of the follow-up phantom's CT to the baseline's, against the
// pose the follow-up was made with (follow_up.h), on a coarse phantom so
// the suite stays fast; bench/README.md has the full-size figures.
#include <gtest/gtest.h>

#include <cstdio>

#include "host/analysis/registration.h"
#include "host/io/transform_io.h"
#include "host/phantom/follow_up.h"
#include "host/phantom/phantom.h"
#include "tests/error_of.h"

namespace closeup {
namespace {

// The points the transform must carry right: the lesions of the baseline.
TransformDifference worst_difference(const glm::dmat4& found, const glm::dmat4& truth) {
  TransformDifference worst;
  for (const Lesion& l : phantom_lesions()) {
    const TransformDifference d = transform_difference(found, truth, l.center_mm);
    worst.rotation_deg = d.rotation_deg;
    worst.shift_mm = std::max(worst.shift_mm, d.shift_mm);
  }
  return worst;
}

struct Pair {
  Phantom baseline, follow_up;
};
const Pair& coarse_pair() {
  static const Pair p{make_phantom_study(follow_up_baseline_study(), 0.5), make_follow_up_phantom(0.5)};
  return p;
}

TEST(FollowUpRegistration, RigidRecoversTheKnownShiftAndTurn) {
  const Pair& p = coarse_pair();
  const FollowUpTruth truth = follow_up_truth();
  // Unregistered, the scans are far apart: the test can fail.
  const TransformDifference before = worst_difference(glm::dmat4(1.0), truth.follow_up_to_baseline);
  EXPECT_GT(before.shift_mm, 20.0);
  EXPECT_GT(before.rotation_deg, 4.0);
  const RegistrationResult r = register_ct(p.baseline.ct, p.follow_up.ct);
  std::printf("%s\n", registration_summary(r).c_str());
  const TransformDifference d = worst_difference(r.follow_up_to_baseline, truth.follow_up_to_baseline);
  std::printf("error at the lesions: %.3f mm, %.3f deg\n", d.shift_mm, d.rotation_deg);
  EXPECT_LT(d.shift_mm, 1.0);
  EXPECT_LT(d.rotation_deg, 0.5);
  EXPECT_LT(r.metric, 0.0);  // Mattes MI is reported negated: some information was shared
  EXPECT_GT(r.iterations, 0);
  // Rigid: the linear part is a rotation.
  const glm::dmat3 m(r.follow_up_to_baseline);
  EXPECT_NEAR(glm::determinant(m), 1.0, 1e-9);
  // Stored as an ITK transform file (as a session keeps it), it reads back
  // as the same registration, and as the follow-up CT's registration it
  // lines the vertebra up with the baseline's.
  const std::string tfm = testing::TempDir() + "/follow_up_to_baseline.tfm";
  save_itk_transform(r.follow_up_to_baseline, tfm);
  const glm::dmat4 back = load_transform(tfm);
  for (int c = 0; c < 4; ++c)
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(back[c][k], r.follow_up_to_baseline[c][k], 1e-9);
  Volume fu = p.follow_up.ct;
  fu.registration = back;
  const glm::dvec3 at = phantom_organ_center_mm("vertebra");
  auto hu = [&](const Volume& v) { return v.sample_index(glm::dvec3(v.world_to_voxel() * glm::dvec4(at, 1.0))); };
  EXPECT_NEAR(hu(fu), hu(p.baseline.ct), 80.0);   // marrow, 400 HU, both sides of the noise
  EXPECT_GT(std::fabs(hu(p.follow_up.ct) - hu(p.baseline.ct)), 150.0);  // unregistered: elsewhere
}

TEST(FollowUpRegistration, AffineStaysCloseToTheRigidTruth) {
  const Pair& p = coarse_pair();
  RegistrationOptions o;
  o.kind = RegistrationKind::Affine;
  const RegistrationResult r = register_ct(p.baseline.ct, p.follow_up.ct, o);
  std::printf("%s\n", registration_summary(r).c_str());
  const TransformDifference d = worst_difference(r.follow_up_to_baseline, follow_up_truth().follow_up_to_baseline);
  std::printf("error at the lesions: %.3f mm, %.3f deg\n", d.shift_mm, d.rotation_deg);
  EXPECT_LT(d.shift_mm, 2.0);
  EXPECT_LT(d.rotation_deg, 1.0);
  EXPECT_NEAR(glm::determinant(glm::dmat3(r.follow_up_to_baseline)), 1.0, 0.03);  // no scaling to find
}

TEST(FollowUpRegistration, AGivenStartIsUsed) {
  // Started at the truth, it stays there.
  const Pair& p = coarse_pair();
  RegistrationOptions o;
  o.initial = follow_up_truth().follow_up_to_baseline;
  o.levels = 1;
  const RegistrationResult r = register_ct(p.baseline.ct, p.follow_up.ct, o);
  const TransformDifference d = worst_difference(r.follow_up_to_baseline, follow_up_truth().follow_up_to_baseline);
  EXPECT_LT(d.shift_mm, 1.0);
  EXPECT_LT(d.rotation_deg, 0.5);
}

TEST(FollowUpRegistration, TransformDifferenceAgainstHandMadeTransforms) {
  const glm::dmat4 id(1.0);
  glm::dmat4 turn(1.0);  // 10 degrees about z, by hand
  const double c = std::cos(glm::radians(10.0)), s = std::sin(glm::radians(10.0));
  turn[0][0] = c, turn[0][1] = s, turn[1][0] = -s, turn[1][1] = c;
  const TransformDifference d = transform_difference(id, turn, {100, 0, 0});
  EXPECT_NEAR(d.rotation_deg, 10.0, 1e-9);
  EXPECT_NEAR(d.shift_mm, 2 * 100 * std::sin(glm::radians(5.0)), 1e-9);  // the chord
  glm::dmat4 shift(1.0);
  shift[3] = glm::dvec4(3, 4, 0, 1);
  EXPECT_NEAR(transform_difference(id, shift, {7, 8, 9}).shift_mm, 5.0, 1e-12);
  EXPECT_NEAR(transform_difference(id, shift, {7, 8, 9}).rotation_deg, 0.0, 1e-6);
}

TEST(FollowUpRegistration, BadInputIsOneClearError) {
  Volume air = coarse_pair().baseline.ct;
  std::fill(air.stored.begin(), air.stored.end(), uint16_t(0));  // the stored minimum: -1000 HU or lower
  air.value_offset = -1000;
  air.value_scale = 1;
  air.name = "air";
  EXPECT_NE(error_of([&] { register_ct(coarse_pair().baseline.ct, air); }).find("air holds no voxel above -500 HU"),
            std::string::npos);
  RegistrationOptions o;
  o.levels = 0;
  EXPECT_NE(error_of([&] { register_ct(air, air, o); }).find("bad options"), std::string::npos);
  EXPECT_NE(error_of([] { parse_registration_kind("elastic", "--registration"); }).find("expected rigid or affine"),
            std::string::npos);
}

}  // namespace
}  // namespace closeup
