// SUV of a PET series from its DICOM tags, following the QIBA vendor-neutral
// SUV pseudo-code and the IBSI SUV manual, vendor cases included:
//
//   Units (0054,1001)
//     BQML      Bq/ml; SUVbw = value * weight [g] / decayed dose [Bq]
//     GML       the values are SUVbw
//     CM2ML     the values are SUVbsa; SUVbw = value * weight [g] / BSA [cm^2]
//     CNTS      Philips: value * SUV scale factor (7053,1000) is SUVbw; when
//               that is missing or 0, value * activity concentration scale
//               factor (7053,1009) is Bq/ml, then as BQML. The private
//               creator "Philips PET Private Group" is found by its block
//               (7053,00xx), not assumed at 0x10. Without them: no SUV.
//     CPS, PROPCPS, PROPCNTS, NONE: no SUV (counts, not an activity
//               concentration), with the reason.
//   CorrectedImage (0028,0051)   ATTN, and DECY unless DecayCorrection is NONE
//   DecayCorrection (0054,1102)
//     ADMIN     already decayed to the injection: no decay
//     START     decayed to the scan reference time: SUVbw uses
//               dose * 2^(-(reference - injection) / half_life)
//     NONE      not decay-corrected: each slice is corrected to the injection
//               with its own AcquisitionDate/Time (0008,0022/0032) and
//               ActualFrameDuration (0018,1242):
//               lambda T / (1 - e^(-lambda T)) * e^(lambda (t_acq - t_inj))
//   scan reference time (START): SeriesDate/SeriesTime (0008,0021/0031) when
//     not after the earliest AcquisitionDate/Time of the slices; otherwise
//     (a series re-processed after the scan) GE's private scan datetime
//     (0009,100D, creator GEMS_PETD_01, VR DT; UN in implicit-VR files) when
//     present, else the earliest acquisition.
//   injection: RadiopharmaceuticalStartDateTime (0018,1078; fractional
//     seconds, a trailing pad and a time-zone offset tolerated, the offset
//     ignored: both times are local), else RadiopharmaceuticalStartTime
//     (0018,1072) on the series date, moved back one day when that would put
//     it after the scan (injection before midnight, scan after).
//   PatientWeight (0010,1030) kg; RadionuclideTotalDose (0018,1074) Bq;
//   RadionuclideHalfLife (0018,1075) s; first item of (0054,0016).
//   Plausibility (a warning, never silent, the value still used): a dose
//   under 1e4 Bq (MBq written as Bq?), a weight over 300 (grams?), a
//   PatientSize (0010,1020) over 3 (cm?).
//
// SUL (lean body mass) and SUVbsa need PatientSize and PatientSex
// (0010,0040): SUL = SUVbw * LBM / weight, SUVbsa = SUVbw * BSA [cm^2] /
// weight [g]; LBM by Janmahasatian (2005), or James (1976) on request; BSA
// by Du Bois (1916).
//
// The loader keeps the values in Volume units with Volume::suv_factor to
// SUVbw; the scene then shows the volume in the chosen SUV (express_in_suv):
// every window, transfer function, iso value, raw output and label of a PET
// is in that SUV whenever the factor is known (docs/design.md "A volume").
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "host/core/volume.h"

