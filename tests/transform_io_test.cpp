// Registration transforms: plain 4x4 files and ITK/Slicer transform files,
// with the direction (fixed -> moving, LPS) worked out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "host/core/error.h"
#include "host/io/transform_io.h"

namespace fs = std::filesystem;
using namespace closeup;

namespace {

constexpr double kPi = 3.14159265358979323846;

fs::path temp_path(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("closeup_transform_test_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d / name;
}

void write(const fs::path& p, const std::string& text) {
  std::ofstream f(p);
  f << text;
}

glm::dvec3 apply(const glm::dmat4& m, glm::dvec3 p) { return glm::dvec3(m * glm::dvec4(p, 1.0)); }

void expect_near(glm::dvec3 a, glm::dvec3 b, double tol, const std::string& what) {
  EXPECT_NEAR(a.x, b.x, tol) << what;
  EXPECT_NEAR(a.y, b.y, tol) << what;
  EXPECT_NEAR(a.z, b.z, tol) << what;
}

// The ITK map of the test: rotate 30 degrees about z around centre c, then
// translate by t, in LPS: y = R (x - c) + c + t.
const double kAngle = 30.0 * kPi / 180.0;
const glm::dvec3 kCentre(5.0, -7.0, 2.0), kShift(12.5, -3.25, 40.0);

glm::dvec3 itk_map_lps(glm::dvec3 x) {
  const double c = std::cos(kAngle), s = std::sin(kAngle);
  const glm::dvec3 d = x - kCentre;
  return glm::dvec3(c * d.x - s * d.y, s * d.x + c * d.y, d.z) + kCentre + kShift;
}

glm::dvec3 lps(glm::dvec3 ras) { return {-ras.x, -ras.y, ras.z}; }

// Checks that `registration` is the inverse of the ITK map in RAS: a
// reference point maps (ITK) to the moving volume's point, which
// registration maps back to the reference point.
void expect_inverse_of_itk_map(const glm::dmat4& registration) {
  for (const glm::dvec3 ref : {glm::dvec3(0.0), glm::dvec3(100, -50, 20), glm::dvec3(-30, 80, -120)}) {
    const glm::dvec3 moving_ras = lps(itk_map_lps(lps(ref)));  // lps() is its own inverse
    expect_near(apply(registration, moving_ras), ref, 1e-9, "round trip");
  }
}

}  // namespace

TEST(Transform, PlainMatrixIsTheRegistrationRowMajor) {
  const fs::path p = temp_path("plain.txt");
  write(p, "# volume world -> reference world\n1 0 0 10\n0 0 -1 20\n0, 1, 0, 30\n0 0 0 1\n");
  const glm::dmat4 m = load_transform(p.string());
  expect_near(apply(m, {0, 0, 0}), {10, 20, 30}, 1e-12, "origin");
  expect_near(apply(m, {1, 2, 3}), {11, 17, 32}, 1e-12, "point");
}

TEST(Transform, ItkAffineWithCentreIsInvertedAndConvertedToRas) {
  const double c = std::cos(kAngle), s = std::sin(kAngle);
  char text[512];
  std::snprintf(text, sizeof text,
                "#Insight Transform File V1.0\n#Transform 0\nTransform: AffineTransform_double_3_3\n"
                "Parameters: %.17g %.17g 0 %.17g %.17g 0 0 0 1 %.17g %.17g %.17g\n"
                "FixedParameters: %.17g %.17g %.17g\n",
                c, -s, s, c, kShift.x, kShift.y, kShift.z, kCentre.x, kCentre.y, kCentre.z);
  const fs::path p = temp_path("affine.tfm");
  write(p, text);
  expect_inverse_of_itk_map(load_transform(p.string()));
  // MatrixOffsetTransformBase uses the same parameters.
  std::string mo = text;
  mo.replace(mo.find("AffineTransform"), std::string("AffineTransform").size(), "MatrixOffsetTransformBase");
  expect_inverse_of_itk_map(parse_transform(mo, "mo.tfm"));
}

TEST(Transform, EulerAndVersorGiveTheSameRotation) {
  char euler[512], versor[512];
  std::snprintf(euler, sizeof euler,
                "#Insight Transform File V1.0\nTransform: Euler3DTransform_double_3_3\n"
                "Parameters: 0 0 %.17g %.17g %.17g %.17g\nFixedParameters: %.17g %.17g %.17g 0\n",
                kAngle, kShift.x, kShift.y, kShift.z, kCentre.x, kCentre.y, kCentre.z);
  expect_inverse_of_itk_map(parse_transform(euler, "euler.tfm"));
  // A rotation by a about z is the versor (0, 0, sin(a/2)).
  std::snprintf(versor, sizeof versor,
                "#Insight Transform File V1.0\nTransform: VersorRigid3DTransform_double_3_3\n"
                "Parameters: 0 0 %.17g %.17g %.17g %.17g\nFixedParameters: %.17g %.17g %.17g\n",
                std::sin(kAngle / 2), kShift.x, kShift.y, kShift.z, kCentre.x, kCentre.y, kCentre.z);
  expect_inverse_of_itk_map(parse_transform(versor, "versor.tfm"));
}

TEST(Transform, EulerAxisOrderMatchesItk) {
  // ITK default (ComputeZYX off): R = Rz Rx Ry. With angles (90, 90, 0) deg,
  // Ry maps +x to -z, then Rx maps -z to +y: x -> y. (ZYX order would give x -> -z.)
  const std::string t = "#Insight Transform File V1.0\nTransform: Euler3DTransform_double_3_3\n"
                        "Parameters: 1.5707963267948966 1.5707963267948966 0 0 0 0\nFixedParameters: 0 0 0\n";
  const glm::dmat4 itk = itk_transform_matrix("Euler3DTransform_double_3_3",
                                              {kPi / 2, kPi / 2, 0, 0, 0, 0}, {0, 0, 0}, "t");
  expect_near(apply(itk, {1, 0, 0}), {0, 1, 0}, 1e-12, "ZXY");
  const glm::dmat4 zyx = itk_transform_matrix("Euler3DTransform_double_3_3",
                                              {kPi / 2, kPi / 2, 0, 0, 0, 0}, {0, 0, 0, 1}, "t");
  expect_near(apply(zyx, {1, 0, 0}), {0, 0, -1}, 1e-12, "ZYX");
  EXPECT_NO_THROW(parse_transform(t, "e.tfm"));
}

TEST(Transform, CompositeAppliesTheLastTransformFirst) {
  // T = T0 * T1: scale by 2 after translating by (1, 0, 0): x -> 2 (x + 1).
  const std::string t =
      "#Insight Transform File V1.0\n#Transform 0\nTransform: CompositeTransform_double_3_3\n"
      "#Transform 1\nTransform: AffineTransform_double_3_3\nParameters: 2 0 0 0 2 0 0 0 2 0 0 0\nFixedParameters: 0 0 0\n"
      "#Transform 2\nTransform: TranslationTransform_double_3_3\nParameters: 1 0 0\nFixedParameters:\n";
  const glm::dmat4 reg = parse_transform(t, "c.tfm");
  // Reference RAS point q -> LPS (-q.x, -q.y, q.z) -> 2 (x + 1) -> RAS; registration inverts it.
  const glm::dvec3 q(3, 4, 5);
  const glm::dvec3 moving = lps(glm::dvec3(2 * (-q.x + 1), 2 * (-q.y), 2 * q.z));
  expect_near(apply(reg, moving), q, 1e-12, "composite");
}

TEST(Transform, SaveItkRoundTrips) {
  glm::dmat4 reg(1.0);
  reg = glm::dmat4(glm::dvec4(0.8, 0.6, 0, 0), glm::dvec4(-0.6, 0.8, 0, 0), glm::dvec4(0, 0, 1.1, 0),
                   glm::dvec4(-4, 9.5, 33, 1));
  const fs::path p = temp_path("saved.tfm");
  save_itk_transform(reg, p.string());
  const glm::dmat4 back = load_transform(p.string());
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) EXPECT_NEAR(back[c][r], reg[c][r], 1e-12) << c << "," << r;
}

