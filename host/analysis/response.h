// The response of a follow-up PET to the baseline, lesion by lesion and for
// the patient, by PERCIST 1.0 (Wahl et al., J Nucl Med 2009; 50:122S-150S).
//
// Units: both PETs are read in SUL (SUV normalised by lean body mass,
// Janmahasatian) when both know the patient's size and sex, as PERCIST asks;
// otherwise in SUVbw, and `units` says so. Each PET uses its own SUV
// factor and patient figures (dose, uptake time and weight differ between
// scans).
//
// Lesions: the non-physiological hotspots (hotspots.h) of each PET above
// PERCIST's threshold, 1.5 x liver mean + 2 SD of that PET (its liver
// reference sphere, found or given); the baseline's threshold makes a
// baseline lesion measurable. A follow-up hotspot is moved into the
// baseline world by the registration and matched to the nearest baseline
// lesion within match_tolerance_mm of its maximum (each used once, nearest
// pairs first). A baseline lesion without a partner is measured at the
// registered position: the highest 1 cm^3 sphere mean (SULpeak) whose
// centre lies within match_tolerance_mm, SULmax likewise, MTV and TLG 0
// (nothing above the threshold). A follow-up hotspot without a partner is
// new.
//
// Rules, per lesion (SULpeak b at baseline, f at follow-up, liver mean L of
// the follow-up):
//   new                                    PMD (a new FDG-avid lesion)
//   f <= L (uptake at or below the liver)  CMR
//   f - b > 0.3 b and f - b > 0.8          PMD (a rise of more than 30% and more than 0.8 SUL)
//   b - f >= 0.3 b and b - f >= 0.8        PMR (a fall of at least 30% and at least 0.8 SUL)
//   otherwise                              SMD
// (so a rise of exactly 30% or 0.8 SUL is SMD, a fall of exactly 30% with
// 0.8 SUL is PMR, as PERCIST 1.0 words them).
// For the patient, the hottest-lesion rule: b is the hottest measurable
// baseline lesion's SULpeak, f the hottest follow-up lesion's (any lesion,
// not necessarily the same one); any new lesion makes PMD; CMR needs every
// baseline lesion at CMR and no new lesion; else the rules above on b and f.
// A baseline without a measurable lesion gives the patient "NE" (not
// evaluable by PERCIST).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "host/analysis/hotspots.h"
#include "host/core/volume.h"

namespace closeup {

enum class Percist { CMR, PMR, SMD, PMD, NE };
const char* percist_name(Percist p);            // "CMR", "PMR", "SMD", "PMD", "NE"

// PERCIST's thresholds: a relative change of 30% and 0.8 SUL, both needed.
constexpr double kPercistRelative = 0.30;
constexpr double kPercistAbsolute = 0.8;

// The rules above on SULpeaks b (baseline) and f (follow-up), with the
// follow-up's liver mean (CMR); `is_new` gives PMD.
Percist percist_category(double baseline_peak, double follow_up_peak, double follow_up_liver_mean, bool is_new);

// One lesion at one time point, in that scan's units (SUL or SUVbw).
struct LesionAtTime {
  bool present = false;         // a hotspot above the scan's threshold
  double suvmax = 0, suvpeak = 0, mtv_ml = 0, tlg = 0;
  glm::dvec3 at_mm{0.0};        // the maximum, in this scan's own world
};

enum class LesionStatus { Matched, New, Gone };
const char* lesion_status_name(LesionStatus s);  // "matched", "new", "gone"

struct LesionResponse {
  int id = 0;                   // 1, 2, ...: baseline lesions by SULpeak, hottest first, then new ones
  LesionStatus status = LesionStatus::Matched;
  bool measurable = false;      // baseline SULpeak >= the baseline's threshold
  LesionAtTime baseline, follow_up;
  glm::dvec3 follow_up_in_baseline_mm{0.0};  // follow_up.at_mm registered (gone: baseline.at_mm)
  double match_distance_mm = 0;              // from the baseline maximum (matched only)
  // Changes (%): 100 (f - b) / b; NaN where b is 0 (a new lesion).
  double suvmax_change_pct = 0, suvpeak_change_pct = 0, mtv_change_pct = 0, tlg_change_pct = 0;
  Percist category = Percist::SMD;
};

struct ResponseOptions {
  double match_tolerance_mm = 20;
  std::optional<glm::dvec3> baseline_liver_mm, follow_up_liver_mm;  // unset: found
  bool force_suvbw = false;     // read both in SUVbw even when SUL is possible
};

struct ResponseResult {
  std::string units;            // "SUL" or "SUVbw"
  LiverReference baseline_liver, follow_up_liver;  // in `units`
  double baseline_threshold = 0, follow_up_threshold = 0;  // 1.5 x liver mean + 2 SD
  std::vector<LesionResponse> lesions;
  // The hottest-lesion rule's figures and the patient's category.
  double baseline_hottest_peak = 0, follow_up_hottest_peak = 0;
  int baseline_hottest_id = 0, follow_up_hottest_id = 0;  // 0: none
  double hottest_change_pct = 0;
  Percist patient = Percist::NE;
};

// The patient's category from lesions already categorised, as above.
Percist percist_patient_category(const ResponseResult& r);

// Measures both PETs and assesses the response. `follow_up_to_baseline`
// maps the follow-up PET's world (its voxel_to_world, own registration
// included) into the baseline's: the registration result, or identity when
// the follow-up's Volume::registration already holds it. Throws Error when a
// PET has no SUV factor, a liver cannot be found, or the scans disagree on
// SUL (one with the patient's size and sex, one without, is read in SUVbw).
ResponseResult assess_response(const Volume& baseline_pet, const Volume& follow_up_pet,
                               const glm::dmat4& follow_up_to_baseline, const ResponseOptions& opt = {});

// CSV, one row per lesion then one for the patient, with the header
//   lesion,status,measurable,
//   baseline_suvmax,baseline_suvpeak,baseline_mtv_ml,baseline_tlg,
//   follow_up_suvmax,follow_up_suvpeak,follow_up_mtv_ml,follow_up_tlg,
//   suvmax_change_pct,suvpeak_change_pct,mtv_change_pct,tlg_change_pct,
//   baseline_x_mm,baseline_y_mm,baseline_z_mm,follow_up_x_mm,follow_up_y_mm,follow_up_z_mm,
//   percist,units
// lesion is the id (L1, L2, ...) or "patient" (its SULpeak columns are the
// hottest lesions', the MTV and TLG columns the sums over lesions present);
// positions in each scan's own world (mm); absent figures and NaN changes
// are empty fields; units is "SUL" or "SUVbw" (the suv* columns' unit).
std::string response_csv(const ResponseResult& r);

// The table for the terminal and the viewer's panel, one line per lesion:
// "L1 matched  SULpeak 9.8 -> 4.9 (-50%)  MTV 11.0 -> 10.2 ml  PMR".
std::string response_table(const ResponseResult& r);

}  // namespace closeup