namespace closeup {

// One slice's tags as strings, exactly as found (empty: missing).
struct PetTags {
  std::string units, corrected_image, decay_correction;
  std::string patient_weight, patient_size, patient_sex;
  std::string total_dose, half_life, injection_datetime, injection_time;
  std::string series_date, series_time;
  std::string acquisition_date, acquisition_time;  // this slice's
  std::string frame_duration;                      // ActualFrameDuration (0018,1242), ms
  std::string ge_scan_datetime;                    // (0009,100D) of creator GEMS_PETD_01
  std::string philips_suv_factor;                  // (7053,xx00) of "Philips PET Private Group"
  std::string philips_activity_factor;             // (7053,xx09)
};

// How a series' values become SUV, for the loader and `closeup series`.
struct SuvDerivation {
  std::string units;              // of the loaded values: "Bq/ml", "SUVbw", "SUVbsa", "" (as stored)
  std::vector<double> slice_scale;  // per slice (the given order): times the rescaled value; empty: 1
  double suv_factor = 0.0;        // loaded values times this are SUVbw; 0 = unknown
  std::string problem;            // why suv_factor is 0, naming the tag
  std::string method;             // "BQML", "GML: values are SUVbw", "Philips CNTS x SUV scale factor (7053,1000)", ...
  std::string decay;              // "START", "ADMIN", "NONE (per slice)", "" (not applied)
  std::string reference_tag;      // the decay reference's tag: "SeriesDate/SeriesTime (0008,0021/0031)", ...
  std::string reference_time;     // "2024-01-31 11:00:00"
  std::string injection_tag;
  double decay_s = 0.0;           // reference - injection
  std::vector<std::string> warnings;  // plausibility, one line each
  PatientBody patient;            // for SUL and SUVbsa
};

SuvDerivation derive_suv(const std::vector<PetTags>& slices);

// The SUV a PET is shown in: body weight (default), lean body mass (SUL) or
// body surface area.
enum class SuvKind { BodyWeight, LeanBodyMass, BodySurfaceArea };
enum class LbmFormula { Janmahasatian, James };
struct SuvChoice {
  SuvKind kind = SuvKind::BodyWeight;
  LbmFormula lbm = LbmFormula::Janmahasatian;
};
// "bw", "lbm", "lbm-james", "bsa"; throws Error naming `what`.
SuvChoice parse_suv_choice(const std::string& text, const std::string& what);
std::string suv_choice_name(const SuvChoice& c);  // "bw", "lbm", "lbm-james", "bsa"
std::string suv_unit(const SuvChoice& c);          // "SUVbw", "SUL", "SUVbsa"
// The unit prefix of figures: "SUV" (SUVmax), "SUL" (SULmax), "SUVbsa " (SUVbsa max).
std::string suv_figure_prefix(const std::string& units);
bool is_suv_unit(const std::string& units);        // SUVbw, SUL, SUVbsa

// Lean body mass (kg) and body surface area (m^2) from weight (kg), height
// (m) and sex ('M' or 'F').
double lean_body_mass_kg(double weight_kg, double height_m, char sex, LbmFormula f = LbmFormula::Janmahasatian);
double body_surface_area_m2(double weight_kg, double height_m);

// The factor from SUVbw to the chosen SUV, or Error naming the missing
// tag (PatientSize (0010,1020), PatientSex (0010,0040)) for `who`.
double suv_conversion(const PatientBody& p, const SuvChoice& c, const std::string& who);

// A PET whose SUV factor is known re-expressed in the chosen SUV:
// value_scale and value_offset times the factor (the stored values and the
// brick grid stay, so it is exact and costs nothing), units "SUVbw", "SUL"
// or "SUVbsa", suv_factor 1 (its values now are SUV). Returns false and
// changes nothing for other volumes: other modalities, a PET without a
// factor, one already in SUV. Throws Error when SUL or SUVbsa is asked for
// and the patient's size or sex is missing.
bool express_in_suv(Volume& v, const SuvChoice& c = {});

// The unit a user reads the volume's values in: "SUVbw", "SUL", "HU",
// "Bq/ml", or "stored units" when the file named none.
std::string value_units(const Volume& v);

// DICOM DA ("YYYYMMDD", also "YYYY.MM.DD") and TM ("HHMMSS.FFFFFF", "HHMM",
// "HH", "HH:MM:SS") to seconds since 1970-01-01 / since midnight; DT
// ("YYYYMMDDHHMMSS.FFFFFF&ZZXX", any precision, a trailing pad tolerated)
// to seconds since 1970. nullopt when malformed.
std::optional<double> dicom_date_seconds(const std::string& da);
std::optional<double> dicom_time_seconds(const std::string& tm);
std::optional<double> dicom_datetime_seconds(const std::string& dt);

}  // namespace closeup
