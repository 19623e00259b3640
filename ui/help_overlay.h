// What Dear ImGui draws over the frame: the help (h / F1), the text field
// while typing an annotation or a session path, and the last error line.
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

// True when draw_overlay would draw something (help, entry or error).
bool overlay_visible(const Controller& c);

// Draws with ImGui between ImGui::NewFrame and ImGui::Render.
void draw_overlay(const Controller& c);

}  // namespace closeup::ui