TEST(Transform, ItkExampleIdentity) {
  const std::string p = "/usr/share/doc/insighttoolkit5-examples/examples/Data/IdentityTransform.tfm";
  ASSERT_TRUE(fs::exists(p)) << "install insighttoolkit5-examples (scripts/setup.sh)";
  const glm::dmat4 m = load_transform(p);
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) EXPECT_NEAR(m[c][r], c == r ? 1.0 : 0.0, 1e-15);
}

TEST(Transform, BadFilesGiveOneClearError) {
  struct Case {
    std::string text, expect;
  };
  const std::vector<Case> cases = {
      {"1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 1 1\n", "last row must be 0 0 0 1"},
      {"1 0 0 0 0 1 0 0 0 0 1 0 0 0 0\n", "holds 15 numbers"},
      {"1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1 5\n", "more than 16"},
      {"1 0 0 nan 0 1 0 0 0 0 1 0 0 0 0 1\n", "not finite"},
      {"1 0 0 0 0 0 0 0 0 0 1 0 0 0 0 1\n", "singular"},
      {"1 0 0 x 0 1 0 0 0 0 1 0 0 0 0 1\n", "not a number"},
      {"#Insight Transform File V1.0\nTransform: BSplineTransform_double_3_3\nParameters: 1 2 3\n", "non-linear"},
      {"#Insight Transform File V1.0\nTransform: AffineTransform_double_3_3\nParameters: 1 0 0 0 1 0 0 0 1\n",
       "needs 12 Parameters"},
      {"#Insight Transform File V1.0\nTransform: AffineTransform_double_2_2\nParameters: 1 0 0 1 0 0\n", "2D"},
      {"#Insight Transform File V1.0\nTransform: AffineTransform_double_3_3\nParameters: 0 0 0 0 0 0 0 0 0 0 0 0\n",
       "singular"},
      {"#Insight Transform File V1.0\nTransform: VersorRigid3DTransform_double_3_3\nParameters: 1 1 0 0 0 0\n",
       "longer than 1"},
      {"#Insight Transform File V1.0\nParameters: 1 0 0 0 1 0 0 0 1 0 0 0\n", "before any Transform"},
      {"#Insight Transform File V1.0\nBogus: 1\n", "unknown key"},
      {"#Insight Transform File V1.0\nTransform: TranslationTransform_double_3_3\nParameters: 1 0 0\n"
       "Transform: TranslationTransform_double_3_3\nParameters: 1 0 0\n",
       "ambiguous"},
  };
  for (const Case& c : cases) {
    try {
      parse_transform(c.text, "bad.tfm");
      ADD_FAILURE() << "no error for: " << c.expect;
    } catch (const Error& e) {
      const std::string w = e.what();
      EXPECT_EQ(w.rfind("bad.tfm", 0), 0u) << w;
      EXPECT_NE(w.find(c.expect), std::string::npos) << "expected '" << c.expect << "' in: " << w;
    }
  }
  EXPECT_THROW(load_transform("/nonexistent.tfm"), Error);
}
