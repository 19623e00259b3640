#include "host/io/suv.h"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <vector>

namespace closeup {

namespace {

bool all_digits(const std::string& s) {
  if (s.empty()) return false;
  for (char c : s)
    if (!std::isdigit((unsigned char)c)) return false;
  return true;
}

// Days since 1970-01-01 of a proleptic Gregorian date (H. Hinnant's algorithm).
long days_from_civil(long y, unsigned m, unsigned d) {
  y -= m <= 2;
  const long era = (y >= 0 ? y : y - 399) / 400;
  const unsigned yoe = unsigned(y - era * 400);
  const unsigned doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const unsigned doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + long(doe) - 719468;
}

std::optional<double> positive_number(const std::string& s) {
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || !std::isfinite(v) || !(v > 0.0)) return std::nullopt;
  return v;
}

std::vector<std::string> split_backslash(const std::string& s) {
  std::vector<std::string> out;
  size_t start = 0;
  while (true) {
    const size_t b = s.find('\\', start);
    std::string part = s.substr(start, b == std::string::npos ? std::string::npos : b - start);
    while (!part.empty() && part.back() == ' ') part.pop_back();
    while (!part.empty() && part.front() == ' ') part.erase(part.begin());
    out.push_back(part);
    if (b == std::string::npos) break;
    start = b + 1;
  }
  return out;
}

}  // namespace

std::optional<double> dicom_date_seconds(const std::string& da0) {
  std::string da;
  for (char c : da0)
    if (c != '.') da += c;
  if (da.size() != 8 || !all_digits(da)) return std::nullopt;
  const long y = std::atol(da.substr(0, 4).c_str());
  const unsigned m = unsigned(std::atoi(da.substr(4, 2).c_str()));
  const unsigned d = unsigned(std::atoi(da.substr(6, 2).c_str()));
  if (m < 1 || m > 12 || d < 1 || d > 31) return std::nullopt;
  return double(days_from_civil(y, m, d)) * 86400.0;
}

std::optional<double> dicom_time_seconds(const std::string& tm0) {
  std::string tm;
  for (char c : tm0)
    if (c != ':') tm += c;  // ACR-NEMA style HH:MM:SS
  std::string frac;
  const size_t dot = tm.find('.');
  if (dot != std::string::npos) {
    frac = tm.substr(dot + 1);
    tm.resize(dot);
    if (!frac.empty() && !all_digits(frac)) return std::nullopt;
  }
  if (!all_digits(tm) || (tm.size() != 2 && tm.size() != 4 && tm.size() != 6)) return std::nullopt;
  const int h = std::atoi(tm.substr(0, 2).c_str());
  const int m = tm.size() >= 4 ? std::atoi(tm.substr(2, 2).c_str()) : 0;
  const int s = tm.size() >= 6 ? std::atoi(tm.substr(4, 2).c_str()) : 0;
  if (h > 23 || m > 59 || s > 60) return std::nullopt;
  double f = 0.0;
  if (!frac.empty()) f = std::strtod(("0." + frac.substr(0, 9)).c_str(), nullptr);
  return h * 3600.0 + m * 60.0 + s + f;
}

std::optional<double> dicom_datetime_seconds(const std::string& dt0) {
  std::string dt = dt0;
  const size_t zone = dt.find_first_of("+-");
  if (zone != std::string::npos) dt.resize(zone);  // local times on both sides: offsets ignored
  std::string frac;
  const size_t dot = dt.find('.');
  if (dot != std::string::npos) {
    frac = dt.substr(dot);
    dt.resize(dot);
  }
  if (dt.size() < 8 || !all_digits(dt)) return std::nullopt;
  const auto date = dicom_date_seconds(dt.substr(0, 8));
  if (!date) return std::nullopt;
  std::string time = dt.substr(8);
  if (time.empty()) return *date;
  const auto t = dicom_time_seconds(time + frac);
  if (!t) return std::nullopt;
  return *date + *t;
}

