#include "host/frame/scene_volumes.h"

#include <algorithm>
#include <functional>

#include "host/core/error.h"
#include "host/io/suv.h"
#include "host/io/transform_io.h"
#include "host/io/volume_io.h"
#include "host/frame/dirty_key.h"
#include "host/scene/display.h"
#include "host/scene/window_preset.h"

namespace closeup {

int scene_index(const Scene& s, const std::string& name) {
  for (size_t i = 0; i < s.volumes.size(); ++i)
    if (s.volumes[i].name == name) return int(i);
  return -1;
}

const Volume* SceneVolumes::get(const Scene& s, const std::string& name) const {
  const int i = scene_index(s, name);
  return i < 0 || size_t(i) >= by_index.size() ? nullptr : by_index[size_t(i)].get();
}

std::vector<size_t> used_volumes(const Scene& scene) {
  std::vector<bool> used(scene.volumes.size(), false);
  auto mark = [&](const std::string& name) {
    const int i = scene_index(scene, name);
    if (i < 0) throw Error("scene names no volume '" + name + "'");
    used[size_t(i)] = true;
  };
  mark(scene.overview.reference);
  for (const Closeup& c : scene.closeups)
    for (const std::string& n : c.volumes) mark(n);
  std::vector<size_t> out;
  for (size_t i = 0; i < used.size(); ++i)
    if (used[i]) out.push_back(i);
  return out;
}

SceneVolumes load_scene_volumes(const Scene& scene) {
  SceneVolumes sv;
  sv.by_index.resize(scene.volumes.size());
  for (size_t i : used_volumes(scene)) {
    const VolumeStyle& st = scene.volumes[i];
    const std::string& path = st.resolved_path.empty() ? st.path : st.resolved_path;
    auto v = std::make_unique<Volume>(load_volume(path, st.name, st.modality));
    v->modality = st.modality;
    // A PET with a known SUV factor is shown in the scene's SUV everywhere (docs/design.md).
    express_in_suv(*v, parse_suv_choice(scene.suv, "suv"));
    if (!st.transform.empty())
      v->registration = load_transform(st.resolved_transform.empty() ? st.transform : st.resolved_transform);
    sv.by_index[i] = std::move(v);
  }
  return sv;
}

std::vector<std::string> unit_notes(const Scene& scene, const SceneVolumes& vols) {
  std::vector<std::string> notes;
  for (size_t i = 0; i < scene.volumes.size() && i < vols.by_index.size(); ++i) {
    const Volume* v = vols.by_index[i].get();
    if (!v || v->modality != Modality::PT || v->units == "SUVbw") continue;
    const std::string u = value_units(*v);
    if (is_suv_unit(u)) {
      notes.push_back("PET '" + scene.volumes[i].name + "' is shown in " + u +
                      ": its values, windows, iso values, raw outputs and labels");
      continue;
    }
    notes.push_back("PET '" + scene.volumes[i].name + "' has no SUV factor" +
                    (v->suv_problem.empty() ? std::string() : " (" + v->suv_problem + ")") +
                    ": its values, windows and labels are in " + u + ", not SUV");
  }
  return notes;
}

ShownVolume shown_volume(const VolumeStyle& style, const Volume& v) {
  ShownVolume s;
  s.modality = style.modality;
  s.window = style.window ? *style.window : data_window(v);
  const VolumeStyle d = default_style(style.modality);
  s.lut = style.lut ? *style.lut : *d.lut;
  s.fused_lut = style.fused_lut ? *style.fused_lut : *d.fused_lut;
  s.tf = make_tf_table(style.tf.empty() ? default_tf(style.modality, s.window) : style.tf);
  s.shading = resolve_shading(shading_defaults(style.modality), style.shading);
  return s;
}

namespace {

std::optional<glm::dvec2> cached(const SceneVolumes& vols, const std::string& key,
                                 const std::function<std::optional<glm::dvec2>()>& derive) {
  auto it = vols.derived_windows.find(key);
  if (it == vols.derived_windows.end()) it = vols.derived_windows.emplace(key, derive()).first;
  return it->second;
}

}  // namespace

glm::dvec2 overview_window(const Scene& scene, const SceneVolumes& vols, const ShownVolume& reference_shown,
                           const glm::dvec3& forward) {
  const OverviewSettings& o = scene.overview;
  if (o.window) return *o.window;
  const bool auto_window = o.window_preset == kAutoWindow;
  if (reference_shown.modality == Modality::PT && !auto_window) return reference_shown.window;
  const int si = scene_index(scene, o.reference);
  const Volume* v = vols.get(scene, o.reference);
  if (!v) return reference_shown.window;
  const int axis = nearest_index_axis(*v, forward);
  DirtyKey k;
  k.add(std::string("overview")).add(si).add(axis).add(v->value_scale).add(v->value_offset).add(v->voxel_count());
  const std::optional<glm::dvec2> w =
      cached(vols, k.str(), [&] { return quantile_window(*v, axis_mip(*v, forward)); });
  return w ? *w : reference_shown.window;
}

void apply_closeup_displays(const Scene& scene, const SceneVolumes& vols, const std::vector<Closeup>& closeups,
                            const std::vector<size_t>& scene_of_device, std::vector<ShownVolume>& shown,
                            std::vector<CuCloseup>& cus) {
  for (size_t ci = 0; ci < closeups.size() && ci < cus.size(); ++ci) {
    const Closeup& c = closeups[ci];
    CuCloseup& cu = cus[ci];
    int* slots[4] = {&cu.styles.x, &cu.styles.y, &cu.styles.z, &cu.styles.w};
    const int devs[4] = {cu.volumes.x, cu.volumes.y, cu.volumes.z, cu.volumes.w};
    for (int j = 0; j < cu.volume_count && j < 4; ++j) {
      const size_t si = scene_of_device[size_t(devs[j])];
      const VolumeStyle& style = scene.volumes[si];
      const auto it = c.display.find(style.name);
      const DisplayOverride none;
      const DisplayOverride& d = it == c.display.end() ? none : it->second;
      // "auto" (the closeup's own, else the volume's when the closeup gives
      // no window) takes the window from the closeup's region.
      const bool region = d.window ? false
                          : !d.window_preset.empty() ? d.window_preset == kAutoWindow
                                                     : !style.window && style.window_preset == kAutoWindow;
      if (d.empty() && !region) continue;
      ShownVolume s = shown[size_t(devs[j])];
      const glm::dvec2 before = s.window;
      if (d.window) s.window = *d.window;
      if (region) {
        const Volume& v = *vols.by_index[si];
        const double aspect = c.size_px ? c.size_px->y / std::max(1e-9, c.size_px->x) : 1.0;
        DirtyKey k;
        k.add(std::string("closeup")).add(si).add(int(c.kind)).add(c.center_mm).add(c.size_mm).add(aspect);
        if (c.kind == CloseupKind::Slice2D) k.add(c.normal).add(c.thickness_mm).add(int(c.alignment));
        if (auto w = cached(vols, k.str(), [&] { return quantile_window(v, region_values(v, c, aspect)); }))
          s.window = *w;
      }
      if (d.lut) s.lut = *d.lut;
      if (!d.shading.empty()) s.shading = resolve_shading(s.shading.value_or(shading_defaults(s.modality)), d.shading);
      if (!d.tf.empty())
        s.tf = make_tf_table(d.tf);
      else if (s.window != before && style.tf.empty())
        s.tf = make_tf_table(default_tf(style.modality, s.window));
      if (j == 0 && !c.iso_value) cu.iso_value = float(0.5 * (s.window.x + s.window.y));
      *slots[j] = int(shown.size());
      shown.push_back(std::move(s));
    }
  }
}

}  // namespace closeup
