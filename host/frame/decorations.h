// The frame's decorations pass (paper 4): for every closeup its depth-
// dependent drop shadow, its fan to the anchor, its border and its anchor
// marker, as the composite kernel's CuDecoration entries. The geometry is
// layout/'s (fan.h, shadow.h); the look is decoration_style.h's.
#pragma once

#include <string>
#include <vector>

#include "host/core/volume.h"
#include "host/frame/decoration_style.h"
#include "host/scene/camera.h"
#include "host/scene/scene.h"
#include "kernels/shared/params.h"
#include "layout/geometry.h"

namespace closeup {

// Everything the decorations of one closeup depend on.
struct DecoratedCloseup {
  layout::Outline screen_domain;
  glm::dvec2 anchor_px{0.0};  // the anchor's projection in the overview
  double depth = 0.0;         // the anchor's depth, normalised over the reference volume: 0 nearest, 1 farthest
};

struct DecorationInputs {
  std::vector<DecoratedCloseup> closeups;
  bool light_background = false;  // the overview LUT is inverted grey
  bool fade_behind = false;       // FrameOptions::fade_behind
};

// How opaque a closeup is drawn whose anchor lies at normalised depth
// `depth` (DecoratedCloseup::depth) when closeups behind the body fade
// (the rotating MIP: a MIP shows the far side as brightly as the near one,
// so the fading says which side an anchor is on): 1 up to the middle of the
// body (the cine's axis), then down to decoration_style::kBehindFade at
// three quarters of its depth and beyond, linearly, so that a closeup fades
// gradually as its anchor turns away.
double behind_fade(double depth);

// The palette of the overview's background.
const decoration_style::Palette& palette(bool light_background);

// Screen domains (after the layout), anchors and their depths within the
// reference volume's world box.
DecorationInputs decoration_inputs(const std::vector<Closeup>& laid_out, const OverviewCamera& camera,
                                   const Box3& reference_bounds, bool light_background, bool fade_behind = false);
// The pass's dirty key.
std::string decorations_key(const DecorationInputs& in);
std::vector<CuDecoration> make_decorations(const DecorationInputs& in);

// The pixel boxes [x0, x1) x [y0, y1) a decoration can touch in the
// composite: its outline and border, its shadow, its fan and its anchor
// marker, with the one-pixel anti-aliased edges.
struct DecorationBox {
  int x0, y0, x1, y1;
};
std::vector<DecorationBox> decoration_boxes(const CuDecoration& d);

// Which decorations each composite tile (kCompositeTile^2 pixels, the
// composite's work-group, rows of tiles top to bottom) can touch, so that
// a pixel evaluates those only: tile t's indices are
// list[first[t] .. first[t + 1]), in index order (the composite's order).
constexpr int kCompositeTile = 16;
struct DecorationTiles {
  std::vector<int> first;  // tiles + 1 entries
  std::vector<int> list;
};
DecorationTiles decoration_tiles(const std::vector<CuDecoration>& decos, int width, int height);

}  // namespace closeup
