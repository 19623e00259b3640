#include "host/frame/displays.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "host/core/error.h"
#include "host/frame/dirty_key.h"
#include "host/scene/closeup_geometry.h"
#include "host/scene/window_preset.h"

namespace closeup {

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
    int* slots[CU_MAX_CLOSEUP_VOLUMES] = {&cu.styles.x, &cu.styles.y, &cu.styles.z, &cu.styles.w};
    const int devs[CU_MAX_CLOSEUP_VOLUMES] = {cu.volumes.x, cu.volumes.y, cu.volumes.z, cu.volumes.w};
    for (int j = 0; j < cu.volume_count && j < CU_MAX_CLOSEUP_VOLUMES; ++j) {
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
        const double aspect = slice_aspect(c);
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

namespace {

void add_shading(DirtyKey& k, const Shading& s) {
  k.add(s.on);
#define CLOSEUP_SHADING_KEY(name, value) k.add(s.name);
  CLOSEUP_SHADING_TERMS(CLOSEUP_SHADING_KEY)
#undef CLOSEUP_SHADING_KEY
}

void add_tf(DirtyKey& k, const std::vector<TfPoint>& tf) {
  k.add(tf.size());
  for (const TfPoint& p : tf) k.add(p.value).add(p.r).add(p.g).add(p.b).add(p.a);
}

void add_style(DirtyKey& k, const VolumeStyle& s) {
  k.add(s.name).add(s.modality).add(s.window).add(s.window_preset).add(s.lut).add(s.fused_lut);
  add_tf(k, s.tf);
  add_shading(k, s.shading);
}

void add_closeup(DirtyKey& k, const Closeup& c) {
  // What apply_closeup_displays and make_cu_closeup's iso value read: the
  // volumes, their overrides, and the volume domain a region window is
  // taken over.
  k.add(c.kind).add(c.volumes.size());
  for (const std::string& n : c.volumes) k.add(n);
  k.add(c.iso_value).add(c.center_mm).add(c.size_mm).add(c.size_px).add(c.normal).add(c.thickness_mm);
  k.add(c.alignment).add(c.display.size());
  for (const auto& [name, d] : c.display) {
    k.add(name).add(d.window).add(d.window_preset).add(d.lut);
    add_tf(k, d.tf);
    add_shading(k, d.shading);
  }
}

}  // namespace

std::string displays_key(const Scene& scene, const DisplayVolumes& dv, int overview_axis) {
  DirtyKey k;
  k.add(dv.generation).add(dv.scene_of_device.size());
  for (size_t si : dv.scene_of_device) add_style(k, scene.volumes[si]);
  const OverviewSettings& o = scene.overview;
  k.add(o.reference).add(o.window).add(o.window_preset).add(o.lut).add(overview_axis);
  k.add(scene.closeups.size());
  for (const Closeup& c : scene.closeups) add_closeup(k, c);
  return k.str();
}

bool resolve_displays(const Scene& scene, const SceneVolumes& vols, const DisplayVolumes& dv,
                      const glm::dvec3& forward, Displays& d) {
  const Volume* ref = vols.get(scene, scene.overview.reference);
  const int axis = ref ? nearest_index_axis(*ref, forward) : -1;
  std::string key = displays_key(scene, dv, axis);
  if (key == d.key) return false;
  // The data-derived default windows: percentiles of all of a volume's
  // voxels, once per device set.
  if (d.data_windows_generation != dv.generation || d.data_windows.size() != dv.volumes.size()) {
    d.data_windows.clear();
    for (const Volume* v : dv.volumes) d.data_windows.push_back(data_window(*v));
    d.data_windows_generation = dv.generation;
  }
  auto device_of = [&](const std::string& name) {
    const int si = scene_index(scene, name);
    for (size_t j = 0; j < dv.scene_of_device.size(); ++j)
      if (int(dv.scene_of_device[j]) == si) return int(j);
    throw Error("volume '" + name + "' is not loaded");
  };
  d.shown.clear();
  for (size_t j = 0; j < dv.volumes.size(); ++j) {
    VolumeStyle style = scene.volumes[dv.scene_of_device[j]];
    if (!style.window) style.window = d.data_windows[j];  // what shown_volume would compute
    d.shown.push_back(shown_volume(style, *dv.volumes[j]));
  }
  const ShownVolume& ref_shown = d.shown[size_t(device_of(scene.overview.reference))];
  d.overview_window = overview_window(scene, vols, ref_shown, forward);
  d.overview_lut = scene.overview.lut ? *scene.overview.lut : ref_shown.lut;
  // Each closeup's volume slots, to which its own displays are applied.
  std::vector<CuCloseup> slots(scene.closeups.size());
  for (size_t i = 0; i < slots.size(); ++i) {
    const Closeup& c = scene.closeups[i];
    int dev[CU_MAX_CLOSEUP_VOLUMES] = {-1, -1, -1, -1};
    const size_t n = std::min<size_t>(c.volumes.size(), CU_MAX_CLOSEUP_VOLUMES);
    for (size_t j = 0; j < n; ++j) dev[j] = device_of(c.volumes[j]);
    slots[i].volumes = cu_int4{dev[0], dev[1], dev[2], dev[3]};
    slots[i].styles = slots[i].volumes;
    slots[i].volume_count = int(n);
    slots[i].iso_value = std::numeric_limits<float>::quiet_NaN();
  }
  apply_closeup_displays(scene, vols, scene.closeups, dv.scene_of_device, d.shown, slots);
  d.styles.clear();
  d.iso_values.clear();
  for (const CuCloseup& s : slots) {
    d.styles.push_back(s.styles);
    d.iso_values.push_back(s.iso_value);
  }
  d.key = std::move(key);
  return true;
}

}  // namespace closeup
