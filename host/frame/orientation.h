// Orientation and scale on every image: which way the
// patient lies and how big things are, as a radiologist expects to read
// them before anything else.
//
//   markers  R/L/A/P/S/I at the middle of each edge of the overview and of
//            each 2D closeup: the patient direction that points towards that
//            edge (world RAS+: +x R, +y A, +z S), from the view's own axes;
//            two letters (the larger first) when the second component is at
//            least half the first (an oblique view: "LA").
//   triad    in the lower left of each 3D closeup: world +x, +y, +z as
//            lines from one point, projected with the closeup's rotation,
//            lettered R, A, S at their tips.
//   scale    a bar of a round length (1, 2 or 5 x 10^n mm) no longer than a
//            quarter of the image (a closeup: half its width), from its mm
//            per pixel, with its length written above it.
//
// The marks are text runs and line segments for the text layer
// (text_overlay.h), so the composite draws them like the labels.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "host/frame/text_overlay.h"
#include "host/scene/camera.h"
#include "host/scene/closeup_geometry.h"
#include "host/scene/scene.h"

namespace closeup {

// The patient direction letters of world direction d ("R", "LA", ...).
std::string direction_letters(const glm::dvec3& d);

// Markers of an image whose screen right is world `right` and screen up is
// world `up`: each edge names the direction that points towards it.
struct EdgeMarkers {
  std::string left, right, top, bottom;
};
EdgeMarkers edge_markers(const glm::dvec3& right, const glm::dvec3& up);

struct ScaleBar {
  double length_mm = 0;   // 1, 2 or 5 x 10^n
  double length_px = 0;   // length_mm / mm_per_px
  std::string text;       // "50 mm", "0.5 mm"
};
// The longest round bar of at most max_px pixels; length 0 when none fits
// (mm_per_px not > 0).
ScaleBar scale_bar(double mm_per_px, double max_px);

// One axis of the triad: the screen offset (px, y down) of its tip from the
// triad's origin for world axis +x, +y or +z, and its letter.
struct TriadAxis {
  glm::dvec2 tip_px;
  char letter;
};
// A 3D closeup's camera axes (closeup_geometry.h rotation_axes) to its triad
// of arms `length_px` long (an arm along the view direction has length 0).
std::array<TriadAxis, 3> axis_triad(const CloseupAxes& axes, double length_px);

struct OrientationMarks {
  std::vector<TextRun> runs;
  std::vector<Segment> segments;
};
// The overview's markers and scale bar, and each laid-out closeup's: 2D
// markers and scale bar, 3D triad and scale bar (closeups too small to
// carry them readably get none).
OrientationMarks orientation_marks(const OverviewCamera& camera, const std::vector<Closeup>& laid_out, int width,
                                   int height, int font_px);

}  // namespace closeup
