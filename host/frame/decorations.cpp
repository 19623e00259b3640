#include "host/frame/decorations.h"

#include <algorithm>
#include <cmath>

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

std::vector<DecorationBox> decoration_boxes(const CuDecoration& d) {
  std::vector<DecorationBox> out;
  const float m = d.border_px + 3.0f;
  auto box = [&](float x0, float y0, float x1, float y1) {
    out.push_back({int(std::floor(x0 - m)), int(std::floor(y0 - m)), int(std::ceil(x1 + m)), int(std::ceil(y1 + m))});
  };
  auto outline = [&](const cu_float4& o) {
    const float hw = o.z, hh = d.kind == CU_KIND_3D ? o.z : o.w;
    box(o.x - hw, o.y - hh, o.x + hw, o.y + hh);
  };
  outline(d.outline);
  outline(d.shadow);
  if (d.fan_visible)
    box(std::min({d.fan_a.x, d.fan_a.z, d.fan_b.x}), std::min({d.fan_a.y, d.fan_a.w, d.fan_b.y}),
        std::max({d.fan_a.x, d.fan_a.z, d.fan_b.x}), std::max({d.fan_a.y, d.fan_a.w, d.fan_b.y}));
  box(d.fan_a.x - d.marker_px - 1.0f, d.fan_a.y - d.marker_px - 1.0f, d.fan_a.x + d.marker_px + 1.0f,
      d.fan_a.y + d.marker_px + 1.0f);
  return out;
}

DecorationTiles decoration_tiles(const std::vector<CuDecoration>& decos, int width, int height) {
  const int tx = (width + kCompositeTile - 1) / kCompositeTile, ty = (height + kCompositeTile - 1) / kCompositeTile;
  std::vector<std::vector<int>> per_tile(size_t(std::max(0, tx * ty)));
  std::vector<int> seen(per_tile.size(), -1);  // the last decoration listed in each tile
  for (size_t i = 0; i < decos.size(); ++i)
    for (const DecorationBox& b : decoration_boxes(decos[i])) {
      const int x0 = std::max(0, b.x0 / kCompositeTile), x1 = std::min(tx - 1, (b.x1 - 1) / kCompositeTile);
      const int y0 = std::max(0, b.y0 / kCompositeTile), y1 = std::min(ty - 1, (b.y1 - 1) / kCompositeTile);
      if (b.x1 <= 0 || b.y1 <= 0) continue;
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          const size_t t = size_t(y) * tx + x;
          if (seen[t] == int(i)) continue;
          seen[t] = int(i);
          per_tile[t].push_back(int(i));
        }
    }
  DecorationTiles out;
  out.first.reserve(per_tile.size() + 1);
  out.first.push_back(0);
  for (const std::vector<int>& l : per_tile) {
    out.list.insert(out.list.end(), l.begin(), l.end());
    out.first.push_back(int(out.list.size()));
  }
  return out;
}

}  // namespace closeup
