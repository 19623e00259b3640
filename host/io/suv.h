// Body-weight SUV of a PET series from its DICOM tags (the vendor-neutral
// rules of the QIBA/UPICT SUV pseudo-code, without vendor private tags):
//
//   Units (0054,1001)            BQML (GML: the values already are SUVbw)
//   CorrectedImage (0028,0051)   contains ATTN and DECY
//   DecayCorrection (0054,1102)  START (decayed to the series start) or
//                                ADMIN (already decayed to the injection)
//   PatientWeight (0010,1030)    kg, > 0
//   RadiopharmaceuticalInformationSequence (0054,0016), first item:
//     RadionuclideTotalDose (0018,1074)  Bq, > 0
//     RadionuclideHalfLife (0018,1075)   s, > 0
//     RadiopharmaceuticalStartDateTime (0018,1078), else
//     RadiopharmaceuticalStartTime (0018,1072) on the scan date
//   scan time: SeriesDate/SeriesTime (0008,0021/0031); when the earliest
//     AcquisitionDate/Time (0008,0022/0032) of the slices is earlier (a
//     series re-processed after the scan), that one. With only a start
//     time (TM) given and the injection later in the day than the scan, the
//     injection is taken to be on the previous day (a scan after midnight).
//     Time-zone offsets in DT values are ignored (both times are local).
//
//   SUVbw = value [Bq/ml] * weight [g] / (dose [Bq] * 2^(-dt / half_life))
//
// so the loader keeps Bq/ml and Volume::suv_factor = weight_g / decayed dose;
// the scene then shows the volume in SUV (express_in_suv): every window,
// transfer function, iso value, raw output and label of a PET is in SUVbw
// whenever the factor is known (DESIGN.md "A volume").
#pragma once

#include <optional>
#include <string>

#include "host/core/volume.h"

namespace closeup {

// The tags above as strings, exactly as found (empty: missing).
struct PetTags {
  std::string units, corrected_image, decay_correction, patient_weight;
  std::string total_dose, half_life, injection_datetime, injection_time;
  std::string series_date, series_time;
  std::string acquisition_date, acquisition_time;  // earliest over the slices
};

struct SuvFactor {
  double factor = 0.0;    // multiply Bq/ml by this to get SUVbw; 0 = unknown
  std::string problem;    // why factor is 0: names the tag ("PatientWeight (0010,1030) missing")
};

SuvFactor body_weight_suv_factor(const PetTags& tags);

// What a PET series' values are once loaded: units "Bq/ml" (BQML), "SUVbw"
// (GML, suv_factor 1) or "" (other units, as stored); the SUV factor, 0 when
// unknown, with the reason in `problem` (empty when known).
struct PetUnits {
  std::string units;
  double suv_factor = 0.0;
  std::string problem;
};
PetUnits pet_units(const PetTags& tags);

// A PET whose SUV factor is known re-expressed in SUVbw: value_scale and
// value_offset times the factor (the stored values and the brick grid stay,
// so it is exact and costs nothing), units "SUVbw", suv_factor 1 (its values
// now are SUV). Returns false and changes nothing for other volumes: other
// modalities, a PET without a factor, one already in SUV.
bool express_in_suv(Volume& v);

// The unit a user reads the volume's values in: "SUVbw", "HU", "Bq/ml", or
// "stored units" when the file named none.
std::string value_units(const Volume& v);

// DICOM DA ("YYYYMMDD", also "YYYY.MM.DD") and TM ("HHMMSS.FFFFFF", "HHMM",
// "HH", "HH:MM:SS") to seconds since 1970-01-01 / since midnight; DT
// ("YYYYMMDDHHMMSS.FFFFFF&ZZXX", any precision) to seconds since 1970.
// nullopt when malformed.
std::optional<double> dicom_date_seconds(const std::string& da);
std::optional<double> dicom_time_seconds(const std::string& tm);
std::optional<double> dicom_datetime_seconds(const std::string& dt);

}  // namespace closeup
