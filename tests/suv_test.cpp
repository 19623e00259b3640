// A PET re-expressed in SUV (host/io/suv.h express_in_suv): every value is
// the Bq/ml value times the SUV factor, exactly as the double arithmetic
// gives it (only the scale and offset change); other volumes are left as
// they are; a NIfTI written from the SUV volume reads back in SUV. Every
// vendor case of tests/pet_vendor_cases.h, written as a series and loaded,
// within 0.5% of the SUV its formula gives; SUL and SUVbsa against values
// worked out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <vector>

#include <unistd.h>

#include "host/core/error.h"
#include "host/io/dicom/series.h"
#include "host/io/nifti_io.h"
#include "host/io/suv.h"
#include "host/io/volume_io.h"
#include "host/scene/session.h"
#include "tests/error_of.h"
#include "tests/pet_vendor_cases.h"
#include "tests/warning_capture.h"

namespace closeup {
namespace {

namespace fs = std::filesystem;

Volume pet_bqml(double factor) {
  std::vector<float> raw(4 * 3 * 2);
  for (size_t i = 0; i < raw.size(); ++i) raw[i] = 1000.0f + 250.5f * float(i);
  Volume v = make_volume("pet", Modality::PT, {4, 3, 2}, glm::dmat4(2.0), raw.data());
  v.units = "Bq/ml";
  v.suv_factor = factor;
  return v;
}

}  // namespace

TEST(Suv, ExpressInSuvScalesEveryValue) {
  const double f = 72500.0 / 2.5e8;
  const Volume before = pet_bqml(f);
  Volume v = before;
  ASSERT_TRUE(express_in_suv(v));
  EXPECT_EQ(v.units, "SUVbw");
  EXPECT_EQ(v.suv_factor, 1.0);
  EXPECT_EQ(v.stored, before.stored);  // the device data and bricks stay
  for (size_t i = 0; i < v.voxel_count(); ++i) EXPECT_NEAR(v.value(i), before.value(i) * f, 1e-12 * before.value(i));
  EXPECT_EQ(value_units(v), "SUVbw");
  // Once is enough: a second call changes nothing.
  const Volume once = v;
  EXPECT_FALSE(express_in_suv(v));
  EXPECT_EQ(v.value_scale, once.value_scale);
  // No factor, or not a PET: left alone.
  Volume none = pet_bqml(0.0);
  EXPECT_FALSE(express_in_suv(none));
  EXPECT_EQ(none.units, "Bq/ml");
  EXPECT_EQ(value_units(none), "Bq/ml");
  Volume ct = pet_bqml(f);
  ct.modality = Modality::CT;
  EXPECT_FALSE(express_in_suv(ct));
  EXPECT_EQ(ct.value_scale, before.value_scale);
}

TEST(Suv, NiftiOfAnSuvVolumeReadsBackInSuv) {
  Volume v = pet_bqml(72500.0 / 2.5e8);
  ASSERT_TRUE(express_in_suv(v));
  const fs::path p = fs::path(::testing::TempDir()) / ("suv_test_" + std::to_string(::getpid()) + ".nii");
  save_nifti(v, p.string());
  Volume back = load_nifti(p.string(), "pet");
  fs::remove(p);
  EXPECT_EQ(back.modality, Modality::PT);
  EXPECT_EQ(back.units, "SUVbw");
  EXPECT_EQ(back.suv_factor, 1.0);
  EXPECT_FALSE(express_in_suv(back));  // already SUV: not scaled twice
  for (size_t i = 0; i < v.voxel_count(); ++i) EXPECT_NEAR(back.value(i), v.value(i), 1e-6 * v.value(i));
}

namespace {

using closeup_test::PetCase;

const std::vector<PetCase>& cases() {
  static const std::vector<PetCase> c = closeup_test::pet_vendor_cases();
  return c;
}

fs::path case_dir(const std::string& name) {
  const fs::path d = fs::path(::testing::TempDir()) / ("suv_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  return d;
}

class VendorCase : public ::testing::TestWithParam<size_t> {};

}  // namespace

TEST_P(VendorCase, SuvWithinHalfAPercentOfItsFormula) {
  const PetCase& c = cases()[GetParam()];
  SCOPED_TRACE(c.what);
  const fs::path dir = case_dir(c.name);
  closeup_test::write_pet_case(dir, c);
  WarningCapture wc;
  Volume v = load_volume(dir.string(), "pet");
  if (c.warning.empty()) EXPECT_TRUE(g_warnings.empty()) << wc.all();
  else EXPECT_TRUE(wc.has(c.warning)) << wc.all();
  const std::vector<SeriesInfo> listed = list_series(dir.string());
  ASSERT_EQ(listed.size(), 1u);
  const SuvDerivation& d = listed[0].suv;
  EXPECT_NE(d.reference_tag.find(c.reference), std::string::npos) << d.reference_tag;
  if (c.suv_per_value.empty()) {
    EXPECT_EQ(v.suv_factor, 0.0);
    EXPECT_NE(v.suv_problem.find(c.problem), std::string::npos) << v.suv_problem;
    EXPECT_FALSE(express_in_suv(v));
    return;
  }
  EXPECT_TRUE(v.suv_problem.empty()) << v.suv_problem;
  express_in_suv(v);
  ASSERT_EQ(v.units, "SUVbw");
  double worst = 0;
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < v.dims.y; ++j)
      for (int i = 0; i < v.dims.x; ++i) {
        const double want = closeup_test::pattern(k, i, j) * c.slices[size_t(k)].slope * c.suv_per_value[size_t(k)];
        worst = std::max(worst, std::fabs(v.value(i, j, k) / want - 1.0));
      }
  EXPECT_LE(worst, 0.005);
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Cases, VendorCase, ::testing::Range(size_t(0), cases().size()),
                         [](const ::testing::TestParamInfo<size_t>& i) { return cases()[i.param].name; });

TEST(Suv, LeanBodyMassAndBodySurfaceAreaByHand) {
  // 75 kg, 1.85 m, male: BMI 21.914; Janmahasatian 9270 x 75 / (6680 + 216 x 21.914) = 60.92 kg;
  // James 1.10 x 75 - 128 x (75 / 185)^2 = 61.46 kg; Du Bois 0.007184 x 75^0.425 x 185^0.725 = 1.981 m^2.
  EXPECT_NEAR(lean_body_mass_kg(75, 1.85, 'M'), 60.92, 0.005);
  EXPECT_NEAR(lean_body_mass_kg(75, 1.85, 'M', LbmFormula::James), 61.46, 0.005);
  EXPECT_NEAR(body_surface_area_m2(75, 1.85), 1.981, 0.0005);
  // Female, 60 kg, 1.65 m: BMI 22.039; 9270 x 60 / (8780 + 244 x 22.039) = 39.29 kg.
  EXPECT_NEAR(lean_body_mass_kg(60, 1.65, 'F'), 39.29, 0.005);
}

TEST(Suv, SulAndSuvBsaOfALoadedSeries) {
  const PetCase& c = cases().front();  // bqml_start: 72.5 kg, 1.85 m, male
  const fs::path dir = case_dir("sul");
  closeup_test::write_pet_case(dir, c);
  const Volume bq = load_volume(dir.string(), "pet");
  const double bmi = 72.5 / (1.85 * 1.85), lbm = 9270.0 * 72.5 / (6680.0 + 216.0 * bmi);
  const double bsa_cm2 = 0.007184 * std::pow(72.5, 0.425) * std::pow(185.0, 0.725) * 1e4;
  for (const char* kind : {"bw", "lbm", "bsa"}) {
    SCOPED_TRACE(kind);
    Volume v = bq;
    ASSERT_TRUE(express_in_suv(v, parse_suv_choice(kind, "--suv")));
    const double to = std::string(kind) == "lbm" ? lbm / 72.5 : std::string(kind) == "bsa" ? bsa_cm2 / 72500.0 : 1.0;
    EXPECT_EQ(v.units, std::string(kind) == "lbm" ? "SUL" : std::string(kind) == "bsa" ? "SUVbsa" : "SUVbw");
    for (size_t i = 0; i < v.voxel_count(); i += 7)
      EXPECT_NEAR(v.value(i), bq.value(i) * c.suv_per_value[i / 20] * to, 1e-9 * v.value(i));
  }
  // Without PatientSize or PatientSex: one error naming the tag.
  Volume no_size = bq;
  no_size.patient.size_m = 0;
  EXPECT_EQ(error_of([&] { express_in_suv(no_size, parse_suv_choice("lbm", "--suv")); }),
            "SUL of PET 'pet': PatientSize (0010,1020) missing");
  Volume no_sex = bq;
  no_sex.patient.sex = 0;
  EXPECT_EQ(error_of([&] { express_in_suv(no_sex, parse_suv_choice("lbm-james", "--suv")); }),
            "SUL of PET 'pet': PatientSex (0010,0040) missing (M or F)");
  EXPECT_EQ(error_of([] { parse_suv_choice("lean", "--suv"); }), "--suv 'lean' must be bw, lbm, lbm-james or bsa");
  fs::remove_all(dir);
}

TEST(Suv, SessionKeyChoosesTheSuvAndRoundTrips) {
  const std::string text = R"({"closeup_session": 1, "suv": "lbm-james",
    "volumes": [{"name": "PET", "path": "pet.nii", "modality": "PT"}]})";
  const Scene s = parse_session(text, "", "s.json", false);
  EXPECT_EQ(s.suv, "lbm-james");
  EXPECT_EQ(parse_session(session_to_json(s, ""), "", "s.json", false).suv, "lbm-james");
  const Scene d = parse_session(R"({"closeup_session": 1, "volumes": [{"name": "PET", "path": "pet.nii", "modality": "PT"}]})", "",
                                "s.json", false);
  EXPECT_EQ(d.suv, "bw");
  EXPECT_EQ(session_to_json(d, "").find("\"suv\""), std::string::npos);  // the default is not written
  std::string bad = text;
  bad.replace(bad.find("lbm-james"), 9, "lean");
  EXPECT_EQ(error_of([&] { parse_session(bad, "", "s.json", false); }),
            "s.json: suv 'lean' must be bw, lbm, lbm-james or bsa");
}

}  // namespace closeup
