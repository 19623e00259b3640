#include "host/io/suv.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "host/core/error.h"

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
  while (!dt.empty() && (dt.back() == ' ' || dt.back() == '\0')) dt.pop_back();  // a trailing pad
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

namespace {

std::string format_seconds(double t) {
  const long days = long(std::floor(t / 86400.0));
  double rest = t - double(days) * 86400.0;
  // civil_from_days (H. Hinnant).
  long z = days + 719468;
  const long era = (z >= 0 ? z : z - 146096) / 146097;
  const unsigned doe = unsigned(z - era * 146097);
  const unsigned yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
  const unsigned doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
  const unsigned mp = (5 * doy + 2) / 153;
  const unsigned d = doy - (153 * mp + 2) / 5 + 1;
  const unsigned m = mp < 10 ? mp + 3 : mp - 9;
  const long y = long(yoe) + era * 400 + (m <= 2);
  const int h = int(rest / 3600.0);
  rest -= h * 3600.0;
  const int mi = int(rest / 60.0);
  rest -= mi * 60.0;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%04ld-%02u-%02u %02d:%02d:%06.3f", y, m, d, h, mi, rest);
  return buf;
}

std::optional<double> date_time(const std::string& da, const std::string& tm) {
  if (da.empty() || tm.empty()) return std::nullopt;
  const auto d = dicom_date_seconds(da);
  const auto t = dicom_time_seconds(tm);
  if (!d || !t) return std::nullopt;
  return *d + *t;
}

// Why a series has no SUV, naming the tag: what derive_suv stops with.
struct NoSuv {
  std::string why;
};

double positive_tag(const std::string& value, const char* name) {
  const auto v = positive_number(value);
  if (!v) throw NoSuv{std::string(name) + (value.empty() ? " missing" : " '" + value + "' is not > 0")};
  return *v;
}

// The earliest AcquisitionDate/Time over the slices (the date defaults to
// the series date).
std::optional<double> earliest_acquisition(const std::vector<PetTags>& slices) {
  std::optional<double> best;
  for (const PetTags& t : slices) {
    const auto a = date_time(t.acquisition_date.empty() ? t.series_date : t.acquisition_date, t.acquisition_time);
    if (a && (!best || *a < *best)) best = a;
  }
  return best;
}

// The decay reference time of a START series (suv.h), with its tag.
double reference_time(const std::vector<PetTags>& slices, SuvDerivation& d) {
  const PetTags& t = slices.front();
  const auto series = date_time(t.series_date, t.series_time);
  const auto acquisition = earliest_acquisition(slices);
  const auto ge = t.ge_scan_datetime.empty() ? std::nullopt : dicom_datetime_seconds(t.ge_scan_datetime);
  if (series && (!acquisition || *series <= *acquisition)) {
    d.reference_tag = "SeriesDate/SeriesTime (0008,0021/0031)";
    return *series;
  }
  if (series && ge) {
    d.reference_tag = "GE private scan datetime (0009,100D), the series being later than its acquisition";
    return *ge;
  }
  if (acquisition) {
    d.reference_tag = series ? "earliest AcquisitionDate/Time (0008,0022/0032), the series being later"
                             : "earliest AcquisitionDate/Time (0008,0022/0032)";
    return *acquisition;
  }
  if (t.series_date.empty()) throw NoSuv{"SeriesDate (0008,0021) missing"};
  if (t.series_time.empty()) throw NoSuv{"SeriesTime (0008,0031) missing"};
  throw NoSuv{"SeriesDate/SeriesTime (0008,0021/0031) '" + t.series_date + " " + t.series_time + "' is malformed"};
}

// The injection time (suv.h), given the scan time it must precede.
double injection_time(const PetTags& t, double scan, SuvDerivation& d) {
  if (!t.injection_datetime.empty()) {
    const auto inj = dicom_datetime_seconds(t.injection_datetime);
    if (!inj)
      throw NoSuv{"RadiopharmaceuticalStartDateTime (0018,1078) '" + t.injection_datetime + "' is malformed"};
    if (*inj > scan) throw NoSuv{"RadiopharmaceuticalStartDateTime (0018,1078) is after the scan"};
    d.injection_tag = "RadiopharmaceuticalStartDateTime (0018,1078)";
    return *inj;
  }
  if (t.injection_time.empty())
    throw NoSuv{"RadiopharmaceuticalStartTime (0018,1072) and StartDateTime (0018,1078) missing"};
  const auto tm = dicom_time_seconds(t.injection_time);
  if (!tm) throw NoSuv{"RadiopharmaceuticalStartTime (0018,1072) '" + t.injection_time + "' is malformed"};
  const auto day = dicom_date_seconds(t.series_date);
  double inj = (day ? *day : std::floor(scan / 86400.0) * 86400.0) + *tm;
  d.injection_tag = "RadiopharmaceuticalStartTime (0018,1072) on the series date";
  if (inj > scan) {
    inj -= 86400.0;  // injected before midnight, scanned after
    d.injection_tag = "RadiopharmaceuticalStartTime (0018,1072), the day before the series date";
  }
  return inj;
}

// Per-slice decay to the injection of a series not decay-corrected (NONE).
std::vector<double> per_slice_decay(const std::vector<PetTags>& slices, double half_life, double injection) {
  const double lambda = std::log(2.0) / half_life;
  std::vector<double> out;
  for (const PetTags& t : slices) {
    const auto acq = date_time(t.acquisition_date.empty() ? t.series_date : t.acquisition_date, t.acquisition_time);
    if (!acq)
      throw NoSuv{"DecayCorrection NONE needs each slice's AcquisitionDate/Time (0008,0022/0032): " +
                  (t.acquisition_time.empty() ? std::string("missing") : "'" + t.acquisition_time + "' is malformed")};
    const double T = positive_tag(t.frame_duration, "ActualFrameDuration (0018,1242)") / 1000.0;
    const double lt = lambda * T;
    out.push_back(lt / -std::expm1(-lt) * std::exp(lambda * (*acq - injection)));
  }
  return out;
}

void check_corrected(const PetTags& t, bool need_decy) {
  if (t.corrected_image.empty()) throw NoSuv{"CorrectedImage (0028,0051) missing"};
  bool attn = false, decy = false;
  for (const std::string& v : split_backslash(t.corrected_image)) {
    attn = attn || v == "ATTN";
    decy = decy || v == "DECY";
  }
  if (!attn || (need_decy && !decy))
    throw NoSuv{"CorrectedImage (0028,0051) '" + t.corrected_image + "' lacks " + (attn ? "DECY" : "ATTN")};
}

// Bq/ml (decayed as DecayCorrection says) to SUVbw: the factor, per-slice
// scales for NONE.
void activity_to_suv(const std::vector<PetTags>& slices, SuvDerivation& d) {
  const PetTags& t = slices.front();
  const std::string& mode = t.decay_correction;
  if (mode.empty()) throw NoSuv{"DecayCorrection (0054,1102) missing"};
  if (mode != "START" && mode != "ADMIN" && mode != "NONE")
    throw NoSuv{"DecayCorrection (0054,1102) is '" + mode + "', not START, ADMIN or NONE"};
  check_corrected(t, mode != "NONE");
  const double weight_g = positive_tag(t.patient_weight, "PatientWeight (0010,1030)") * 1000.0;
  const double dose = positive_tag(t.total_dose, "RadionuclideTotalDose (0018,1074)");
  if (mode == "ADMIN") {
    d.decay = "ADMIN (decayed to the injection by the scanner)";
    d.suv_factor = weight_g / dose;
    return;
  }
  const double half_life = positive_tag(t.half_life, "RadionuclideHalfLife (0018,1075)");
  if (mode == "NONE") {
    // The latest acquisition bounds the injection (the midnight rule).
    double last = -1e300;
    for (const PetTags& s : slices)
      if (const auto a = date_time(s.acquisition_date.empty() ? s.series_date : s.acquisition_date, s.acquisition_time))
        last = std::max(last, *a);
    if (last < -1e299) throw NoSuv{"DecayCorrection NONE needs AcquisitionTime (0008,0032): missing"};
    const double inj = injection_time(t, last, d);
    std::vector<double> scale = per_slice_decay(slices, half_life, inj);
    if (d.slice_scale.empty()) d.slice_scale.assign(slices.size(), 1.0);
    for (size_t i = 0; i < scale.size(); ++i) d.slice_scale[i] *= scale[i];
    d.decay = "NONE (each slice corrected to the injection from its AcquisitionTime and ActualFrameDuration)";
    d.reference_tag = "AcquisitionDate/Time (0008,0022/0032) of each slice";
    d.reference_time = format_seconds(*earliest_acquisition(slices)) + " (first slice)";
    d.decay_s = *earliest_acquisition(slices) - inj;
    d.suv_factor = weight_g / dose;
    return;
  }
  const double ref = reference_time(slices, d);
  const double inj = injection_time(t, ref, d);
  d.decay = "START (decayed to the reference time)";
  d.reference_time = format_seconds(ref);
  d.decay_s = ref - inj;
  const double decayed = dose * std::exp2(-d.decay_s / half_life);
  if (!(decayed > 0.0) || !std::isfinite(decayed))
    throw NoSuv{"the decayed dose is 0 (injection " + std::to_string(d.decay_s) + " s before the scan)"};
  d.suv_factor = weight_g / decayed;
}

// The patient's figures and the plausibility warnings.
void read_patient(const PetTags& t, SuvDerivation& d) {
  char buf[200];
  if (const auto w = positive_number(t.patient_weight)) {
    d.patient.weight_kg = *w;
    if (*w > 300.0) {
      std::snprintf(buf, sizeof buf, "PatientWeight (0010,1030) %g kg is over 300: grams written as kg?", *w);
      d.warnings.push_back(buf);
    }
  }
  if (const auto h = positive_number(t.patient_size)) {
    d.patient.size_m = *h;
    if (*h > 3.0) {
      std::snprintf(buf, sizeof buf, "PatientSize (0010,1020) %g m is over 3: centimetres written as metres?", *h);
      d.warnings.push_back(buf);
    }
  }
  if (t.patient_sex == "M" || t.patient_sex == "F") d.patient.sex = t.patient_sex[0];
  if (const auto dose = positive_number(t.total_dose); dose && *dose < 1e4) {
    std::snprintf(buf, sizeof buf, "RadionuclideTotalDose (0018,1074) %g Bq is under 1e4 Bq: MBq written as Bq?", *dose);
    d.warnings.push_back(buf);
  }
}

// Each slice's value of a Philips private factor; empty unless every slice
// has one > 0.
std::vector<double> philips_factors(const std::vector<PetTags>& slices, std::string PetTags::*field) {
  std::vector<double> out;
  for (const PetTags& t : slices) {
    const auto f = positive_number(t.*field);
    if (!f) return {};
    out.push_back(*f);
  }
  return out;
}

void derive_units(const std::vector<PetTags>& slices, SuvDerivation& d) {
  const PetTags& t = slices.front();
  const std::string& u = t.units;
  if (u.empty()) throw NoSuv{"Units (0054,1001) missing"};
  d.method = "Units " + u;
  if (u == "GML") {
    d.units = "SUVbw";
    d.method = "Units GML: the values are SUVbw";
    d.suv_factor = 1.0;
    return;
  }
  if (u == "CM2ML") {
    d.units = "SUVbsa";
    d.method = "Units CM2ML: the values are SUVbsa";
    if (!(d.patient.weight_kg > 0)) throw NoSuv{"Units CM2ML (SUVbsa) to SUVbw: PatientWeight (0010,1030) missing"};
    if (!(d.patient.size_m > 0)) throw NoSuv{"Units CM2ML (SUVbsa) to SUVbw: PatientSize (0010,1020) missing"};
    d.suv_factor = d.patient.weight_kg * 1000.0 / (body_surface_area_m2(d.patient.weight_kg, d.patient.size_m) * 1e4);
    return;
  }
  if (u == "CPS" || u == "PROPCPS" || u == "PROPCNTS" || u == "NONE")
    throw NoSuv{"Units (0054,1001) is '" + u + "': " +
                (u == "NONE" ? std::string("no unit") : std::string("counts")) +
                ", not an activity concentration"};
  if (u == "CNTS") {
    const std::vector<double> suv = philips_factors(slices, &PetTags::philips_suv_factor);
    if (!suv.empty()) {
      d.units = "SUVbw";
      d.slice_scale = suv;
      d.method = "Philips CNTS x SUV scale factor (7053,1000)";
      d.suv_factor = 1.0;
      return;
    }
    const std::vector<double> activity = philips_factors(slices, &PetTags::philips_activity_factor);
    if (activity.empty())
      throw NoSuv{"Units (0054,1001) is 'CNTS' without Philips SUV or activity concentration scale factors "
                  "(7053,1000/1009)"};
    d.units = "Bq/ml";
    d.slice_scale = activity;
    d.method = "Philips CNTS x activity concentration scale factor (7053,1009): Bq/ml";
    activity_to_suv(slices, d);
    return;
  }
  if (u != "BQML") throw NoSuv{"Units (0054,1001) is '" + u + "', not BQML"};
  d.units = "Bq/ml";
  d.method = "Units BQML";
  activity_to_suv(slices, d);
}

}  // namespace

