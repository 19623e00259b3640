// The phantom's follow-up scan: the same patient scanned again after
// treatment, with known changes, so that registration and the response
// (host/analysis/registration.h, response.h) can be checked against the
// truth.
//
//   pose      the patient lies shifted (+22, -15, +18 mm) and turned 2
//             degrees about x (head tilted), 1 about y and 4 about z (the
//             table's axis: rolled a little), in the same scanner box (the
//             top of the head leaves the field of view);
//   SUV tags  another patient weight (72 kg instead of 75), an injected
//             dose of 300 MBq at 75 min uptake instead of 370 MBq at the scan
//             (decayed with F-18's 109.77 min half-life), patient size 1.78 m
//             and sex M at both scans (for SUL);
//   lesions   "chest" shrunk to half its SUVpeak, "abdomen" grown (larger
//             and hotter), "throat" gone, "bladder_adjacent" unchanged, and a
//             new lesion "lung_left_new" in the left lung.
//
// PET/CT only (no MRI). The baseline of the pair is baseline_study() with
// the patient's size and sex set, so both scans can be read in SUL.
#pragma once

#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "host/phantom/phantom.h"

namespace closeup {

// F-18's half-life (min), for the follow-up's decay.
constexpr double kF18HalfLifeMin = 109.77;

// One lesion of the pair and what happens to it.
struct FollowUpLesion {
  std::string name;
  std::string change;             // "shrunk", "grown", "new", "gone", "unchanged"
  bool at_baseline = true, at_follow_up = true;
  glm::dvec3 baseline_mm{0.0};    // centre in the baseline world (unset when new)
  glm::dvec3 follow_up_mm{0.0};   // centre in the follow-up world (unset when gone)
  double baseline_suv = 0, follow_up_suv = 0;            // true uptake in the sphere (SUVbw)
  double baseline_radius_mm = 0, follow_up_radius_mm = 0;
  // Expected relative change of SUVpeak (%, follow-up vs baseline), with
  // the tolerance a measurement on the blurred, noisy PET should meet; NaN
  // for new and gone lesions.
  double expected_peak_change_pct = 0;
  double peak_change_tolerance_pct = 0;
  std::string expected_category;  // PERCIST 1.0 per lesion: "CMR", "PMR", "SMD", "PMD"
};

struct FollowUpTruth {
  // The true registration: follow-up world -> baseline world (the matrix
  // that goes into the follow-up volumes' Volume::registration), the
  // inverse of the follow-up study's pose.
  glm::dmat4 follow_up_to_baseline{1.0};
  glm::dvec3 shift_mm{0.0};       // the pose's translation (body -> follow-up world)
  glm::dvec3 rotation_deg{0.0};   // the pose's rotation: about x, then y, then z (applied in that order)
  double baseline_weight_kg = 0, follow_up_weight_kg = 0;
  double baseline_dose_bq = 0, follow_up_injected_bq = 0, follow_up_uptake_min = 0;
  double follow_up_dose_at_scan_bq = 0;
  std::vector<FollowUpLesion> lesions;
  std::string expected_patient_category;  // "PMD": a new lesion
};

FollowUpTruth follow_up_truth();

// The pair's two scans (scale as make_phantom's).
PhantomStudy follow_up_baseline_study();
PhantomStudy follow_up_study();
Phantom make_follow_up_phantom(double scale = 1.0);  // make_phantom_study(follow_up_study(), scale)

struct FollowUpFiles {
  std::string ct, pet;            // the follow-up scan (NIfTI; PET in SUVbw with its own factor)
  std::string true_transform;     // the true registration as an ITK transform (transform_io.h)
  std::string truth_csv;          // the truth table (follow_up_truth_csv)
};

// Writes the follow-up scan into `dir` as fu_ct / fu_pet (".nii.gz" when
// compress), the true transform (fu_true_transform.tfm) and the truth table
// (fu_truth.csv); temporary files renamed into place.
FollowUpFiles write_follow_up_files(const Phantom& follow_up, const std::string& dir, bool compress);

// The truth table as CSV with the header
//   lesion,change,baseline_x_mm,baseline_y_mm,baseline_z_mm,follow_up_x_mm,
//   follow_up_y_mm,follow_up_z_mm,baseline_suv,follow_up_suv,
//   expected_peak_change_pct,expected_category
// (each centre in its own study's world; empty fields where the lesion is
// absent), then a line "patient,...,<category>" and the true transform as
// "transform,<16 numbers row-major>".
std::string follow_up_truth_csv(const FollowUpTruth& t);

}  // namespace closeup
