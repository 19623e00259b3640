#include "host/analysis/response.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "host/core/error.h"
#include "host/io/suv.h"

namespace closeup {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Ties at the thresholds (exactly 30%, exactly 0.8 SUL) are decided as the
// rules say, not by rounding: comparisons allow this relative slack.
constexpr double kTie = 1e-9;

bool can_read_sul(const Volume& v) {
  if (v.units == "SUL") return true;
  const PatientBody& p = v.patient;
  return v.suv_factor > 0 && p.weight_kg > 0 && p.size_m > 0 && (p.sex == 'M' || p.sex == 'F');
}

// A copy of the PET in the chosen SUV (its own factor and patient).
Volume in_units(const Volume& pet, bool sul, const std::string& who) {
  if (!pet_units(pet).suv)
    throw Error("response: the " + who + " PET '" + pet.name + "' has no SUV factor" +
                (pet.suv_problem.empty() ? "" : " (" + pet.suv_problem + ")"));
  Volume v = pet;
  SuvChoice c;
  if (sul) c.kind = SuvKind::LeanBodyMass;
  if (sul || v.units != "SUVbw") express_in_suv(v, c);
  return v;
}

double pct(double b, double f) { return b > 0 ? 100.0 * (f - b) / b : kNaN; }

LesionAtTime at_time(const Hotspot& h) {
  return {true, h.suvmax, h.suvpeak, h.mtv_ml, h.tlg, h.max_mm};
}

// A lesion without a hotspot at follow-up, measured where the registration
// puts it: the highest voxel and 1 cm^3 sphere mean with centres within
// `radius_mm` of `at_mm` (the follow-up's world).
LesionAtTime measure_at(const SuvGrid& g, const glm::dvec3& at_mm, double radius_mm) {
  LesionAtTime m;
  m.at_mm = at_mm;
  const glm::dmat4 w2i = g.volume().world_to_voxel();
  const glm::dvec3 c(w2i * glm::dvec4(at_mm, 1.0));
  const glm::ivec3 n = g.volume().dims;
  const glm::dvec3 sp = g.volume().spacing();
  glm::ivec3 lo, hi;
  for (int a = 0; a < 3; ++a) {
    const double r = radius_mm / sp[a] + 1;
    lo[a] = std::clamp(int(std::floor(c[a] - r)), 0, n[a] - 1);
    hi[a] = std::clamp(int(std::ceil(c[a] + r)), 0, n[a] - 1);
  }
  for (int k = lo.z; k <= hi.z; ++k)
    for (int j = lo.y; j <= hi.y; ++j)
      for (int i = lo.x; i <= hi.x; ++i) {
        const size_t at = g.volume().index(i, j, k);
        if (glm::length(g.world(at) - at_mm) > radius_mm) continue;
        m.suvmax = std::max(m.suvmax, g.suv(at));
        const double peak = g.peak_mean(at);
        if (peak > m.suvpeak) {
          m.suvpeak = peak;
          m.at_mm = g.world(at);
        }
      }
  return m;
}

std::vector<Hotspot> lesions_of(const HotspotResult& r) {
  std::vector<Hotspot> out;
  for (const Hotspot& h : r.hotspots)
    if (!h.physiological()) out.push_back(h);
  std::stable_sort(out.begin(), out.end(), [](const Hotspot& a, const Hotspot& b) { return a.suvpeak > b.suvpeak; });
  return out;
}

// Pairs (baseline index, follow-up index) within the tolerance, nearest first, each used once.
std::vector<std::pair<int, int>> match(const std::vector<Hotspot>& base, const std::vector<glm::dvec3>& fu_in_base,
                                       double tolerance_mm) {
  struct Candidate {
    double d;
    int b, f;
  };
  std::vector<Candidate> c;
  for (size_t b = 0; b < base.size(); ++b)
    for (size_t f = 0; f < fu_in_base.size(); ++f) {
      const double d = glm::length(base[b].max_mm - fu_in_base[f]);
      if (d <= tolerance_mm) c.push_back({d, int(b), int(f)});
    }
  std::stable_sort(c.begin(), c.end(), [](const Candidate& x, const Candidate& y) { return x.d < y.d; });
  std::vector<bool> used_b(base.size()), used_f(fu_in_base.size());
  std::vector<std::pair<int, int>> pairs;
  for (const Candidate& x : c)
    if (!used_b[x.b] && !used_f[x.f]) {
      used_b[x.b] = used_f[x.f] = true;
      pairs.push_back({x.b, x.f});
    }
  return pairs;
}

void fill_changes(LesionResponse& l) {
  l.suvmax_change_pct = pct(l.baseline.suvmax, l.follow_up.suvmax);
  l.suvpeak_change_pct = pct(l.baseline.suvpeak, l.follow_up.suvpeak);
  l.mtv_change_pct = pct(l.baseline.mtv_ml, l.follow_up.mtv_ml);
  l.tlg_change_pct = pct(l.baseline.tlg, l.follow_up.tlg);
}

// The lesions of both scans, matched, with their figures and categories.
std::vector<LesionResponse> pair_lesions(const HotspotResult& b, const HotspotResult& f, const SuvGrid& fu_grid,
                                         const glm::dmat4& f2b, double tolerance_mm) {
  const std::vector<Hotspot> base = lesions_of(b), fu = lesions_of(f);
  std::vector<glm::dvec3> fu_in_base;
  for (const Hotspot& h : fu) fu_in_base.push_back(glm::dvec3(f2b * glm::dvec4(h.max_mm, 1.0)));
  const std::vector<std::pair<int, int>> pairs = match(base, fu_in_base, tolerance_mm);
  const glm::dmat4 b2f = glm::inverse(f2b);
  std::vector<LesionResponse> out;
  std::vector<bool> fu_used(fu.size());
  for (size_t i = 0; i < base.size(); ++i) {
    LesionResponse l;
    l.id = int(out.size()) + 1;
    l.measurable = base[i].suvpeak >= b.threshold;
    l.baseline = at_time(base[i]);
    const auto p = std::find_if(pairs.begin(), pairs.end(), [&](const auto& x) { return x.first == int(i); });
    if (p != pairs.end()) {
      l.follow_up = at_time(fu[p->second]);
      l.follow_up_in_baseline_mm = fu_in_base[p->second];
      l.match_distance_mm = glm::length(l.follow_up_in_baseline_mm - l.baseline.at_mm);
      fu_used[p->second] = true;
    } else {
      l.status = LesionStatus::Gone;
      const double radius = std::clamp(0.5 * glm::length(base[i].hi_mm - base[i].lo_mm), 5.0, tolerance_mm);
      l.follow_up = measure_at(fu_grid, glm::dvec3(b2f * glm::dvec4(base[i].max_mm, 1.0)), radius);
      l.follow_up_in_baseline_mm = l.baseline.at_mm;
    }
    fill_changes(l);
    l.category = percist_category(l.baseline.suvpeak, l.follow_up.suvpeak, f.liver.mean, false);
    out.push_back(l);
  }
  for (size_t j = 0; j < fu.size(); ++j) {
    if (fu_used[j]) continue;
    LesionResponse l;
    l.id = int(out.size()) + 1;
    l.status = LesionStatus::New;
    l.follow_up = at_time(fu[j]);
    l.follow_up_in_baseline_mm = fu_in_base[j];
    fill_changes(l);
    l.category = Percist::PMD;
    out.push_back(l);
  }
  return out;
}

}  // namespace

