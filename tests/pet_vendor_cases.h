// The vendor cases of PET SUV (host/io/suv.h) as small series a test writes:
// the cases the QIBA vendor-neutral pseudo-code, the IBSI SUV manual,
// calculate-suv and PixelMed handle. Each case carries its expected SUVbw
// per rescaled value and slice, worked out here from the formulas with the
// case's own numbers (seconds counted by hand, not by the code under test).
// suv_test loads each one; write_pet_cases writes them all to a folder for
// `closeup series`.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "tests/dicom_writer.h"

namespace closeup_test {

struct PetCase {
  std::string name;                    // folder name
  std::string what;                    // one line
  std::vector<SliceSpec> slices;       // z order
  std::vector<double> suv_per_value;   // per slice: SUVbw per rescaled value; empty: no SUV
  std::string problem;                 // without SUV: a part of the reason
  std::string reference;               // a part of the decay reference's tag ("" where none)
  std::string warning;                 // a part of a plausibility warning ("" for none)
};

constexpr double kCaseWeightKg = 72.5, kCaseSizeM = 1.85, kCaseDoseBq = 370e6, kCaseHalfLifeS = 6586.2;

// "HHMMSS" of seconds after midnight.
inline std::string tm_of(int s) {
  char b[16];
  std::snprintf(b, sizeof b, "%02d%02d%02d", s / 3600, s / 60 % 60, s % 60);
  return b;
}

inline void set(SliceSpec& p, uint16_t g, uint16_t e, gdcm::VR::VRType vr, const std::string& v) { p.extra[{g, e}] = {vr, v}; }

// Three PET slices (per-slice slopes, as scanners write): BQML, START,
// series 2024-01-31 11:00:00, slices acquired 11:00:00, 11:02:30, 11:05:00,
// 370 MBq of F-18 injected at 09:59:30, 72.5 kg, 1.85 m, male.
inline std::vector<SliceSpec> base_pet(const std::string& uid_tail) {
  std::vector<SliceSpec> s = stack({0, 3, 6}, glm::dvec3(-10, -20, -30), {1, 0, 0}, {0, 1, 0});
  for (size_t z = 0; z < s.size(); ++z) {
    SliceSpec& p = s[z];
    p.series_uid = "1.2.826.0.1.3680043.2.1125.78." + uid_tail;
    p.modality = "PT";
    p.slope = 0.5 + 0.25 * double(z);
    p.intercept = 0.0;
    set(p, 0x0054, 0x1001, gdcm::VR::CS, "BQML");
    set(p, 0x0028, 0x0051, gdcm::VR::CS, "ATTN\\DECY\\NORM");
    set(p, 0x0054, 0x1102, gdcm::VR::CS, "START");
    set(p, 0x0010, 0x1030, gdcm::VR::DS, "72.5");
    set(p, 0x0010, 0x1020, gdcm::VR::DS, "1.85");
    set(p, 0x0010, 0x0040, gdcm::VR::CS, "M");
    set(p, 0x0008, 0x0021, gdcm::VR::DA, "20240131");
    set(p, 0x0008, 0x0031, gdcm::VR::TM, "110000");
    set(p, 0x0008, 0x0022, gdcm::VR::DA, "20240131");
    set(p, 0x0008, 0x0032, gdcm::VR::TM, tm_of(11 * 3600 + 150 * int(z)));
    set(p, 0x0018, 0x1242, gdcm::VR::IS, "150000");
    p.radiopharmaceutical[{0x0018, 0x1074}] = "370000000";
    p.radiopharmaceutical[{0x0018, 0x1075}] = "6586.2";
    p.radiopharmaceutical[{0x0018, 0x1072}] = "095930";
  }
  return s;
}

// SUVbw per Bq/ml decayed to a reference dt seconds after the injection.
inline double start_factor(double dt_s) { return kCaseWeightKg * 1000.0 / (kCaseDoseBq * std::pow(2.0, -dt_s / kCaseHalfLifeS)); }
inline std::vector<double> same(double f) { return {f, f, f}; }

inline PetCase start_case(std::string name, std::string what, std::vector<SliceSpec> s, double dt_s,
                          std::string reference) {
  return {std::move(name), std::move(what), std::move(s), same(start_factor(dt_s)), "", std::move(reference), ""};
}

inline std::vector<PetCase> units_and_vendor_cases();
inline std::vector<PetCase> time_cases();

inline std::vector<PetCase> pet_vendor_cases() {
  std::vector<PetCase> all = time_cases();
  for (PetCase& c : units_and_vendor_cases()) all.push_back(std::move(c));
  return all;
}

// Decay reference and injection times.
inline std::vector<PetCase> time_cases() {
  std::vector<PetCase> out;
  const double dt = 11 * 3600 - (9 * 3600 + 59 * 60 + 30);  // 3630 s
  out.push_back(start_case("bqml_start", "plain BQML, START, SeriesTime the reference", base_pet("1"), dt, "SeriesDate"));
  {  // Siemens: the series time is the scan start, the beds are acquired after it.
    auto s = base_pet("2");
    for (size_t z = 0; z < s.size(); ++z) {
      set(s[z], 0x0008, 0x0070, gdcm::VR::LO, "SIEMENS");
      set(s[z], 0x0008, 0x0032, gdcm::VR::TM, tm_of(11 * 3600 + 600 + 240 * int(z)));
      set(s[z], 0x0008, 0x0033, gdcm::VR::TM, "153000");  // reconstructed hours later
    }
    out.push_back(start_case("siemens_late_recon", "Siemens late reconstruction: SeriesTime the reference", s, dt,
                             "SeriesDate"));
  }
  // GE re-processed: the series time is the re-processing; the private scan
  // datetime (0009,100D) is the scan start, 5 minutes before the first
  // acquisition time.
  auto ge = [&](const std::string& uid, gdcm::VR::VRType vr, bool implicit) {
    auto s = base_pet(uid);
    for (size_t z = 0; z < s.size(); ++z) {
      set(s[z], 0x0008, 0x0070, gdcm::VR::LO, "GE MEDICAL SYSTEMS");
      set(s[z], 0x0008, 0x0031, gdcm::VR::TM, "143000");
      set(s[z], 0x0008, 0x0032, gdcm::VR::TM, tm_of(11 * 3600 + 300 + 150 * int(z)));
      set(s[z], 0x0009, 0x0010, gdcm::VR::LO, "GEMS_PETD_01");
      set(s[z], 0x0009, 0x100d, vr, "20240131110000.00");
      s[z].implicit_vr = implicit;
    }
    return s;
  };
  out.push_back(start_case("ge_reprocessed", "GE re-processed: private scan datetime (0009,100D), VR DT",
                           ge("3", gdcm::VR::DT, false), dt, "(0009,100D)"));
  out.push_back(start_case("ge_reprocessed_un", "GE re-processed, (0009,100D) as UN (explicit VR)",
                           ge("4", gdcm::VR::UN, false), dt, "(0009,100D)"));
  out.push_back(start_case("ge_reprocessed_implicit", "GE re-processed, implicit VR file",
                           ge("5", gdcm::VR::DT, true), dt, "(0009,100D)"));
  {  // Re-processed without the GE tag: the earliest acquisition.
    auto s = base_pet("6");
    for (size_t z = 0; z < s.size(); ++z) set(s[z], 0x0008, 0x0031, gdcm::VR::TM, "143000");
    out.push_back(start_case("reprocessed_earliest_acquisition", "re-processed, no GE tag: earliest AcquisitionTime",
                             s, dt, "earliest AcquisitionDate/Time"));
  }
  {
    auto s = base_pet("7");
    for (SliceSpec& p : s) set(p, 0x0054, 0x1102, gdcm::VR::CS, "ADMIN");
    out.push_back({"admin", "ADMIN: decayed to the injection, no decay", s, same(kCaseWeightKg * 1000.0 / kCaseDoseBq),
                   "", "", ""});
  }
  // Injected 23:59:30 on Jan 31, scanned 00:01:00 on Feb 1: 90 s.
  auto midnight = [&](const std::string& uid, bool as_dt) {
    auto s = base_pet(uid);
    for (size_t z = 0; z < s.size(); ++z) {
      set(s[z], 0x0008, 0x0021, gdcm::VR::DA, "20240201");
      set(s[z], 0x0008, 0x0022, gdcm::VR::DA, "20240201");
      set(s[z], 0x0008, 0x0031, gdcm::VR::TM, "000100");
      set(s[z], 0x0008, 0x0032, gdcm::VR::TM, tm_of(60 + 150 * int(z)));
      s[z].radiopharmaceutical.erase({0x0018, 0x1072});
      if (as_dt) s[z].radiopharmaceutical[{0x0018, 0x1078}] = "20240131235930";
      else s[z].radiopharmaceutical[{0x0018, 0x1072}] = "235930";
    }
    return s;
  };
  out.push_back(start_case("midnight_tm", "injection before midnight as StartTime (TM): the day before", midnight("8", false),
                           90.0, "SeriesDate"));
  out.push_back(start_case("midnight_dt", "injection before midnight as StartDateTime (DT)", midnight("9", true), 90.0,
                           "SeriesDate"));
  {  // A DateTime with fractional seconds, a time-zone offset and a pad (odd length).
    auto s = base_pet("10");
    for (SliceSpec& p : s) {
      p.radiopharmaceutical.erase({0x0018, 0x1072});
      p.radiopharmaceutical[{0x0018, 0x1078}] = "20240131095930.5+0100";
    }
    out.push_back(start_case("injection_dt_fraction_zone", "StartDateTime with fraction, offset and pad", s, dt - 0.5,
                             "SeriesDate"));
  }
  {  // Not decay-corrected: each slice from its own acquisition time and duration.
    auto s = base_pet("11");
    std::vector<double> f;
    const double lambda = std::log(2.0) / kCaseHalfLifeS, T = 150.0;
    for (size_t z = 0; z < s.size(); ++z) {
      set(s[z], 0x0054, 0x1102, gdcm::VR::CS, "NONE");
      set(s[z], 0x0028, 0x0051, gdcm::VR::CS, "ATTN\\NORM");
      const double t_acq = dt + 150.0 * double(z);  // seconds after the injection
      f.push_back(kCaseWeightKg * 1000.0 / kCaseDoseBq * lambda * T / (1.0 - std::exp(-lambda * T)) *
                  std::exp(lambda * t_acq));
    }
    out.push_back({"decay_none", "DecayCorrection NONE: per slice, AcquisitionTime and ActualFrameDuration", s, f, "",
                   "each slice", ""});
  }
  return out;
}

// Units, vendor private factors, missing and implausible tags.
inline std::vector<PetCase> units_and_vendor_cases() {
  std::vector<PetCase> out;
  const double dt = 3630.0;
  auto philips = [](SliceSpec& p, uint16_t block) {
    set(p, 0x0008, 0x0070, gdcm::VR::LO, "Philips Medical Systems");
    set(p, 0x7053, block, gdcm::VR::LO, "Philips PET Private Group");
  };
  {
    auto s = base_pet("20");
    for (SliceSpec& p : s) {
      philips(p, 0x0010);
      set(p, 0x7053, 0x1000, gdcm::VR::DS, "0.000123");
      set(p, 0x7053, 0x1009, gdcm::VR::DS, "7.5");
    }
    out.push_back(start_case("philips_bqml_with_factor", "BQML with Philips private factors: both ignored", s, dt,
                             "SeriesDate"));
  }
  {  // The creator's block at 0x11, not 0x10: the factor is (7053,1100); per slice.
    auto s = base_pet("21");
    std::vector<double> f;
    for (size_t z = 0; z < s.size(); ++z) {
      philips(s[z], 0x0011);
      set(s[z], 0x0054, 0x1001, gdcm::VR::CS, "CNTS");
      set(s[z], 0x7053, 0x0010, gdcm::VR::LO, "Philips MR Imaging DD 001");  // another creator in block 0x10
      set(s[z], 0x7053, 0x1000, gdcm::VR::DS, "99");                          // its element, not ours
      f.push_back(4.5e-4 * (1.0 + 0.01 * double(z)));
      char b[32];
      std::snprintf(b, sizeof b, "%.10g", f.back());
      set(s[z], 0x7053, 0x1100, gdcm::VR::DS, b);
    }
    out.push_back({"philips_cnts_suv_factor", "Philips CNTS x SUV scale factor (7053,1000), creator block 0x11", s, f,
                   "", "", ""});
  }
  {
    auto s = base_pet("22");
    for (SliceSpec& p : s) {
      philips(p, 0x0010);
      set(p, 0x0054, 0x1001, gdcm::VR::CS, "CNTS");
      set(p, 0x7053, 0x1000, gdcm::VR::DS, "0");  // 0: use the activity factor
      set(p, 0x7053, 0x1009, gdcm::VR::DS, "1.25");
    }
    out.push_back({"philips_cnts_activity_factor", "Philips CNTS x activity concentration factor (7053,1009), START", s,
                   same(1.25 * start_factor(dt)), "", "SeriesDate", ""});
  }
  {
    auto s = base_pet("23");
    for (SliceSpec& p : s) set(p, 0x0054, 0x1001, gdcm::VR::CS, "CNTS");
    out.push_back({"cnts_without_factors", "CNTS without Philips factors: no SUV", s, {}, "CNTS", "", ""});
  }
  {
    auto s = base_pet("24");
    for (SliceSpec& p : s) set(p, 0x0054, 0x1001, gdcm::VR::CS, "GML");
    out.push_back({"gml", "GML: the values are SUVbw", s, same(1.0), "", "", ""});
  }
  {  // SUVbw = SUVbsa x weight [g] / BSA [cm^2], BSA by Du Bois.
    auto s = base_pet("25");
    for (SliceSpec& p : s) set(p, 0x0054, 0x1001, gdcm::VR::CS, "CM2ML");
    const double bsa_cm2 = 0.007184 * std::pow(kCaseWeightKg, 0.425) * std::pow(kCaseSizeM * 100.0, 0.725) * 1e4;
    out.push_back({"cm2ml", "CM2ML: the values are SUVbsa", s, same(kCaseWeightKg * 1000.0 / bsa_cm2), "", "", ""});
  }
  for (const char* u : {"CPS", "PROPCPS", "PROPCNTS", "NONE"}) {
    auto s = base_pet(std::string("26.") + std::to_string(out.size()));
    for (SliceSpec& p : s) set(p, 0x0054, 0x1001, gdcm::VR::CS, u);
    std::string lower = u;
    for (char& c : lower) c = char(std::tolower((unsigned char)c));
    out.push_back({"units_" + lower, std::string("Units ") + u + ": no SUV", s, {}, std::string("'") + u + "'", "", ""});
  }
  {
    auto s = base_pet("27");
    for (SliceSpec& p : s) p.extra.erase({0x0010, 0x1030});
    out.push_back({"no_weight", "no PatientWeight: no SUV", s, {}, "PatientWeight (0010,1030) missing", "", ""});
  }
  {  // 370 written for 370 MBq: used as given (Bq), and said.
    auto s = base_pet("28");
    for (SliceSpec& p : s) p.radiopharmaceutical[{0x0018, 0x1074}] = "370";
    out.push_back({"dose_in_mbq", "RadionuclideTotalDose 370 (MBq as Bq?): warned", s, same(start_factor(dt) * 1e6), "",
                   "SeriesDate", "MBq written as Bq"});
  }
  {
    auto s = base_pet("29");
    for (SliceSpec& p : s) {
      set(p, 0x0010, 0x1030, gdcm::VR::DS, "72500");
      set(p, 0x0010, 0x1020, gdcm::VR::DS, "185");
    }
    out.push_back({"weight_in_grams", "PatientWeight 72500 (grams?) and PatientSize 185 (cm?): warned", s,
                   same(start_factor(dt) * 1000.0), "", "SeriesDate", "grams written as kg"});
  }
  return out;
}

inline void write_pet_case(const fs::path& dir, const PetCase& c) {
  fs::create_directories(dir);
  write_stack(dir, c.slices, {2, 0, 1});
}

}  // namespace closeup_test
