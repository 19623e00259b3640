// How the frame's decorations look (paper 4: shadows, fans, borders, anchor
// markers; and the labels): every colour, width and offset in one place.
// Two palettes, chosen by the overview's background: light where the
// overview LUT is inverted grey (white where rays miss), dark otherwise.
// Colours are RGB(A) in [0, 1] as the composite kernel blends them. These
// are the values the golden image (tests/data/golden/figure1_256.png) was
// made with: changing one changes that image.
#pragma once

#include "kernels/shared/params.h"
#include "layout/labels.h"

namespace closeup::decoration_style {

struct Palette {
  cu_float4 background;  // where the overview misses: the LUT's own background
  cu_float4 border;      // closeup borders and anchor-marker dots
  cu_float4 fan;         // fan colour, w = its opacity
  float shadow_alpha;    // peak opacity of the drop shadow
};

// Light background (inverted grey): dark borders and a deeper blue fan, so
// that both contrast with white; a lighter shadow, as any shadow shows
// strongly on white.
inline constexpr Palette kLight{{1.0f, 1.0f, 1.0f, 1.0f},
                                {0.15f, 0.2f, 0.3f, 1.0f},
                                {0.25f, 0.45f, 0.8f, 0.28f},
                                0.35f};
// Dark background: off-white borders and a pale blue fan, so that both
// contrast with black; a deeper shadow, as a shadow only shows on black
// where it darkens the overview's bright pixels. Fans stay translucent in
// both palettes so the overview shows through them.
inline constexpr Palette kDark{{0.0f, 0.0f, 0.0f, 1.0f},
                               {0.9f, 0.9f, 0.85f, 1.0f},
                               {0.55f, 0.75f, 1.0f, 0.3f},
                               0.6f};

inline constexpr float kBorderPx = 2.0f;  // border band width, centred on the outline
inline constexpr float kMarkerPx = 3.0f;  // anchor-marker radius (the kernel adds a 1 px dark ring)
// Opacity of a closeup (content, border, fan) whose anchor has turned behind
// the body, in a rotating overview (decorations.h behind_fade).
inline constexpr float kBehindFade = 0.35f;
// A shadow fades in over at least this band (px), so that a shadow whose
// depth-dependent softness (layout/shadow.h) rounds to nothing keeps an
// anti-aliased edge.
inline constexpr double kMinShadowBandPx = 1.0;

// Labels: white glyphs over a dark halo (text_overlay.cpp), readable on
// either background.
inline constexpr cu_float4 kTextRgba{1.0f, 1.0f, 1.0f, 1.0f};
inline constexpr int kLabelHaloPx = 2;  // the halo is the glyph coverage dilated by this many px
// Font size: 1/70 of the smaller image side (14 px at 1024^2, so labels
// scale with the image), at least 11 px.
inline constexpr int kLabelMinFontPx = 11;
inline constexpr int kLabelFontDivisor = 70;
// Label offsets of the placement rule (layout/labels.h): the gap between a
// label and its closeup's box below or above it, the gap at its sides, and
// the margin that keeps labels (and their halo) off the image border.
inline constexpr layout::LabelSpacing kLabelSpacing{4.0, 6.0, 2.0};

}  // namespace closeup::decoration_style
