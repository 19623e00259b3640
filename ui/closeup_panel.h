// The viewer's panel of the selected closeup's parameters (read-only):
// kind, modalities, style, volume centre and size, importance, window,
// annotation and hotspot review, and in a follow-up reading its time point,
// lesion and twin and the response table (host/scene/response_table.h), as
// text lines. Plain C++: the overlay
// draws these lines, a test reads them.
#pragma once

#include <string>
#include <vector>

#include "host/frame/scene_volumes.h"
#include "host/scene/scene.h"

namespace closeup::ui {

// Empty when `index` names no closeup of the scene.
std::vector<std::string> closeup_panel_lines(const Scene& scene, const SceneVolumes& volumes, int index);

}  // namespace closeup::ui
