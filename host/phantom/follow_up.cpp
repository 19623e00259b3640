#include "host/phantom/follow_up.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include <glm/gtc/matrix_transform.hpp>

#include "host/core/error.h"
#include "host/io/file_io.h"
#include "host/io/image_io.h"
#include "host/io/nifti_io.h"
#include "host/io/suv.h"
#include "host/io/transform_io.h"

namespace closeup {
namespace {

namespace fs = std::filesystem;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The pose and the scans' figures (the header tells the story).
const glm::dvec3 kShiftMm{22, -15, 18};
const glm::dvec3 kTurnDeg{2, 1, 4};
constexpr double kHeightM = 1.78;
constexpr double kFollowUpWeightKg = 72.0;
constexpr double kFollowUpInjectedBq = 300e6;
constexpr double kFollowUpUptakeMin = 75.0;

glm::dmat4 pose() {
  const glm::dmat4 id(1.0);
  return glm::translate(id, kShiftMm) * glm::rotate(id, glm::radians(kTurnDeg.z), glm::dvec3(0, 0, 1)) *
         glm::rotate(id, glm::radians(kTurnDeg.y), glm::dvec3(0, 1, 0)) *
         glm::rotate(id, glm::radians(kTurnDeg.x), glm::dvec3(1, 0, 0));
}

double follow_up_dose_at_scan() { return kFollowUpInjectedBq * std::exp2(-kFollowUpUptakeMin / kF18HalfLifeMin); }

// A lesion's fate: its baseline form (absent when new) and its follow-up
// form (absent when gone), in the body's frame.
struct Fate {
  std::string name, change;
  double baseline_radius, baseline_suv;    // 0: absent at baseline
  double follow_up_radius, follow_up_suv;  // 0: absent at follow-up
  glm::dvec3 center;                       // used when new (others keep the baseline's centre)
  double design_change_pct;                // of SUVpeak in SUVbw; NaN for new and gone
  std::string category;
};

// The chest lesion (14 mm, in lung of SUV 0.35) goes from SUV 10 to 5: its
// blurred SUVpeak, nearly all lesion (the 6 mm PSF keeps about 98% of the
// uptake at the peak sphere), halves. The abdomen's grows by half (13.5 for
// 9) and widens from 12 to 15 mm: its peak rises by half.
std::vector<Fate> fates() {
  std::vector<Fate> f;
  for (const Lesion& l : phantom_lesions()) {
    if (l.name == "throat") f.push_back({"throat", "gone", l.radius_mm, l.suv, 0, 0, l.center_mm, kNaN, "CMR"});
    else if (l.name == "chest") f.push_back({"chest", "shrunk", l.radius_mm, l.suv, l.radius_mm, 5.0, l.center_mm, -50, "PMR"});
    else if (l.name == "abdomen") f.push_back({"abdomen", "grown", l.radius_mm, l.suv, 15.0, 13.5, l.center_mm, 50, "PMD"});
    else f.push_back({l.name, "unchanged", l.radius_mm, l.suv, l.radius_mm, l.suv, l.center_mm, 0, "SMD"});
  }
  // New: in the left lung, lateral of the heart, clear of the ribs.
  f.push_back({"lung_left_new", "new", 0, 0, 8.0, 8.0, {-85, -30, 10}, kNaN, "PMD"});
  return f;
}

// The factor from SUVbw to SUL of a scan.
double sul_per_suvbw(double weight_kg) { return lean_body_mass_kg(weight_kg, kHeightM, 'M') / weight_kg; }

std::string number(double v) {
  if (!std::isfinite(v)) return "";
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v + 0.0);  // + 0.0: no "-0"
  return b;
}

}  // namespace

PhantomStudy follow_up_baseline_study() {
  PhantomStudy s = baseline_study();
  s.patient = {kPhantomWeightKg, kHeightM, 'M'};
  return s;
}

PhantomStudy follow_up_study() {
  PhantomStudy s;
  s.pose = pose();
  for (const Fate& f : fates())
    if (f.follow_up_radius > 0) s.lesions.push_back({f.name, f.center, f.follow_up_radius, f.follow_up_suv});
  s.weight_kg = kFollowUpWeightKg;
  s.dose_at_scan_bq = follow_up_dose_at_scan();
  s.patient = {kFollowUpWeightKg, kHeightM, 'M'};
  s.noise_stream = 1;
  s.with_mr = false;
  return s;
}

