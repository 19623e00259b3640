// The frame's layout pass (docs/design.md "One frame", between overview and
// closeups): the closeups' screen domains, from the force layout
// (layout/layout.h) around the overview's foreground, or at their anchors.
// It is the one place where the layout's errors (std::invalid_argument)
// become closeup::Error, naming the closeup.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "host/scene/camera.h"
#include "host/scene/scene.h"
#include "layout/geometry.h"
#include "layout/layout.h"
#include "layout/quality.h"

namespace closeup {

// The threshold (0..255) on the foreground mask: above it a pixel is the
// overview's foreground (the layout's hull, its quality, the labels' no-go).
inline constexpr int kForegroundThreshold = 128;

struct LayoutPassInput {
  const Scene* scene = nullptr;           // closeups and the layout constants
  const OverviewCamera* camera = nullptr; // projects the anchors
  const std::vector<uint8_t>* foreground = nullptr;  // W x H overview foreground mask (0 / 255)
  bool run_layout = true;                 // false: closeups without a screen domain sit at their anchors
  // W x H overview values in their window, 0..255 (overview_saliency);
  // null or empty: closeups avoid the silhouette only.
  const std::vector<uint8_t>* saliency = nullptr;
};

// The overview's saliency map for the layout (layout/saliency.h): each
// pixel's MIP value placed in the display window [window.x, window.y],
// 0..255, so that the structures the overview shows brightest in its
// window cost the most to hide.
std::vector<uint8_t> overview_saliency(const std::vector<float>& values, glm::dvec2 window);

// A closeup's screen domain as the scene stores it (docs/design.md: 3D circle
// centre + radius, 2D rectangle centre + size, px).
struct ScreenDomain {
  std::optional<glm::dvec2> center_px;
  std::optional<double> radius_px;
  std::optional<glm::dvec2> size_px;
  double squeeze = 1.0;  // layout::Item::squeeze
};

struct LaidOut {
  std::vector<ScreenDomain> screen_domains;  // one per scene closeup, every one set
  layout::Quality quality;                   // of the force layout (default when it did not run)
};

// The closeups with the laid-out screen domains (the pass keeps only these,
// so an edit the layout does not read, such as an annotation, shows at once).
std::vector<Closeup> with_screen_domains(std::vector<Closeup> closeups, const LaidOut& laid_out);

// The pass's dirty key: everything lay_out reads. `foreground_generation`
// changes whenever the foreground mask does.
std::string layout_key(const LayoutPassInput& in, int foreground_generation);

// Throws Error (one line, naming the closeup as the session file does,
// "closeups[2]") when the layout rejects its input.
LaidOut lay_out(const LayoutPassInput& in);

// The layout's constants for a scene: layout::Params scaled by the scene's
// layout settings (force factors, size range).
layout::Params layout_params(const Scene& scene);

// Closeup c as the layout sees it (id = `id`): its anchor projected by
// `camera`, shape, importance, and its screen domain where it has one (a
// pinned closeup with a position stays there). as_shown false (the frame's
// layout): importance sets the size unless the closeup is pinned (a 2D
// closeup's saved size still gives its aspect; one with a screen domain
// starts from the squeeze the last layout gave it). as_shown true (a drag in
// the viewer): the closeup is where and as large as it is on screen.
layout::Item layout_item(const Closeup& c, const OverviewCamera& camera, int id, bool as_shown);

// A laid-out closeup's screen domain as layout/ sees it (a circle for 3D, a
// rectangle for 2D); a missing size counts as 0.
layout::Outline screen_domain(const Closeup& c);

}  // namespace closeup