SuvDerivation derive_suv(const std::vector<PetTags>& slices) {
  SuvDerivation d;
  if (slices.empty()) {
    d.problem = "no slices";
    return d;
  }
  const PetTags& t = slices.front();
  read_patient(t, d);
  d.units = t.units == "BQML" ? "Bq/ml" : "";
  try {
    derive_units(slices, d);
    if (!std::isfinite(d.suv_factor)) throw NoSuv{"the SUV factor is not finite"};
    for (double f : d.slice_scale)
      if (!(f > 0) || !std::isfinite(f)) throw NoSuv{"a slice's scale (vendor factor or decay) is not finite"};
  } catch (const NoSuv& e) {
    d.suv_factor = 0.0;
    d.problem = e.why;
    for (double f : d.slice_scale)
      if (!(f > 0) || !std::isfinite(f)) d.slice_scale.clear();  // a vendor factor alone still applies
  }
  return d;
}

double lean_body_mass_kg(double w, double h, char sex, LbmFormula f) {
  const bool male = sex == 'M';
  if (f == LbmFormula::James) {
    const double r = w / (h * 100.0);
    return male ? 1.10 * w - 128.0 * r * r : 1.07 * w - 148.0 * r * r;
  }
  const double bmi = w / (h * h);
  return male ? 9270.0 * w / (6680.0 + 216.0 * bmi) : 9270.0 * w / (8780.0 + 244.0 * bmi);
}

