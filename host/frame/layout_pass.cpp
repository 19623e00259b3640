#include "host/frame/layout_pass.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "host/core/error.h"
#include "host/frame/dirty_key.h"
#include "host/scene/closeup_geometry.h"
#include "layout/geometry.h"
#include "layout/layout.h"

namespace closeup {

namespace {

// Items are the scene's closeups in order (Item::id = index), so the
// layout's "items[i]" is the session file's "closeups[i]".
std::string name_closeups(std::string what) {
  const std::string from = "items[", to = "closeups[";
  for (size_t at = what.find(from); at != std::string::npos; at = what.find(from, at + to.size()))
    what.replace(at, from.size(), to);
  return what;
}

layout::Input layout_input(const LayoutPassInput& in, const std::vector<Closeup>& closeups) {
  const Scene& scene = *in.scene;
  const int W = scene.image.width, H = scene.image.height;
  layout::Input li;
  li.width = W;
  li.height = H;
  li.overview_hull = layout::convex_hull_of_mask(in.foreground->data(), W, H, kForegroundThreshold);
  li.params = layout_params(scene);
  if (in.saliency && in.saliency->size() == size_t(W) * size_t(H)) li.saliency = *in.saliency;
  for (size_t i = 0; i < closeups.size(); ++i) li.items.push_back(layout_item(closeups[i], *in.camera, int(i), false));
  return li;
}

template <class T>
void add_optional(DirtyKey& k, const std::optional<T>& v) {
  k.add(v.has_value());
  if (v) k.add(*v);
}

}  // namespace

layout::Params layout_params(const Scene& scene) {
  layout::Params p;
  p.c_c *= scene.layout.c_c;
  p.c_d *= scene.layout.c_d;
  p.c_a *= scene.layout.c_a;
  p.min_size_frac = scene.layout.min_size_frac;
  p.max_size_frac = scene.layout.max_size_frac;
  return p;
}

layout::Item layout_item(const Closeup& c, const OverviewCamera& camera, int id, bool as_shown) {
  layout::Item it;
  it.id = id;
  it.shape = c.kind == CloseupKind::Volume3D ? layout::Shape::Circle : layout::Shape::Rect;
  it.anchor_px = camera.project(c.center_mm);
  it.importance = c.importance;
  it.pinned = c.pinned && (as_shown || c.center_px.has_value());
  it.has_position = as_shown || c.center_px.has_value();
  it.center_px = c.center_px.value_or(it.anchor_px);
  it.shows_radius_px = 0.5 * c.size_mm / camera.pixel_mm;
  if (as_shown) {
    it.fixed_size = true;
    it.radius_px = c.radius_px.value_or(1.0);
    it.size_px = c.size_px.value_or(glm::dvec2(1.0));
    if (c.kind == CloseupKind::Slice2D) it.aspect = it.size_px.x / std::max(1e-9, it.size_px.y);
    return it;
  }
  // Importance is the source of size (paper 3.2): a size given with the
  // closeup (a saved session) holds only when the user pinned it; a 2D
  // closeup's saved size still gives its aspect.
  if (c.kind == CloseupKind::Volume3D && c.radius_px && c.pinned) {
    it.fixed_size = true;
    it.radius_px = *c.radius_px;
  }
  if (c.kind == CloseupKind::Slice2D && c.size_px) {
    it.fixed_size = c.pinned;
    it.size_px = *c.size_px;
    it.aspect = c.size_px->x / std::max(1e-9, c.size_px->y);
  }
  // Laid out before (a screen domain with its size): the squeeze it had, so
  // that a re-layout moves the others only where something changed.
  const bool sized_before = c.kind == CloseupKind::Volume3D ? c.radius_px.has_value() : c.size_px.has_value();
  if (it.has_position && !it.pinned && sized_before) it.squeeze = std::clamp(c.squeeze, 1e-9, 1.0);
  return it;
}

std::string layout_key(const LayoutPassInput& in, int foreground_generation) {
  const Scene& s = *in.scene;
  DirtyKey k;
  k.add(in.run_layout).add(s.image.width).add(s.image.height).add(foreground_generation);
  k.add(s.closeups.size());
  k.add(s.layout.c_c).add(s.layout.c_d).add(s.layout.c_a).add(s.layout.min_size_frac).add(s.layout.max_size_frac);
  for (const Closeup& c : s.closeups) {
    // The camera enters only through the anchors' projections.
    k.add(c.kind).add(in.camera->project(c.center_mm)).add(c.importance).add(c.pinned);
    add_optional(k, c.center_px);
    add_optional(k, c.radius_px);
    add_optional(k, c.size_px);
    k.add(c.squeeze);
  }
  return k.str();
}

LaidOut lay_out(const LayoutPassInput& in) {
  const Scene& scene = *in.scene;
  const int W = scene.image.width, H = scene.image.height;
  LaidOut out;
  std::vector<Closeup> closeups = scene.closeups;
  if (in.run_layout && !closeups.empty()) {
    try {
      const layout::Result r = layout::run_layout(layout_input(in, closeups));
      for (const layout::Item& it : r.items) {
        Closeup& c = closeups[size_t(it.id)];
        c.center_px = it.center_px;
        if (c.kind == CloseupKind::Volume3D) c.radius_px = it.radius_px;
        else c.size_px = it.size_px;
        c.squeeze = it.squeeze;
      }
      out.quality = layout::measure(r, W, H, in.foreground->data(), kForegroundThreshold,
                                    in.saliency ? *in.saliency : std::vector<uint8_t>{});
    } catch (const std::invalid_argument& e) {
      throw Error(name_closeups(e.what()));
    }
  } else {
    const double size = scene.layout.min_size_frac * std::min(W, H) +
                        0.5 * (scene.layout.max_size_frac - scene.layout.min_size_frac) * std::min(W, H);
    place_at_anchors(closeups, *in.camera, size);
  }
  // Centres on whole pixels: a closeup's image is then the same wherever it
  // sits (frame.h, the closeup atlas), shifted by whole pixels.
  for (const Closeup& c : closeups) {
    const auto center = c.center_px ? std::optional<glm::dvec2>(glm::round(*c.center_px)) : std::nullopt;
    out.screen_domains.push_back({center, c.radius_px, c.size_px, c.squeeze});
  }
  return out;
}

std::vector<uint8_t> overview_saliency(const std::vector<float>& values, glm::dvec2 window) {
  std::vector<uint8_t> s(values.size(), 0);
  const double lo = window.x, span = std::max(1e-30, window.y - window.x);
  for (size_t i = 0; i < values.size(); ++i) {
    const double t = (double(values[i]) - lo) / span;  // NaN (a ray that missed): 0
    if (t > 0.0) s[i] = uint8_t(std::lround(255.0 * std::min(t, 1.0)));
  }
  return s;
}

std::vector<Closeup> with_screen_domains(std::vector<Closeup> closeups, const LaidOut& laid_out) {
  for (size_t i = 0; i < closeups.size() && i < laid_out.screen_domains.size(); ++i) {
    const ScreenDomain& d = laid_out.screen_domains[i];
    closeups[i].center_px = d.center_px;
    closeups[i].radius_px = d.radius_px;
    closeups[i].size_px = d.size_px;
    closeups[i].squeeze = d.squeeze;
  }
  return closeups;
}

layout::Outline screen_domain(const Closeup& c) {
  layout::Outline o;
  o.center_px = c.center_px.value_or(glm::dvec2(0.0));
  o.shape = c.kind == CloseupKind::Volume3D ? layout::Shape::Circle : layout::Shape::Rect;
  o.radius_px = c.radius_px.value_or(0.0);
  o.half_px = 0.5 * c.size_px.value_or(glm::dvec2(0.0));
  return o;
}

}  // namespace closeup
