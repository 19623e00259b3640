#include "host/scene/twins.h"

#include <algorithm>
#include <cstdio>

#include "host/core/error.h"

namespace closeup {

void add_follow_up(Scene& scene, const FollowUpStudy& fu) {
  if (!scene.timepoints.empty()) throw Error("the scene already holds time points");
  if (fu.volumes.empty()) throw Error("the follow-up study has no volume");
  scene.timepoints = {TimePoint{fu.baseline_name, "", ""}, TimePoint{fu.name, fu.transform, fu.resolved_transform}};
  for (VolumeStyle& v : scene.volumes) v.timepoint = 0;
  for (VolumeStyle v : fu.volumes) {
    if (find_volume(scene, v.name)) throw Error("volume name '" + v.name + "' is used by the baseline and the follow-up");
    v.timepoint = 1;
    v.transform = fu.transform;
    v.resolved_transform = fu.resolved_transform;
    for (const VolumeStyle& b : scene.volumes)
      if (b.timepoint == 0 && b.modality == v.modality && !v.window && v.window_preset.empty()) {
        v.window = b.window;
        v.window_preset = b.window_preset;
        break;
      }
    scene.volumes.push_back(std::move(v));
  }
}

std::string counterpart_volume(const Scene& scene, const std::string& name, size_t to) {
  const VolumeStyle* v = find_volume(scene, name);
  if (!v) return "";
  for (const VolumeStyle& o : scene.volumes)
    if (o.timepoint == to && o.modality == v->modality) return o.name;
  return "";
}

Closeup make_twin(const Scene& scene, const Closeup& c, size_t to) {
  Closeup t = c;
  t.volumes.clear();
  t.display.clear();
  for (const std::string& n : c.volumes) {
    const std::string m = counterpart_volume(scene, n, to);
    if (m.empty() || std::find(t.volumes.begin(), t.volumes.end(), m) != t.volumes.end()) continue;
    t.volumes.push_back(m);
    if (auto it = c.display.find(n); it != c.display.end()) t.display[m] = it->second;
  }
  if (t.volumes.empty()) throw Error("the follow-up has no volume of the modalities the closeup shows");
  t.center_px.reset();
  t.radius_px.reset();
  t.size_px.reset();
  t.pinned = false;
  t.hotspot = HotspotReview::None;
  return t;
}

void add_twins(Scene& scene) {
  std::vector<Closeup> out;
  int n = 0;
  for (size_t i = 0; i < scene.closeups.size(); ++i) {
    Closeup c = scene.closeups[i];
    if (closeup_timepoint(scene, c) != 0) {
      out.push_back(c);
      continue;
    }
    ++n;
    const bool has_twin = find_twin(scene, i) >= 0;
    const bool has_counterpart = std::any_of(c.volumes.begin(), c.volumes.end(), [&](const std::string& v) {
      return !counterpart_volume(scene, v, 1).empty();
    });
    if (c.lesion.empty() && has_counterpart) {
      char id[16];
      std::snprintf(id, sizeof id, "C%d", n);
      c.lesion = id;
    }
    out.push_back(c);
    if (!has_twin && has_counterpart) out.push_back(make_twin(scene, c, 1));
  }
  scene.closeups = std::move(out);
}

void assign_lesions(Scene& scene, const std::vector<LesionPlace>& lesions, double tolerance_mm, double size_mm) {
  struct Pair {
    double d;
    size_t closeup, lesion;
  };
  std::vector<Pair> pairs;
  for (size_t i = 0; i < scene.closeups.size(); ++i) {
    const Closeup& c = scene.closeups[i];
    const bool pet = std::any_of(c.volumes.begin(), c.volumes.end(), [&](const std::string& n) {
      const VolumeStyle* v = find_volume(scene, n);
      return v && v->modality == Modality::PT;
    });
    if (!pet || closeup_timepoint(scene, c) != 0 || !c.lesion.empty()) continue;
    for (size_t k = 0; k < lesions.size(); ++k) {
      if (lesions[k].status == "new") continue;
      const double d = glm::length(scene.closeups[i].center_mm - lesions[k].at_mm);
      if (d <= tolerance_mm) pairs.push_back({d, i, k});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) { return a.d < b.d; });
  std::vector<bool> closeup_used(scene.closeups.size()), lesion_used(lesions.size());
  for (const Pair& p : pairs) {
    if (closeup_used[p.closeup] || lesion_used[p.lesion]) continue;
    closeup_used[p.closeup] = lesion_used[p.lesion] = true;
    scene.closeups[p.closeup].lesion = lesions[p.lesion].lesion;
  }
  std::string pet;
  for (const VolumeStyle& v : scene.volumes)
    if (v.timepoint == 1 && v.modality == Modality::PT && pet.empty()) pet = v.name;
  if (pet.empty()) return;
  for (const LesionPlace& l : lesions) {
    if (l.status != "new") continue;
    Closeup c;
    c.kind = CloseupKind::Volume3D;
    c.style3d = Style3D::Mip;
    c.volumes = {pet};
    c.center_mm = l.at_mm;
    c.size_mm = size_mm;
    c.rotation = overview_rotation(scene.overview);
    c.lesion = l.lesion;
    scene.closeups.push_back(c);
  }
}

std::string response_label(const Scene& scene, const Closeup& c) {
  if (scene.timepoints.empty() || c.lesion.empty()) return "";
  const size_t tp = closeup_timepoint(scene, c);
  std::string s = (tp < scene.timepoints.size() ? scene.timepoints[tp].name : "") + " " + c.lesion;
  const LesionChange* l = find_lesion(scene, c.lesion);
  if (!l || tp == 0) return s;
  if (l->status != "matched") s += " " + l->status;
  if (!l->category.empty()) s += " " + l->category;
  if (l->suvpeak_change_pct) {
    char buf[32];
    std::snprintf(buf, sizeof buf, " %+.0f%%", *l->suvpeak_change_pct);
    s += buf;
  }
  return s;
}

bool copy_view(const Closeup& a, Closeup& b) {
  if (a.kind != b.kind) return false;  // a twin turned into the other kind has its own view
  const bool same = b.center_mm == a.center_mm && b.size_mm == a.size_mm && b.rotation == a.rotation &&
                    b.alignment == a.alignment && b.normal == a.normal && b.thickness_mm == a.thickness_mm;
  if (same) return false;
  b.center_mm = a.center_mm;
  b.size_mm = a.size_mm;
  b.rotation = a.rotation;
  b.alignment = a.alignment;
  b.normal = a.normal;
  b.thickness_mm = a.thickness_mm;
  return true;
}

bool follow_twin(Scene& scene, size_t from) {
  if (from >= scene.closeups.size()) return false;
  const int t = find_twin(scene, from);
  return t >= 0 && copy_view(scene.closeups[from], scene.closeups[size_t(t)]);
}

}  // namespace closeup
