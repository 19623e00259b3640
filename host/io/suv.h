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
// so the volume keeps Bq/ml and Volume::suv_factor = weight_g / decayed dose.
#pragma once

#include <optional>
#include <string>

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

// DICOM DA ("YYYYMMDD", also "YYYY.MM.DD") and TM ("HHMMSS.FFFFFF", "HHMM",
// "HH", "HH:MM:SS") to seconds since 1970-01-01 / since midnight; DT
// ("YYYYMMDDHHMMSS.FFFFFF&ZZXX", any precision) to seconds since 1970.
// nullopt when malformed.
std::optional<double> dicom_date_seconds(const std::string& da);
std::optional<double> dicom_time_seconds(const std::string& tm);
std::optional<double> dicom_datetime_seconds(const std::string& dt);

}  // namespace closeup