const char* percist_name(Percist p) {
  switch (p) {
    case Percist::CMR: return "CMR";
    case Percist::PMR: return "PMR";
    case Percist::SMD: return "SMD";
    case Percist::PMD: return "PMD";
    case Percist::NE: return "NE";
  }
  return "NE";
}

const char* lesion_status_name(LesionStatus s) {
  return s == LesionStatus::New ? "new" : s == LesionStatus::Gone ? "gone" : "matched";
}

Percist percist_category(double b, double f, double follow_up_liver_mean, bool is_new) {
  if (is_new) return Percist::PMD;
  if (f <= follow_up_liver_mean) return Percist::CMR;
  if (!(b > 0)) return Percist::NE;
  const double change = f - b;
  if (change > b * kPercistRelative * (1 + kTie) && change > kPercistAbsolute * (1 + kTie)) return Percist::PMD;
  if (-change >= b * kPercistRelative * (1 - kTie) && -change >= kPercistAbsolute * (1 - kTie)) return Percist::PMR;
  return Percist::SMD;
}

Percist percist_patient_category(const ResponseResult& r) {
  bool any_new = false, all_cmr = true, any_measurable = false;
  for (const LesionResponse& l : r.lesions) {
    any_new |= l.status == LesionStatus::New;
    if (l.status != LesionStatus::New && l.measurable) {
      any_measurable = true;
      all_cmr &= l.category == Percist::CMR;
    }
  }
  if (any_new) return Percist::PMD;
  if (!any_measurable) return Percist::NE;
  if (all_cmr) return Percist::CMR;
  // The hottest lesions' rule, CMR already decided above.
  return percist_category(r.baseline_hottest_peak, r.follow_up_hottest_peak, -std::numeric_limits<double>::infinity(),
                          false);
}

