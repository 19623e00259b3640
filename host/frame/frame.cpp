#include "host/frame/frame.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <stdexcept>

#include "host/scene/closeup_geometry.h"
#include "host/scene/display.h"
#include "host/core/error.h"
#include "host/frame/text_overlay.h"
#include "host/io/transform_io.h"
#include "host/io/volume_io.h"
#include "layout/fan.h"
#include "layout/geometry.h"
#include "layout/shadow.h"

namespace closeup {

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

int scene_index(const Scene& s, const std::string& name) {
  for (size_t i = 0; i < s.volumes.size(); ++i)
    if (s.volumes[i].name == name) return int(i);
  return -1;
}

// A stable text key of the inputs of a pass, for dirty tracking.
template <class T>
void put(std::ostringstream& s, const T& v) {
  s.write(reinterpret_cast<const char*>(&v), sizeof v);
}

}  // namespace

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
    if (!st.transform.empty())
      v->registration = load_transform(st.resolved_transform.empty() ? st.transform : st.resolved_transform);
    sv.by_index[i] = std::move(v);
  }
  return sv;
}

ShownVolume shown_volume(const VolumeStyle& style, const Volume& v) {
  ShownVolume s;
  s.modality = style.modality;
  s.window = style.window ? *style.window : data_window(v);
  const VolumeStyle d = default_style(style.modality);
  s.lut = style.lut ? *style.lut : *d.lut;
  s.fused_lut = style.fused_lut ? *style.fused_lut : *d.fused_lut;
  s.tf = make_tf_table(style.tf.empty() ? default_tf(style.modality, s.window) : style.tf);
  return s;
}

std::string closeup_label(const Closeup& c, const Scene& scene, const SceneVolumes& vols, double magnification) {
  std::string mods;
  double suvmax = std::numeric_limits<double>::quiet_NaN();
  for (const std::string& n : c.volumes) {
    const VolumeStyle* st = find_volume(scene, n);
    const std::string m = st ? (st->modality == Modality::Other ? n : modality_name(st->modality)) : n;
    if (mods.find(m) == std::string::npos) mods += (mods.empty() ? "" : "+") + m;
    const Volume* v = vols.get(scene, n);
    if (v && v->modality == Modality::PT && v->suv_factor > 0 && std::isnan(suvmax)) {
      const double r = c.kind == CloseupKind::Volume3D ? 0.5 * c.size_mm : 0.5 * c.size_mm;
      suvmax = max_in_sphere(*v, c.center_mm, r) * v->suv_factor;
    }
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, "  %.1fx", magnification);
  std::string s = mods + buf;
  if (!std::isnan(suvmax)) {
    std::snprintf(buf, sizeof buf, "  SUVmax %.1f", suvmax);
    s += buf;
  }
  if (!c.annotation.empty()) s += "\n" + c.annotation;
  return s;
}

FrameRenderer::FrameRenderer(ClContext& cl)
    : cl_(cl), overview_(cl), closeups_(cl),
      composite_(cl.kernel("composite.cl", "", "composite")) {
  comp_ = cl.buffer(CL_MEM_READ_ONLY, sizeof(CuComposite));
  warm_up();
}

void FrameRenderer::warm_up() {
  // A tiny scene that takes every pass once with the local sizes real
  // frames use: overview, closeup IDs, a 3D and a 2D closeup, the composite.
  const uint8_t raw[8] = {0, 1, 2, 3, 4, 5, 6, 7};
  Scene s;
  s.image = {32, 32};
  VolumeStyle v;
  v.name = "warm-up";
  v.modality = Modality::Other;
  s.volumes = {v};
  s.overview.reference = v.name;
  Closeup c3;
  c3.kind = CloseupKind::Volume3D;
  c3.volumes = {v.name};
  c3.center_px = glm::dvec2(8, 8);
  c3.radius_px = 6;
  c3.size_mm = 2;
  Closeup c2 = c3;
  c2.kind = CloseupKind::Slice2D;
  c2.center_px = glm::dvec2(24, 24);
  c2.size_px = glm::dvec2(10, 10);
  s.closeups = {c3, c2};
  SceneVolumes vols;
  vols.by_index.push_back(std::make_unique<Volume>(
      make_volume<uint8_t>(v.name, Modality::Other, {2, 2, 2}, glm::dmat4(1.0), raw)));
  FrameOptions fo;
  fo.run_layout = false;
  render(s, vols, fo);
  // Forget the tiny frame: the first real one re-uploads and re-casts.
  device_.reset();
  device_set_.clear();
  invalidate();
}

