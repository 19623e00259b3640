// The response (response.h): the PERCIST rules on hand-made figures, the
// borderline 30% and 0.8 SUL cases included, and the whole assessment on
// the follow-up phantom at full size against its truth table (follow_up.h).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <sstream>

#include "host/analysis/response.h"
#include "host/io/suv.h"
#include "host/phantom/follow_up.h"
#include "host/phantom/phantom.h"
#include "tests/error_of.h"

namespace closeup {
namespace {

TEST(Percist, RulesAtTheirBorders) {
  const double liver = 1.5;
  // A fall of exactly 30% with exactly 0.8 SUL or more is PMR; less is SMD.
  EXPECT_EQ(percist_category(10.0, 7.0, liver, false), Percist::PMR);
  EXPECT_EQ(percist_category(10.0, 7.01, liver, false), Percist::SMD);
  EXPECT_EQ(percist_category(4.0, 2.8, liver, false), Percist::PMR);   // -30%, -1.2
  EXPECT_EQ(percist_category(2.0, 1.6, 1.0, false), Percist::SMD);     // -20%: not 30%
  // 30% and more, but an absolute fall under 0.8 SUL: SMD.
  EXPECT_EQ(percist_category(2.5, 1.71, 1.0, false), Percist::SMD);    // -31.6%, -0.79
  EXPECT_EQ(percist_category(2.5, 1.7, 1.0, false), Percist::PMR);     // -32%, exactly -0.8
  // A rise must exceed both 30% and 0.8 SUL: exactly 30% or 0.8 is SMD.
  EXPECT_EQ(percist_category(10.0, 13.0, liver, false), Percist::SMD);
  EXPECT_EQ(percist_category(10.0, 13.01, liver, false), Percist::PMD);
  EXPECT_EQ(percist_category(2.0, 2.8, liver, false), Percist::SMD);   // +40%, exactly +0.8
  EXPECT_EQ(percist_category(2.0, 2.81, liver, false), Percist::PMD);
  EXPECT_EQ(percist_category(5.0, 6.4, liver, false), Percist::SMD);   // +1.4 but +28%
  // Uptake at or below the liver's mean: CMR; a new lesion: PMD.
  EXPECT_EQ(percist_category(6.0, 1.5, liver, false), Percist::CMR);
  EXPECT_EQ(percist_category(6.0, 1.51, liver, false), Percist::PMR);
  EXPECT_EQ(percist_category(0.0, 3.0, liver, true), Percist::PMD);
}

LesionResponse lesion(int id, LesionStatus s, double b, double f, Percist p, bool measurable = true) {
  LesionResponse l;
  l.id = id;
  l.status = s;
  l.measurable = measurable;
  l.baseline.present = s != LesionStatus::New;
  l.baseline.suvpeak = b;
  l.follow_up.present = s != LesionStatus::Gone;
  l.follow_up.suvpeak = f;
  l.category = p;
  return l;
}

ResponseResult table(std::vector<LesionResponse> lesions, double hottest_b, double hottest_f) {
  ResponseResult r;
  r.lesions = std::move(lesions);
  r.baseline_hottest_peak = hottest_b;
  r.follow_up_hottest_peak = hottest_f;
  return r;
}

TEST(Percist, PatientByTheHottestLesions) {
  // The hottest baseline lesion (10) halves, another (4) more than doubles
  // to become the hottest (9): each lesion has its category, the patient
  // compares 10 with 9 (-10%): SMD.
  EXPECT_EQ(percist_patient_category(table({lesion(1, LesionStatus::Matched, 10, 5, Percist::PMR),
                                            lesion(2, LesionStatus::Matched, 4, 9, Percist::PMD)},
                                           10, 9)),
            Percist::SMD);
  // The hottest falls from 10 to 7 (exactly 30%, 3 SUL): PMR.
  EXPECT_EQ(percist_patient_category(table({lesion(1, LesionStatus::Matched, 10, 7, Percist::PMR),
                                            lesion(2, LesionStatus::Matched, 3, 2.9, Percist::SMD)},
                                           10, 7)),
            Percist::PMR);
  // Hottest 3.0 -> 3.9 is +30% exactly (0.9 SUL): SMD; 3.0 -> 3.91: PMD.
  EXPECT_EQ(percist_patient_category(table({lesion(1, LesionStatus::Matched, 3, 3.9, Percist::SMD)}, 3, 3.9)),
            Percist::SMD);
  EXPECT_EQ(percist_patient_category(table({lesion(1, LesionStatus::Matched, 3, 3.91, Percist::PMD)}, 3, 3.91)),
            Percist::PMD);
  // Every measurable lesion resolved: CMR; one left: the hottest rule.
  EXPECT_EQ(percist_patient_category(table({lesion(1, LesionStatus::Gone, 8, 1.0, Percist::CMR),
                                            lesion(2, LesionStatus::Gone, 5, 1.1, Percist::CMR),
                                            lesion(3, LesionStatus::Matched, 1.9, 1.9, Percist::SMD, false)},
                                           8, 1.9)),
            Percist::CMR);
  EXPECT_EQ(percist_patient_category(table({lesion(1, LesionStatus::Gone, 8, 1.0, Percist::CMR),
                                            lesion(2, LesionStatus::Matched, 5, 3.0, Percist::PMR)},
                                           8, 3.0)),
            Percist::PMR);
  // A new lesion is PMD whatever the others do.
  EXPECT_EQ(percist_patient_category(table({lesion(1, LesionStatus::Gone, 8, 1.0, Percist::CMR),
                                            lesion(2, LesionStatus::New, 0, 2.6, Percist::PMD)},
                                           8, 2.6)),
            Percist::PMD);
  // No measurable baseline lesion: not evaluable.
  EXPECT_EQ(percist_patient_category(table({lesion(1, LesionStatus::Matched, 1.9, 2.0, Percist::SMD, false)}, 0, 2.0)),
            Percist::NE);
}

// The full-size pair (the coarse one's PET voxels, 7.8 mm, blur lesions
// into the kidneys' and the brain's uptake).
struct Pair {
  Phantom baseline, follow_up;
};
const Pair& pair() {
  static const Pair p{make_phantom_study(follow_up_baseline_study(), 1.0), make_follow_up_phantom(1.0)};
  return p;
}
const ResponseResult& phantom_response() {
  static const ResponseResult r =
      assess_response(pair().baseline.pet, pair().follow_up.pet, follow_up_truth().follow_up_to_baseline);
  return r;
}

// The response's lesion at a truth lesion: the nearest maximum within 8 mm
// of its centre (baseline's for lesions there at baseline, else the
// follow-up's).
const LesionResponse* find(const ResponseResult& r, const FollowUpLesion& t) {
  const LesionResponse* best = nullptr;
  double best_d = 8.0;
  for (const LesionResponse& l : r.lesions) {
    const double d = t.at_baseline ? (l.status == LesionStatus::New ? 1e9 : glm::length(l.baseline.at_mm - t.baseline_mm))
                                   : glm::length(l.follow_up.at_mm - t.follow_up_mm);
    if (d < best_d) best_d = d, best = &l;
  }
  return best;
}

TEST(Response, PhantomAgainstItsTruth) {
  const FollowUpTruth t = follow_up_truth();
  const ResponseResult& r = phantom_response();
  std::printf("%s", response_table(r).c_str());
  EXPECT_EQ(r.units, "SUL");
  EXPECT_EQ(r.lesions.size(), t.lesions.size());  // nothing else is taken for a lesion
  for (const FollowUpLesion& tl : t.lesions) {
    SCOPED_TRACE(tl.name);
    const LesionResponse* l = find(r, tl);
    ASSERT_NE(l, nullptr);
    const LesionStatus status = tl.change == "gone" ? LesionStatus::Gone
                              : tl.change == "new"  ? LesionStatus::New : LesionStatus::Matched;
    EXPECT_EQ(l->status, status);
    EXPECT_EQ(percist_name(l->category), tl.expected_category);
    if (std::isfinite(tl.expected_peak_change_pct)) {
      EXPECT_NEAR(l->suvpeak_change_pct, tl.expected_peak_change_pct, tl.peak_change_tolerance_pct);
    }
    if (status == LesionStatus::Matched) { EXPECT_LT(l->match_distance_mm, 6.0); }  // a PET voxel and a half
    if (tl.change == "grown") { EXPECT_GT(l->mtv_change_pct, 50.0); }  // 12 -> 15 mm: the volume nearly doubles
    if (tl.change == "gone") { EXPECT_EQ(l->mtv_change_pct, -100.0); }
  }
  EXPECT_EQ(percist_name(r.patient), t.expected_patient_category);
}

TEST(Response, EachScanReadWithItsOwnSuvTags) {
  // The same liver (SUVbw 2.0) read in SUL through each scan's own weight,
  // dose and decay: the means differ by the lean-body-mass ratio only.
  const ResponseResult& r = phantom_response();
  const FollowUpTruth t = follow_up_truth();
  const double ratio = (lean_body_mass_kg(t.follow_up_weight_kg, 1.78, 'M') / t.follow_up_weight_kg) /
                       (lean_body_mass_kg(t.baseline_weight_kg, 1.78, 'M') / t.baseline_weight_kg);
  EXPECT_NEAR(r.follow_up_liver.mean / r.baseline_liver.mean, ratio, 0.03);
  EXPECT_NEAR(r.baseline_liver.mean, 2.0 * lean_body_mass_kg(75, 1.78, 'M') / 75, 0.1);
  EXPECT_NE(pair().baseline.pet.suv_factor, pair().follow_up.pet.suv_factor);
  // Forced to SUVbw both read the liver at about 2.0.
  ResponseOptions o;
  o.force_suvbw = true;
  const ResponseResult bw = assess_response(pair().baseline.pet, pair().follow_up.pet, t.follow_up_to_baseline, o);
  EXPECT_EQ(bw.units, "SUVbw");
  EXPECT_NEAR(bw.baseline_liver.mean, 2.0, 0.1);
  EXPECT_NEAR(bw.follow_up_liver.mean, 2.0, 0.1);
}

TEST(Response, CsvHasItsDocumentedHeaderAndOneRowPerLesion) {
  const ResponseResult& r = phantom_response();
  std::istringstream in(response_csv(r));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line,
            "lesion,status,measurable,baseline_suvmax,baseline_suvpeak,baseline_mtv_ml,baseline_tlg,"
            "follow_up_suvmax,follow_up_suvpeak,follow_up_mtv_ml,follow_up_tlg,"
            "suvmax_change_pct,suvpeak_change_pct,mtv_change_pct,tlg_change_pct,"
            "baseline_x_mm,baseline_y_mm,baseline_z_mm,follow_up_x_mm,follow_up_y_mm,follow_up_z_mm,percist,units");
  std::vector<std::string> rows;
  while (std::getline(in, line)) rows.push_back(line);
  ASSERT_EQ(rows.size(), r.lesions.size() + 1);
  for (const std::string& row : rows) EXPECT_EQ(std::count(row.begin(), row.end(), ','), 22) << row;
  EXPECT_EQ(rows.back().rfind("patient,", 0), 0u);
  EXPECT_NE(rows.back().find(",PMD,SUL"), std::string::npos);
  for (size_t i = 0; i < r.lesions.size(); ++i)
    if (r.lesions[i].status == LesionStatus::New) {  // no baseline figures: empty fields
      EXPECT_EQ(rows[i].rfind("L" + std::to_string(r.lesions[i].id) + ",new,no,,,,,", 0), 0u) << rows[i];
    }
}

TEST(Response, BadInputIsOneClearError) {
  Volume no_suv = pair().follow_up.pet;
  no_suv.suv_factor = 0;
  no_suv.name = "fu";
  EXPECT_NE(error_of([&] { assess_response(pair().baseline.pet, no_suv, glm::dmat4(1.0)); })
                .find("the follow-up PET 'fu' has no SUV factor"),
            std::string::npos);
}

}  // namespace
}  // namespace closeup