ResponseResult assess_response(const Volume& baseline_pet, const Volume& follow_up_pet,
                               const glm::dmat4& follow_up_to_baseline, const ResponseOptions& opt) {
  const bool sul_b = can_read_sul(baseline_pet), sul_f = can_read_sul(follow_up_pet);
  if ((baseline_pet.units == "SUL" && !sul_f) || (follow_up_pet.units == "SUL" && !sul_b))
    throw Error("response: one PET is in SUL and the other cannot be read in SUL (PatientSize, PatientSex)");
  const bool sul = !opt.force_suvbw && sul_b && sul_f;
  const Volume b = in_units(baseline_pet, sul, "baseline");
  const Volume f = in_units(follow_up_pet, sul, "follow-up");
  HotspotOptions hb, hf;
  hb.percist = hf.percist = true;
  hb.liver_mm = opt.baseline_liver_mm;
  hf.liver_mm = opt.follow_up_liver_mm;
  const HotspotResult rb = find_hotspots(b, hb), rf = find_hotspots(f, hf);

  ResponseResult r;
  r.units = sul ? "SUL" : "SUVbw";
  r.baseline_liver = rb.liver;
  r.follow_up_liver = rf.liver;
  r.baseline_threshold = rb.threshold;
  r.follow_up_threshold = rf.threshold;
  const SuvGrid fg(f);
  r.lesions = pair_lesions(rb, rf, fg, follow_up_to_baseline, opt.match_tolerance_mm);
  for (const LesionResponse& l : r.lesions) {
    if (l.status != LesionStatus::New && l.measurable && l.baseline.suvpeak > r.baseline_hottest_peak) {
      r.baseline_hottest_peak = l.baseline.suvpeak;
      r.baseline_hottest_id = l.id;
    }
    if (l.follow_up.present && l.follow_up.suvpeak > r.follow_up_hottest_peak) {
      r.follow_up_hottest_peak = l.follow_up.suvpeak;
      r.follow_up_hottest_id = l.id;
    }
  }
  r.hottest_change_pct = pct(r.baseline_hottest_peak, r.follow_up_hottest_peak);
  r.patient = percist_patient_category(r);
  return r;
}

