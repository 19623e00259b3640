// Depth shadows (paper 3.1, 4): each closeup casts a soft shadow whose offset
// from the closeup and whose size fall with its anchor's depth, so far
// anchors look close to the image plane and near ones hover above it. The
// light sits in the anchor: the shadow is displaced away from the anchor and
// never reaches into the fan. The composite kernel draws it; shadow_alpha is
// the CPU reference of one pixel.
#pragma once

#include <glm/glm.hpp>

#include "layout/geometry.h"

namespace closeup::layout {

struct ShadowParams {
  // Offset of a nearest anchor (normalised depth 0), in closeup radii
  // (circle radius; rectangle: sqrt(w h) / 2).
  double offset_near_radii = 0.25;
  // Offset of a farthest anchor (depth 1) relative to a nearest one, (0, 1].
  double far_ratio = 0.2;
  // Growth of the shadow with its offset: scale^2 - 1 = (growth * offset /
  // radius)^2 for circles. growth <= 1 keeps the shadow out of the fan.
  double growth = 0.9;
};

struct Shadow {
  glm::dvec2 center_px{0.0};    // shadow centre = closeup centre + offset_px * direction
  glm::dvec2 direction{0.0};    // unit, away from the anchor
  double offset_px = 0.0;       // distance between closeup centre and shadow centre, px
  double scale = 1.0;           // shadow size / closeup size (>= 1)
  double band_px = 0.0;         // widest visible band, px: alpha goes 1 -> 0 over it
};

// Depth along the overview's forward axis normalised over the scene's depth
// range: 0 nearest the viewer, 1 farthest; clamped; NaN (no depth) -> 1;
// an empty range (far <= near) -> 0.5.
double normalise_depth(double depth, double near_depth, double far_depth);

// The lift h(t) = 1 / (1 + (1/far_ratio - 1) t) in [far_ratio, 1]: inversely
// proportional to the depth measured from a point in front of the scene.
// Offset = offset_near_radii * radius * h(t).
double shadow_lift(double depth_norm, const ShadowParams& p = {});

// The shadow of a closeup with outline o whose anchor is at anchor_px with
// normalised depth depth_norm in [0, 1]. Offset and scale decrease strictly
// with depth. With the anchor at the centre the shadow falls down-right.
Shadow shadow_for(const Outline& o, glm::dvec2 anchor_px, double depth_norm,
                  const ShadowParams& p = {});

// The shadow's outline: o moved to the shadow centre and scaled.
Outline shadow_outline(const Outline& o, const Shadow& s);

// Alpha in [0, 1] of the shadow at point p (px; a pixel centre): 0 on and
// outside the shadow's border, rising linearly to 1 at band_px inside it.
// The closeup itself is drawn over the shadow; this does not mask it.
double shadow_alpha(const Outline& o, const Shadow& s, glm::dvec2 p);

}  // namespace closeup::layout
