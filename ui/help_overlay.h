// What Dear ImGui draws over the frame: the help (h / F1), the text field
// while typing an annotation or a session path, the last error line, the
// stats (t) and the selected closeup's panel with a ring round it (i).
// Nothing else: every other pixel of the window comes from the kernels, so a
// screenshot without these matches `closeup render` of the same session.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "ui/controller.h"

namespace closeup::ui {

// Every key and mouse action, as the help lists it: (keys, what they do).
const std::vector<std::pair<std::string, std::string>>& key_help();

// True when draw_overlay would draw something.
bool overlay_visible(const Controller& c);

// Draws with ImGui between ImGui::NewFrame and ImGui::Render. `shown`: the
// frame on screen (where the selected closeup is); `stats`: the lines the
// stats toggle shows (stats_overlay.h).
void draw_overlay(const Controller& c, const Frame& shown, const std::vector<std::string>& stats);

}  // namespace closeup::ui