std::string response_csv(const ResponseResult& r) {
  std::string s =
      "lesion,status,measurable,baseline_suvmax,baseline_suvpeak,baseline_mtv_ml,baseline_tlg,"
      "follow_up_suvmax,follow_up_suvpeak,follow_up_mtv_ml,follow_up_tlg,"
      "suvmax_change_pct,suvpeak_change_pct,mtv_change_pct,tlg_change_pct,"
      "baseline_x_mm,baseline_y_mm,baseline_z_mm,follow_up_x_mm,follow_up_y_mm,follow_up_z_mm,percist,units\n";
  auto num = [&s](bool present, double v) {
    s += ',';
    if (!present || !std::isfinite(v)) return;
    char b[32];
    std::snprintf(b, sizeof b, "%.4g", v + 0.0);
    s += b;
  };
  auto row = [&](const std::string& name, const std::string& status, const std::string& measurable,
                 const LesionAtTime& b, bool has_b, const LesionAtTime& f, bool has_f, const double change[4],
                 Percist p) {
    s += name + ',' + status + ',' + measurable;
    for (double v : {b.suvmax, b.suvpeak, b.mtv_ml, b.tlg}) num(has_b, v);
    for (double v : {f.suvmax, f.suvpeak, f.mtv_ml, f.tlg}) num(has_f, v);
    for (int c = 0; c < 4; ++c) num(true, change[c]);
    for (int a = 0; a < 3; ++a) num(has_b, b.at_mm[a]);
    for (int a = 0; a < 3; ++a) num(has_f, f.at_mm[a]);
    s += ',';
    s += percist_name(p);
    s += ',' + r.units + '\n';
  };
  LesionAtTime hb, hf;  // the patient: the hottest lesions' figures, MTV and TLG summed
  for (const LesionResponse& l : r.lesions) {
    const double change[4] = {l.suvmax_change_pct, l.suvpeak_change_pct, l.mtv_change_pct, l.tlg_change_pct};
    std::string name = "L";
    name += std::to_string(l.id);
    row(name, lesion_status_name(l.status), l.measurable ? "yes" : "no", l.baseline,
        l.status != LesionStatus::New, l.follow_up, true, change, l.category);
    if (l.id == r.baseline_hottest_id) hb = {true, l.baseline.suvmax, l.baseline.suvpeak, 0, 0, l.baseline.at_mm};
    if (l.id == r.follow_up_hottest_id) hf = {true, l.follow_up.suvmax, l.follow_up.suvpeak, 0, 0, l.follow_up.at_mm};
  }
  for (const LesionResponse& l : r.lesions) {
    hb.mtv_ml += l.baseline.mtv_ml, hb.tlg += l.baseline.tlg;
    hf.mtv_ml += l.follow_up.mtv_ml, hf.tlg += l.follow_up.tlg;
  }
  const double change[4] = {pct(hb.suvmax, hf.suvmax), r.hottest_change_pct, pct(hb.mtv_ml, hf.mtv_ml),
                            pct(hb.tlg, hf.tlg)};
  row("patient", "", "", hb, r.baseline_hottest_id > 0, hf, r.follow_up_hottest_id > 0, change, r.patient);
  return s;
}

std::string response_table(const ResponseResult& r) {
  const std::string u = r.units == "SUL" ? "SUL" : "SUV";
  std::string s;
  char b[256];
  for (const LesionResponse& l : r.lesions) {
    const bool has_b = l.status != LesionStatus::New;
    char change[16] = "new";
    if (std::isfinite(l.suvpeak_change_pct)) std::snprintf(change, sizeof change, "%+.0f%%", l.suvpeak_change_pct);
    std::snprintf(b, sizeof b, "L%-2d %-7s  %speak %5.2f -> %5.2f (%5s)  MTV %6.1f -> %6.1f ml  %s\n", l.id,
                  lesion_status_name(l.status), u.c_str(), has_b ? l.baseline.suvpeak : 0.0, l.follow_up.suvpeak,
                  change, l.baseline.mtv_ml, l.follow_up.mtv_ml, percist_name(l.category));
    s += b;
  }
  std::snprintf(b, sizeof b, "patient: %s (hottest %speak %.2f -> %.2f, %+.0f%%; %s liver %.2f / %.2f)\n",
                percist_name(r.patient), u.c_str(), r.baseline_hottest_peak, r.follow_up_hottest_peak,
                std::isfinite(r.hottest_change_pct) ? r.hottest_change_pct : 0.0, r.units.c_str(),
                r.baseline_liver.mean, r.follow_up_liver.mean);
  return s + b;
}

}  // namespace closeup