Frame FrameRenderer::render(const Scene& scene, const SceneVolumes& vols, const FrameOptions& opt) {
  Frame f;
  const int W = scene.image.width, H = scene.image.height;
  const Volume* ref = vols.get(scene, scene.overview.reference);
  if (!ref) throw Error("overview reference '" + scene.overview.reference + "' is not loaded");
  f.camera = make_overview_camera(scene.overview, *ref, W, H);

  // Device volumes: those in use, uploaded once while the set is the same.
  std::vector<const Volume*> set;
  std::vector<size_t> scene_of;
  for (size_t i : used_volumes(scene)) {
    set.push_back(vols.by_index[i].get());
    scene_of.push_back(i);
  }
  if (set != device_set_ || !device_) {
    device_.reset();
    device_ = std::make_unique<DeviceVolumes>(cl_, set);
    device_set_ = set;
    overview_key_.clear();
    closeups_key_.clear();
  }
  auto device_index = [&](const std::string& name) {
    const int si = scene_index(scene, name);
    for (size_t j = 0; j < scene_of.size(); ++j)
      if (int(scene_of[j]) == si) return int(j);
    throw Error("volume '" + name + "' is not loaded");
  };
  shown_.clear();
  for (size_t j = 0; j < set.size(); ++j) shown_.push_back(shown_volume(scene.volumes[scene_of[j]], *set[j]));

  // 1. Overview, re-cast only when its inputs changed.
  const int ref_dev = device_index(scene.overview.reference);
  OverviewRequest req;
  req.volume = ref_dev;
  req.step = scene.overview.step;
  req.window = scene.overview.window ? *scene.overview.window : shown_[size_t(ref_dev)].window;
  req.lut = scene.overview.lut ? *scene.overview.lut : shown_[size_t(ref_dev)].lut;
  req.raw = true;  // the layout reads the value (foreground) and picking the positions
  {
    std::ostringstream k;
    put(k, f.camera.center); put(k, f.camera.forward); put(k, f.camera.up); put(k, f.camera.pixel_mm);
    put(k, W); put(k, H); put(k, f.camera.perspective); put(k, req.volume); put(k, req.step);
    put(k, req.window); put(k, req.lut);
    if (k.str() != overview_key_) {
      const auto t0 = Clock::now();
      overview_.run(f.camera, *device_, req);
      overview_image_ = overview_.read();
      f.timings.overview_ms = ms_since(t0);
      f.timings.overview_cast = true;
      overview_key_ = k.str();
      // Foreground: rays that met the volume and show more than the
      // window's floor: the body, not the volume's box.
      foreground_.assign(size_t(W) * H, 0);
      const double lo = req.window.x + 0.02 * (req.window.y - req.window.x);
      for (size_t i = 0; i < foreground_.size(); ++i)
        foreground_[i] = overview_image_.value[i] > lo ? 255 : 0;
    }
  }

  // 2. Layout of the screen domains.
  f.closeups = scene.closeups;
  const auto t_layout = Clock::now();
  if (opt.run_layout && !f.closeups.empty()) {
    layout::Input in;
    in.width = W;
    in.height = H;
    in.overview_hull = layout::convex_hull_of_mask(foreground_.data(), W, H, 128);
    in.params.c_c *= scene.layout.c_c;
    in.params.c_d *= scene.layout.c_d;
    in.params.c_a *= scene.layout.c_a;
    in.params.min_size_frac = scene.layout.min_size_frac;
    in.params.max_size_frac = scene.layout.max_size_frac;
    for (size_t i = 0; i < f.closeups.size(); ++i) {
      const Closeup& c = f.closeups[i];
      layout::Item it;
      it.id = int(i);
      it.shape = c.kind == CloseupKind::Volume3D ? layout::Shape::Circle : layout::Shape::Rect;
      it.anchor_px = f.camera.project(c.center_mm);
      it.importance = c.importance;
      it.pinned = c.pinned && c.center_px.has_value();
      it.has_position = c.center_px.has_value();
      if (c.center_px) it.center_px = *c.center_px;
      if (c.kind == CloseupKind::Volume3D && c.radius_px) {
        it.fixed_size = true;
        it.radius_px = *c.radius_px;
      }
      if (c.kind == CloseupKind::Slice2D && c.size_px) {
        it.fixed_size = true;
        it.size_px = *c.size_px;
        it.aspect = c.size_px->x / std::max(1e-9, c.size_px->y);
      }
      in.items.push_back(it);
    }
    layout::Result r;
    try {
      r = layout::run_layout(in);
    } catch (const std::invalid_argument& e) {
      throw Error(e.what());
    }
    for (const layout::Item& it : r.items) {
      Closeup& c = f.closeups[size_t(it.id)];
      c.center_px = it.center_px;
      if (c.kind == CloseupKind::Volume3D) c.radius_px = it.radius_px;
      else c.size_px = it.size_px;
    }
    f.quality = layout::measure(r, W, H, foreground_.data(), 128);
  } else {
    const double size = scene.layout.min_size_frac * std::min(W, H) +
                        0.5 * (scene.layout.max_size_frac - scene.layout.min_size_frac) * std::min(W, H);
    place_at_anchors(f.closeups, f.camera, size);
  }
  f.timings.layout_ms = ms_since(t_layout);

  // 3. Closeups, in one dispatch, re-cast only when a closeup changed.
  std::vector<CuCloseup> cus;
  for (const Closeup& c : f.closeups) {
    std::vector<int> dev;
    for (const std::string& n : c.volumes) dev.push_back(device_index(n));
    cus.push_back(make_cu_closeup(c, dev, *device_, shown_, scene.overview.step));
  }
  {
    std::ostringstream k;
    put(k, W); put(k, H);
    for (const CuCloseup& c : cus) put(k, c);
    for (const ShownVolume& s : shown_) { put(k, s.window); put(k, s.lut); put(k, s.fused_lut); k << s.tf.entries.size(); for (auto& e : s.tf.entries) put(k, e); }
    if (k.str() != closeups_key_) {
      const auto t0 = Clock::now();
      closeups_.run(cus, *device_, shown_, W, H);
      f.timings.closeups_ms = ms_since(t0);
      f.timings.closeups_cast = true;
      closeups_key_ = k.str();
    }
  }

  // 4. Composite: decorations from the layout geometry, text on the host.
  const auto t_comp = Clock::now();
  const Box3 box = ref->world_bounds();
  double near = 1e300, far = -1e300;
  for (int c = 0; c < 8; ++c) {
    const glm::dvec3 p((c & 1) ? box.hi.x : box.lo.x, (c & 2) ? box.hi.y : box.lo.y, (c & 4) ? box.hi.z : box.lo.z);
    near = std::min(near, f.camera.depth(p));
    far = std::max(far, f.camera.depth(p));
  }
  const bool light_bg = req.lut == Lut::InvertedGray;
  const glm::vec4 border = light_bg ? glm::vec4(0.15f, 0.2f, 0.3f, 1.0f) : glm::vec4(0.9f, 0.9f, 0.85f, 1.0f);
  std::vector<CuDecoration> decos;
  std::vector<TextRun> runs;
  for (const Closeup& c : f.closeups) {
    layout::Outline o;
    o.center_px = *c.center_px;
    if (c.kind == CloseupKind::Volume3D) {
      o.shape = layout::Shape::Circle;
      o.radius_px = *c.radius_px;
    } else {
      o.shape = layout::Shape::Rect;
      o.half_px = 0.5 * *c.size_px;
    }
    const glm::dvec2 anchor = f.camera.project(c.center_mm);
    const layout::Fan fan = layout::fan_for(o, anchor);
    const double dn = layout::normalise_depth(f.camera.depth(c.center_mm), near, far);
    const layout::Shadow sh = layout::shadow_for(o, anchor, dn);
    const layout::Outline so = layout::shadow_outline(o, sh);
    CuDecoration d{};
    const bool circle = o.shape == layout::Shape::Circle;
    d.outline = cu_float4{float(o.center_px.x), float(o.center_px.y), float(circle ? o.radius_px : o.half_px.x),
                          float(circle ? 0.0 : o.half_px.y)};
    d.shadow = cu_float4{float(so.center_px.x), float(so.center_px.y), float(circle ? so.radius_px : so.half_px.x),
                         float(circle ? 0.0 : so.half_px.y)};
    d.fan_a = cu_float4{float(fan.anchor_px.x), float(fan.anchor_px.y), float(fan.p0.x), float(fan.p0.y)};
    d.fan_b = cu_float4{float(fan.p1.x), float(fan.p1.y), fan.visible ? 1.0f : 0.0f, 0.0f};
    d.border_rgba = cu_float4{border.x, border.y, border.z, border.w};
    d.shape = cu_int4{circle ? CU_KIND_3D : CU_KIND_2D, 0, 0, 0};
    d.shadow_band_px = float(std::max(1.0, sh.band_px));
    d.shadow_alpha = light_bg ? 0.35f : 0.6f;
    d.border_px = 2.0f;
    d.marker_px = 3.0f;
    decos.push_back(d);
    // Label below the closeup; above, right or left of it when that place
    // is outside the image or covers another closeup or label.
    const std::string label = closeup_label(c, scene, vols, closeup_magnification(c, f.camera));
    const int font = std::max(11, std::min(W, H) / 70);
    const glm::ivec2 tb = text_box(label, font);
    const glm::dvec2 half = layout::half_extent(o);
    const glm::dvec2 candidates[4] = {
        {o.center_px.x - tb.x / 2.0, o.center_px.y + half.y + 4},
        {o.center_px.x - tb.x / 2.0, o.center_px.y - half.y - 4 - tb.y},
        {o.center_px.x + half.x + 6, o.center_px.y - tb.y / 2.0},
        {o.center_px.x - half.x - 6 - tb.x, o.center_px.y - tb.y / 2.0}};
    auto clear = [&](glm::dvec2 org) {
      if (org.x < 2 || org.y < 2 || org.x + tb.x > W - 2 || org.y + tb.y > H - 2) return false;
      for (const Closeup& other : f.closeups) {
        layout::Outline oo;
        oo.center_px = *other.center_px;
        oo.shape = other.kind == CloseupKind::Volume3D ? layout::Shape::Circle : layout::Shape::Rect;
        oo.radius_px = other.radius_px.value_or(0);
        oo.half_px = 0.5 * other.size_px.value_or(glm::dvec2(0));
        const glm::dvec2 he = layout::half_extent(oo);
        if (org.x < oo.center_px.x + he.x && org.x + tb.x > oo.center_px.x - he.x &&
            org.y < oo.center_px.y + he.y && org.y + tb.y > oo.center_px.y - he.y)
          return false;
      }
      for (const TextRun& r : runs) {
        const glm::ivec2 rb = text_box(r.text, r.font_px);
        if (org.x < r.origin_px.x + rb.x && org.x + tb.x > r.origin_px.x && org.y < r.origin_px.y + rb.y &&
            org.y + tb.y > r.origin_px.y)
          return false;
      }
      return true;
    };
    glm::dvec2 org = candidates[0];
    for (const glm::dvec2& cand : candidates)
      if (clear(cand)) {
        org = cand;
        break;
      }
    org.x = std::clamp(org.x, 2.0, std::max(2.0, double(W - tb.x - 2)));
    org.y = std::clamp(org.y, 2.0, std::max(2.0, double(H - tb.y - 2)));
    runs.push_back({label, org, font});
  }
  const std::vector<uint8_t> text = rasterize_text(W, H, runs);
  CuComposite comp{};
  comp.image = cu_int4{W, H, int(decos.size()), 0};
  const float bg = light_bg ? 1.0f : 0.0f;
  comp.background = cu_float4{bg, bg, bg, 1};
  comp.fan_rgba = light_bg ? cu_float4{0.25f, 0.45f, 0.8f, 0.28f} : cu_float4{0.55f, 0.75f, 1.0f, 0.3f};
  comp.text_rgba = cu_float4{1, 1, 1, 1};
  cl_.write(comp_, sizeof comp, &comp);
  decos_ = cl_.buffer(CL_MEM_READ_ONLY, std::max<size_t>(1, decos.size()) * sizeof(CuDecoration),
                      decos.empty() ? nullptr : decos.data());
  const size_t n = size_t(W) * H;
  if (W != width_ || H != height_) {
    out_ = cl_.buffer(CL_MEM_WRITE_ONLY, n * 4);
    text_ = cl_.buffer(CL_MEM_READ_ONLY, n * 2);
    width_ = W;
    height_ = H;
  }
  cl_.write(text_, n * 2, text.data());
  set_args(composite_.get(), comp_, decos_, overview_.rgba_buffer(), closeups_.ids(), closeups_.rgba(), text_, out_);
  run_2d(cl_, composite_.get(), size_t(W), size_t(H), 16, 16);
  f.rgba.resize(n * 4);
  cl_.read(out_, n * 4, f.rgba.data());
  f.ids = closeups_.read_ids();
  f.timings.composite_ms = ms_since(t_comp);
  return f;
}

}  // namespace closeup