double body_surface_area_m2(double w, double h) { return 0.007184 * std::pow(w, 0.425) * std::pow(h * 100.0, 0.725); }

SuvChoice parse_suv_choice(const std::string& text, const std::string& what) {
  SuvChoice c;
  if (text == "bw") c.kind = SuvKind::BodyWeight;
  else if (text == "lbm") c.kind = SuvKind::LeanBodyMass;
  else if (text == "lbm-james") c = {SuvKind::LeanBodyMass, LbmFormula::James};
  else if (text == "bsa") c.kind = SuvKind::BodySurfaceArea;
  else throw Error(what + " '" + text + "' must be bw, lbm, lbm-james or bsa");
  return c;
}

std::string suv_choice_name(const SuvChoice& c) {
  if (c.kind == SuvKind::LeanBodyMass) return c.lbm == LbmFormula::James ? "lbm-james" : "lbm";
  return c.kind == SuvKind::BodySurfaceArea ? "bsa" : "bw";
}

std::string suv_unit(const SuvChoice& c) {
  return c.kind == SuvKind::LeanBodyMass ? "SUL" : c.kind == SuvKind::BodySurfaceArea ? "SUVbsa" : "SUVbw";
}

std::string suv_figure_prefix(const std::string& units) {
  return units == "SUL" ? "SUL" : units == "SUVbsa" ? "SUVbsa " : "SUV";
}

