#include "host/frame/decorations.h"

#include <algorithm>

#include "host/frame/dirty_key.h"
#include "host/frame/layout_pass.h"
#include "layout/fan.h"
#include "layout/shadow.h"

namespace closeup {

namespace {

cu_float4 outline_params(const layout::Outline& o) {
  const bool circle = o.shape == layout::Shape::Circle;
  return cu_float4{float(o.center_px.x), float(o.center_px.y), float(circle ? o.radius_px : o.half_px.x),
                   float(circle ? 0.0 : o.half_px.y)};
}

}  // namespace

const decoration_style::Palette& palette(bool light_background) {
  return light_background ? decoration_style::kLight : decoration_style::kDark;
}

double behind_fade(double depth) {
  const double t = std::clamp((depth - 0.5) / 0.25, 0.0, 1.0);
  return 1.0 - t * (1.0 - decoration_style::kBehindFade);
}

DecorationInputs decoration_inputs(const std::vector<Closeup>& laid_out, const OverviewCamera& camera,
                                   const Box3& reference_bounds, bool light_background, bool fade_behind) {
  // Depths normalise over the reference volume's box, so a shadow's offset
  // says where its anchor lies within the body, whatever the camera.
  const Box3& box = reference_bounds;
  double near = 1e300, far = -1e300;
  for (int c = 0; c < 8; ++c) {
    const glm::dvec3 p((c & 1) ? box.hi.x : box.lo.x, (c & 2) ? box.hi.y : box.lo.y, (c & 4) ? box.hi.z : box.lo.z);
    near = std::min(near, camera.depth(p));
    far = std::max(far, camera.depth(p));
  }
  DecorationInputs in;
  in.light_background = light_background;
  in.fade_behind = fade_behind;
  for (const Closeup& c : laid_out)
    in.closeups.push_back({screen_domain(c), camera.project(c.center_mm),
                           layout::normalise_depth(camera.depth(c.center_mm), near, far)});
  return in;
}

std::string decorations_key(const DecorationInputs& in) {
  DirtyKey k;
  k.add(in.light_background).add(in.fade_behind);
  for (const DecoratedCloseup& d : in.closeups) {
    const layout::Outline& o = d.screen_domain;
    k.add(o.shape).add(o.center_px).add(o.radius_px).add(o.half_px).add(d.anchor_px).add(d.depth);
  }
  return k.str();
}

std::vector<CuDecoration> make_decorations(const DecorationInputs& in) {
  namespace style = decoration_style;
  const style::Palette& pal = palette(in.light_background);
  std::vector<CuDecoration> out;
  for (const DecoratedCloseup& dc : in.closeups) {
    const layout::Outline& o = dc.screen_domain;
    const layout::Fan fan = layout::fan_for(o, dc.anchor_px);
    const layout::Shadow sh = layout::shadow_for(o, dc.anchor_px, dc.depth);
    CuDecoration d{};
    d.outline = outline_params(o);
    d.shadow = outline_params(layout::shadow_outline(o, sh));
    d.fan_a = cu_float4{float(fan.anchor_px.x), float(fan.anchor_px.y), float(fan.p0.x), float(fan.p0.y)};
    d.fan_b = cu_float4{float(fan.p1.x), float(fan.p1.y), 0.0f, 0.0f};
    d.fan_visible = fan.visible ? 1 : 0;
    d.border_rgba = pal.border;
    d.kind = o.shape == layout::Shape::Circle ? CU_KIND_3D : CU_KIND_2D;
    d.shadow_band_px = float(std::max(style::kMinShadowBandPx, sh.band_px));
    d.shadow_alpha = pal.shadow_alpha;
    d.border_px = style::kBorderPx;
    d.marker_px = style::kMarkerPx;
    d.fade = in.fade_behind ? float(behind_fade(dc.depth)) : 1.0f;
    out.push_back(d);
  }
  return out;
}

}  // namespace closeup