SuvFactor body_weight_suv_factor(const PetTags& t) {
  SuvFactor r;
  auto fail = [&](const std::string& why) {
    r.factor = 0.0;
    r.problem = why;
    return r;
  };
  if (t.units.empty()) return fail("Units (0054,1001) missing");
  if (t.units == "GML") {  // already SUVbw (g/ml)
    r.factor = 1.0;
    return r;
  }
  if (t.units != "BQML") return fail("Units (0054,1001) is '" + t.units + "', not BQML");
  if (t.corrected_image.empty()) return fail("CorrectedImage (0028,0051) missing");
  bool attn = false, decy = false;
  for (const std::string& v : split_backslash(t.corrected_image)) {
    attn = attn || v == "ATTN";
    decy = decy || v == "DECY";
  }
  if (!attn || !decy)
    return fail("CorrectedImage (0028,0051) '" + t.corrected_image + "' lacks " + (attn ? "DECY" : "ATTN"));
  if (t.decay_correction.empty()) return fail("DecayCorrection (0054,1102) missing");
  if (t.decay_correction != "START" && t.decay_correction != "ADMIN")
    return fail("DecayCorrection (0054,1102) is '" + t.decay_correction + "', not START or ADMIN");
  const auto weight = positive_number(t.patient_weight);
  if (!weight) return fail(t.patient_weight.empty() ? "PatientWeight (0010,1030) missing"
                                                    : "PatientWeight (0010,1030) '" + t.patient_weight + "' is not > 0");
  const auto dose = positive_number(t.total_dose);
  if (!dose) return fail(t.total_dose.empty() ? "RadionuclideTotalDose (0018,1074) missing"
                                              : "RadionuclideTotalDose (0018,1074) '" + t.total_dose + "' is not > 0");
  const double weight_g = *weight * 1000.0;
  if (t.decay_correction == "ADMIN") {
    r.factor = weight_g / *dose;
    return r;
  }
  const auto half_life = positive_number(t.half_life);
  if (!half_life) return fail(t.half_life.empty() ? "RadionuclideHalfLife (0018,1075) missing"
                                                  : "RadionuclideHalfLife (0018,1075) '" + t.half_life + "' is not > 0");

  // Scan reference time.
  std::optional<double> series, acquisition;
  if (!t.series_date.empty() && !t.series_time.empty()) {
    const auto d = dicom_date_seconds(t.series_date);
    const auto s = dicom_time_seconds(t.series_time);
    if (d && s) series = *d + *s;
  }
  if (!t.acquisition_date.empty() && !t.acquisition_time.empty()) {
    const auto d = dicom_date_seconds(t.acquisition_date);
    const auto s = dicom_time_seconds(t.acquisition_time);
    if (d && s) acquisition = *d + *s;
  }
  std::optional<double> scan = series;
  if (acquisition && (!scan || *acquisition < *scan)) scan = acquisition;
  if (!scan) {
    if (t.series_date.empty()) return fail("SeriesDate (0008,0021) missing");
    if (t.series_time.empty()) return fail("SeriesTime (0008,0031) missing");
    return fail("SeriesDate/SeriesTime (0008,0021/0031) '" + t.series_date + " " + t.series_time + "' is malformed");
  }

  // Injection time.
  double dt;
  if (!t.injection_datetime.empty() && dicom_datetime_seconds(t.injection_datetime)) {
    dt = *scan - *dicom_datetime_seconds(t.injection_datetime);
    if (dt < 0.0) return fail("RadiopharmaceuticalStartDateTime (0018,1078) is after the scan time");
  } else if (!t.injection_time.empty()) {
    const auto inj = dicom_time_seconds(t.injection_time);
    if (!inj) return fail("RadiopharmaceuticalStartTime (0018,1072) '" + t.injection_time + "' is malformed");
    double scan_of_day = std::fmod(*scan, 86400.0);
    if (scan_of_day < 0.0) scan_of_day += 86400.0;
    dt = scan_of_day - *inj;
    if (dt < 0.0) dt += 86400.0;  // injected before midnight, scanned after
  } else {
    return fail(t.injection_datetime.empty()
                    ? "RadiopharmaceuticalStartTime (0018,1072) and StartDateTime (0018,1078) missing"
                    : "RadiopharmaceuticalStartDateTime (0018,1078) '" + t.injection_datetime + "' is malformed");
  }
  const double decayed = *dose * std::exp2(-dt / *half_life);
  if (!(decayed > 0.0) || !std::isfinite(decayed))
    return fail("the decayed dose is 0 (injection " + std::to_string(dt) + " s before the scan)");
  r.factor = weight_g / decayed;
  if (!std::isfinite(r.factor)) return fail("the SUV factor is not finite");
  return r;
}

PetUnits pet_units(const PetTags& tags) {
  const SuvFactor suv = body_weight_suv_factor(tags);
  PetUnits u;
  if (tags.units == "GML") {
    u.units = "SUVbw";
    u.suv_factor = 1.0;
  } else {
    u.units = tags.units == "BQML" ? "Bq/ml" : "";
    u.suv_factor = suv.factor;
    u.problem = suv.problem;
  }
  return u;
}

bool express_in_suv(Volume& v) {
  if (v.modality != Modality::PT || !(v.suv_factor > 0.0) || !std::isfinite(v.suv_factor)) return false;
  if (v.suv_factor == 1.0 && v.units == "SUVbw") return false;
  v.value_scale *= v.suv_factor;
  v.value_offset *= v.suv_factor;
  v.suv_factor = 1.0;
  v.units = "SUVbw";
  return true;
}

std::string value_units(const Volume& v) {
  return v.units.empty() ? "stored units" : v.units;
}

}  // namespace closeup
