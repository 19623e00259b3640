// The rotating overview MIP (the classic rotating PET MIP) one
// frame at a time, shared by `closeup cine` and the viewer's play toggle:
// the overview turns about the patient's long axis (world z: the azimuth),
// each frame's layout starts from the previous frame's screen domains so
// that the closeups glide rather than jump, and 3D closeups turn with the
// overview.
#pragma once

#include <vector>

#include "host/scene/scene.h"

namespace closeup {

// `closeup cine`'s defaults: 36 frames over one turn, 10 degrees a frame
// (the viewer's play toggle turns by the same step).
constexpr int kCineFrames = 36;
constexpr double kCineDegrees = 360.0;
constexpr double kCineStepDeg = kCineDegrees / kCineFrames;

// The scene of the frame `turn_deg` past `start`: the overview's azimuth
// advanced by it, the closeups those of the previous frame (`previous`, laid
// out, one per start closeup: their screen domains seed the layout), each 3D
// closeup's rotation that of `start` turned about world z by `turn_deg`.
Scene cine_scene(const Scene& start, const std::vector<Closeup>& previous, double turn_deg);

}  // namespace closeup