FollowUpTruth follow_up_truth() {
  FollowUpTruth t;
  t.follow_up_to_baseline = glm::inverse(pose());
  t.shift_mm = kShiftMm;
  t.rotation_deg = kTurnDeg;
  t.baseline_weight_kg = kPhantomWeightKg;
  t.follow_up_weight_kg = kFollowUpWeightKg;
  t.baseline_dose_bq = kPhantomInjectedDoseBq;
  t.follow_up_injected_bq = kFollowUpInjectedBq;
  t.follow_up_uptake_min = kFollowUpUptakeMin;
  t.follow_up_dose_at_scan_bq = follow_up_dose_at_scan();
  // SUL rescales each scan by its own LBM / weight: a change designed in
  // SUVbw reads (1 + change) x that ratio - 1 in SUL.
  const double sul_ratio = sul_per_suvbw(kFollowUpWeightKg) / sul_per_suvbw(kPhantomWeightKg);
  const glm::dmat4 p = pose();
  for (const Fate& f : fates()) {
    FollowUpLesion l;
    l.name = f.name;
    l.change = f.change;
    l.at_baseline = f.baseline_radius > 0;
    l.at_follow_up = f.follow_up_radius > 0;
    if (l.at_baseline) l.baseline_mm = f.center;
    if (l.at_follow_up) l.follow_up_mm = glm::dvec3(p * glm::dvec4(f.center, 1.0));
    l.baseline_suv = f.baseline_suv;
    l.follow_up_suv = f.follow_up_suv;
    l.baseline_radius_mm = f.baseline_radius;
    l.follow_up_radius_mm = f.follow_up_radius;
    l.expected_peak_change_pct = 100.0 * ((1.0 + f.design_change_pct / 100.0) * sul_ratio - 1.0);
    l.peak_change_tolerance_pct = std::isfinite(f.design_change_pct) ? 8.0 : kNaN;
    l.expected_category = f.category;
    t.lesions.push_back(l);
  }
  t.expected_patient_category = "PMD";
  return t;
}

Phantom make_follow_up_phantom(double scale) { return make_phantom_study(follow_up_study(), scale); }

std::string follow_up_truth_csv(const FollowUpTruth& t) {
  std::string s =
      "lesion,change,baseline_x_mm,baseline_y_mm,baseline_z_mm,follow_up_x_mm,follow_up_y_mm,follow_up_z_mm,"
      "baseline_suv,follow_up_suv,expected_peak_change_pct,expected_category\n";
  auto field = [&s](bool present, double v) {
    s += ',';
    if (present) s += number(v);
  };
  for (const FollowUpLesion& l : t.lesions) {
    s += l.name;
    s += ',';
    s += l.change;
    for (int a = 0; a < 3; ++a) field(l.at_baseline, l.baseline_mm[a]);
    for (int a = 0; a < 3; ++a) field(l.at_follow_up, l.follow_up_mm[a]);
    field(l.at_baseline, l.baseline_suv);
    field(l.at_follow_up, l.follow_up_suv);
    field(true, l.expected_peak_change_pct);
    s += ',';
    s += l.expected_category;
    s += '\n';
  }
  s += "patient,,,,,,,,,,," + t.expected_patient_category + "\n";
  s += "transform";
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) field(true, t.follow_up_to_baseline[c][r]);
  return s + "\n";
}

FollowUpFiles write_follow_up_files(const Phantom& follow_up, const std::string& dir, bool compress) {
  ensure_directory(dir);
  const std::string ext = compress ? ".nii.gz" : ".nii";
  auto at = [&](const std::string& f) { return fs::absolute(fs::path(dir) / f).lexically_normal().string(); };
  FollowUpFiles f{at("fu_ct" + ext), at("fu_pet" + ext), at("fu_true_transform.tfm"), at("fu_truth.csv")};
  save_nifti(follow_up.ct, f.ct);
  // The PET stays in Bq/ml with its own SUV factor (another weight and
  // decayed dose than the baseline's), recorded in the file's header.
  save_nifti(follow_up.pet, f.pet);
  const FollowUpTruth truth = follow_up_truth();
  save_itk_transform(truth.follow_up_to_baseline, f.true_transform);
  write_file_atomic(f.truth_csv, follow_up_truth_csv(truth));
  return f;
}

}  // namespace closeup