bool is_suv_unit(const std::string& u) { return u == "SUVbw" || u == "SUL" || u == "SUVbsa"; }

double suv_conversion(const PatientBody& p, const SuvChoice& c, const std::string& who) {
  if (c.kind == SuvKind::BodyWeight) return 1.0;
  const std::string what = std::string(c.kind == SuvKind::LeanBodyMass ? "SUL" : "SUVbsa") + " of " + who;
  if (!(p.weight_kg > 0)) throw Error(what + ": PatientWeight (0010,1030) missing");
  if (!(p.size_m > 0)) throw Error(what + ": PatientSize (0010,1020) missing");
  if (c.kind == SuvKind::BodySurfaceArea) return body_surface_area_m2(p.weight_kg, p.size_m) * 1e4 / (p.weight_kg * 1000.0);
  if (p.sex != 'M' && p.sex != 'F') throw Error(what + ": PatientSex (0010,0040) missing (M or F)");
  const double lbm = lean_body_mass_kg(p.weight_kg, p.size_m, p.sex, c.lbm);
  if (!(lbm > 0)) throw Error(what + ": the lean body mass from PatientWeight and PatientSize is not > 0");
  return lbm / p.weight_kg;
}

bool express_in_suv(Volume& v, const SuvChoice& c) {
  if (v.modality != Modality::PT || !(v.suv_factor > 0.0) || !std::isfinite(v.suv_factor)) return false;
  if (v.suv_factor == 1.0 && is_suv_unit(v.units) && v.units == suv_unit(c)) return false;
  if (v.suv_factor == 1.0 && is_suv_unit(v.units) && v.units != "SUVbw")
    throw Error("PET '" + v.name + "' is in " + v.units + " already, not " + suv_unit(c));
  const double f = v.suv_factor * suv_conversion(v.patient, c, "PET '" + v.name + "'");
  v.value_scale *= f;
  v.value_offset *= f;
  v.suv_factor = 1.0;
  v.units = suv_unit(c);
  return true;
}

std::string value_units(const Volume& v) {
  return v.units.empty() ? "stored units" : v.units;
}

}  // namespace closeup
