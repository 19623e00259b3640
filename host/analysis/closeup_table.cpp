#include "host/analysis/closeup_table.h"

#include <cstdio>
#include <set>

#include "host/core/error.h"

namespace closeup {

std::vector<CloseupRow> closeup_rows(const Scene& scene, const VolumeLookup& volume, const MtvThreshold& t) {
  std::vector<CloseupRow> rows;
  std::set<std::string> warned;
  for (size_t i = 0; i < scene.closeups.size(); ++i) {
    const Closeup& c = scene.closeups[i];
    CloseupRow r;
    r.index = int(i);
    r.kind = closeup_kind_name(c.kind);
    r.style = c.kind == CloseupKind::Volume3D ? style3d_name(c.style3d) : style2d_name(c.style2d);
    r.annotation = c.annotation;
    const Volume* pet = nullptr;
    for (const std::string& n : c.volumes) {
      const VolumeStyle* st = find_volume(scene, n);
      const std::string m = st && st->modality != Modality::Other ? modality_name(st->modality) : n;
      if (r.modalities.find(m) == std::string::npos) r.modalities += (r.modalities.empty() ? "" : "+") + m;
      if (!pet && st && st->modality == Modality::PT) pet = volume(n);
    }
    if (pet) {
      const SuvGrid g(*pet);
      if (!g.units().suv && warned.insert(pet->name).second)
        warn("PET '" + pet->name + "' has no SUV factor: its figures are in its stored units (" +
             (g.units().units.empty() ? std::string("as stored") : g.units().units) + ")");
      QuantitationRequest req;
      req.threshold = t;
      r.q = quantify_closeup(c, g, req);
      r.measured = true;
      // The scene's name for the volume, not the file's.
      for (const std::string& n : c.volumes)
        if (volume(n) == pet) {
          r.q.volume = n;
          break;
        }
    }
    rows.push_back(r);
  }
  return rows;
}

namespace {

std::string num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", x);
  return buf;
}

bool has_lesion(const CloseupRow& r) { return r.measured && r.q.has_lesion; }
bool has_region(const CloseupRow& r) { return has_lesion(r) && !r.q.lesion.region.empty(); }

}  // namespace

std::string figure_cell(const CloseupRow& r, const std::string& f) {
  char buf[32];
  auto one = [&](double x) {
    std::snprintf(buf, sizeof buf, "%.1f", x);
    return std::string(buf);
  };
  if (!r.measured || r.q.domain_voxels == 0) return "-";
  if (f == "domain_suvmax") return one(r.q.domain_suvmax);
  if (!has_lesion(r)) return "-";
  if (f == "suvmax") return one(r.q.suvmax);
  if (f == "suvpeak") return r.q.has_peak ? one(r.q.suvpeak) : "-";
  if (!has_region(r)) return "-";
  if (f == "suvmean") return one(r.q.lesion.suvmean);
  if (f == "mtv") return one(r.q.lesion.mtv_ml);
  if (f == "tlg") return one(r.q.lesion.tlg);
  throw Error("unknown figure '" + f + "'");
}

std::string row_note(const CloseupRow& r) {
  if (!r.measured) return "";
  if (r.q.domain_voxels == 0) return "shows none of the PET";
  if (!r.q.physiological.empty()) return "physiological uptake only (" + r.q.physiological + ")";
  return "";
}

std::string rows_csv(const std::vector<CloseupRow>& rows) {
  std::string s = "closeup,kind,volume,suvmax,suvpeak,suvmean,mtv_ml,tlg,domain_suvmax\n";
  for (const CloseupRow& r : rows) {
    s += std::to_string(r.index) + "," + r.kind + ",";
    const bool shown = r.measured && r.q.domain_voxels > 0;
    if (r.measured) {
      // Volume names are the scene's: quote one that holds a comma or quote.
      std::string v = r.q.volume;
      if (v.find_first_of(",\"\n") != std::string::npos) {
        std::string e = "\"";
        for (char ch : v) e += ch == '"' ? std::string("\"\"") : std::string(1, ch);
        v = e + "\"";
      }
      s += v;
    }
    s += ",";
    const bool lesion = shown && has_lesion(r), l = shown && has_region(r);
    s += (lesion ? num(r.q.suvmax) : "") + ",";
    s += (lesion && r.q.has_peak ? num(r.q.suvpeak) : "") + ",";
    s += (l ? num(r.q.lesion.suvmean) : "") + "," + (l ? num(r.q.lesion.mtv_ml) : "") + "," +
         (l ? num(r.q.lesion.tlg) : "") + "," + (shown ? num(r.q.domain_suvmax) : "") + "\n";
  }
  return s;
}

std::string rows_table(const std::vector<CloseupRow>& rows) {
  std::string s;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%-8s %-4s %-8s %-10s %8s %8s %8s %9s %9s %10s  %s\n", "closeup", "kind", "shows",
                "volume", "SUVmax", "SUVpeak", "SUVmean", "MTV ml", "TLG", "domain max", "note");
  s += buf;
  for (const CloseupRow& r : rows) {
    std::snprintf(buf, sizeof buf, "%-8d %-4s %-8s %-10s %8s %8s %8s %9s %9s %10s  %s\n", r.index, r.kind.c_str(),
                  r.modalities.c_str(), r.measured ? r.q.volume.c_str() : "-", figure_cell(r, "suvmax").c_str(),
                  figure_cell(r, "suvpeak").c_str(), figure_cell(r, "suvmean").c_str(), figure_cell(r, "mtv").c_str(),
                  figure_cell(r, "tlg").c_str(), figure_cell(r, "domain_suvmax").c_str(), row_note(r).c_str());
    s += buf;
  }
  return s;
}

}  // namespace closeup
