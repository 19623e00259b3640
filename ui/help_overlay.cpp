#include "ui/help_overlay.h"

#include <imgui.h>

#include "ui/closeup_panel.h"

namespace closeup::ui {

const std::vector<std::pair<std::string, std::string>>& key_help() {
  static const std::vector<std::pair<std::string, std::string>> keys = {
      {"double-click overview", "add a closeup at the max sample under the cursor"},
      {"double-click 3D closeup", "move its volume centre to what the pixel shows"},
      {"click", "select a closeup (background: deselect)"},
      {"left-drag closeup", "move it; the others make way"},
      {"left-drag anchor marker", "move the closeup's volume centre (the fan follows)"},
      {"middle-drag 3D closeup", "pan its volume centre in its image plane (the anchor follows)"},
      {"left-drag background", "rotate the overview (azimuth, elevation)"},
      {"Ctrl+left-drag", "window/level of the selected closeup's first volume (none: overview)"},
      {"right-drag 3D closeup", "rotate its camera (trackball)"},
      {"scroll 3D closeup", "magnify (volume domain size)"},
      {"scroll 2D closeup", "move the slice along its normal"},
      {"Shift+scroll", "importance (screen size)"},
      {"Delete", "remove the selected closeup"},
      {"s", "next style"},
      {"m", "next set of modalities"},
      {"k", "switch 2D / 3D"},
      {"a / c / g", "2D: axial / coronal / sagittal"},
      {"[ / ]", "2D: thinner / thicker slab (one voxel)"},
      {"b", "2D: slab mode slice / MIP / mean"},
      {"l", "next LUT of the selected closeup (none: the overview)"},
      {"n / p", "next / previous hotspot candidate"},
      {"y / x", "accept / reject the selected candidate (reject removes it; undo)"},
      {"f", "follow-up reading: show both time points / the baseline / the follow-up"},
      {"j", "link / unlink twins (a twin follows its closeup's rotation, zoom, slice)"},
      {"Space", "play / stop the rotating overview (cine)"},
      {"i", "panel of the selected closeup's parameters"},
      {"t", "stats: frame time and what was re-rendered"},
      {"1 .. 6", "overview: anterior posterior left right superior inferior"},
      {"Enter", "annotate the selected closeup (Enter ends, Escape cancels)"},
      {"Ctrl+C / Ctrl+V", "copy / paste a 3D closeup's rotation"},
      {"Ctrl+Z / Ctrl+Y", "undo / redo"},
      {"Ctrl+S", "save the session"},
      {"Ctrl+O", "open a session (type its path, Enter)"},
      {"Escape", "deselect"},
      {"h / F1", "this help"},
  };
  return keys;
}

bool overlay_visible(const Controller& c) {
  return c.help_visible() || c.entry() != Entry::None || !c.error().empty() || c.stats_visible() ||
         (c.panel_visible() && c.selected() >= 0);
}

void draw_overlay(const Controller& c, const Frame& shown, const std::vector<std::string>& stats) {
  const ImGuiWindowFlags fixed = ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                                 ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings |
                                 ImGuiWindowFlags_NoFocusOnAppearing | ImGuiWindowFlags_NoNav;
  if (c.help_visible()) {
    ImGui::SetNextWindowPos(ImVec2(8, 8));
    ImGui::SetNextWindowBgAlpha(0.85f);
    if (ImGui::Begin("closeup viewer keys", nullptr, fixed | ImGuiWindowFlags_NoInputs)) {
      if (ImGui::BeginTable("keys", 2)) {
        for (const auto& [k, what] : key_help()) {
          ImGui::TableNextRow();
          ImGui::TableNextColumn();
          ImGui::TextUnformatted(k.c_str());
          ImGui::TableNextColumn();
          ImGui::TextUnformatted(what.c_str());
        }
        ImGui::EndTable();
      }
      ImGui::Text("session: %s", c.session_path().c_str());
    }
    ImGui::End();
  }
  const ImVec2 size = ImGui::GetIO().DisplaySize;
  if (c.stats_visible() && !stats.empty()) {
    ImGui::SetNextWindowPos(ImVec2(size.x - 8, 8), ImGuiCond_Always, ImVec2(1, 0));
    ImGui::SetNextWindowBgAlpha(0.75f);
    if (ImGui::Begin("stats", nullptr, fixed | ImGuiWindowFlags_NoTitleBar | ImGuiWindowFlags_NoInputs))
      for (const std::string& l : stats) ImGui::TextUnformatted(l.c_str());
    ImGui::End();
  }
  const int sel = c.selected();
  if (c.panel_visible() && sel >= 0) {
    if (size_t(sel) < shown.closeups.size() && shown.closeups[size_t(sel)].center_px) {
      // A ring round the selected closeup's screen domain.
      const Closeup& sc = shown.closeups[size_t(sel)];
      const ImVec2 ctr(float(sc.center_px->x), float(sc.center_px->y));
      const ImU32 col = IM_COL32(255, 210, 60, 230);
      ImDrawList* dl = ImGui::GetForegroundDrawList();
      if (sc.kind == CloseupKind::Volume3D && sc.radius_px) {
        dl->AddCircle(ctr, float(*sc.radius_px) + 4.0f, col, 0, 2.0f);
      } else if (sc.size_px) {
        const float hw = float(sc.size_px->x) * 0.5f + 4.0f, hh = float(sc.size_px->y) * 0.5f + 4.0f;
        dl->AddRect(ImVec2(ctr.x - hw, ctr.y - hh), ImVec2(ctr.x + hw, ctr.y + hh), col, 0.0f, 0, 2.0f);
      }
    }
    ImGui::SetNextWindowPos(ImVec2(size.x - 8, size.y - 8), ImGuiCond_Always, ImVec2(1, 1));
    ImGui::SetNextWindowBgAlpha(0.8f);
    if (ImGui::Begin("selected closeup", nullptr, fixed | ImGuiWindowFlags_NoInputs))
      for (const std::string& l : closeup_panel_lines(c.scene(), c.volumes(), sel)) ImGui::TextUnformatted(l.c_str());
    ImGui::End();
  }
  if (c.entry() != Entry::None) {
    // The typed text comes from the controller (text events), so a replay
    // types exactly as a user does; ImGui only shows it.
    ImGui::SetNextWindowPos(ImVec2(8, size.y - 8), ImGuiCond_Always, ImVec2(0, 1));
    if (ImGui::Begin("entry", nullptr, fixed | ImGuiWindowFlags_NoTitleBar | ImGuiWindowFlags_NoInputs)) {
      ImGui::Text("%s %s_", c.entry() == Entry::Annotation ? "annotation:" : "open session:", c.entry_text().c_str());
      ImGui::TextDisabled("Enter: done   Escape: cancel");
    }
    ImGui::End();
  }
  if (!c.error().empty()) {
    ImGui::SetNextWindowPos(ImVec2(size.x * 0.5f, 8), ImGuiCond_Always, ImVec2(0.5f, 0));
    ImGui::SetNextWindowBgAlpha(0.9f);
    if (ImGui::Begin("error", nullptr, fixed | ImGuiWindowFlags_NoTitleBar | ImGuiWindowFlags_NoInputs)) {
      ImGui::PushTextWrapPos(size.x * 0.9f);
      ImGui::TextColored(ImVec4(1.0f, 0.45f, 0.4f, 1.0f), "error: %s", c.error().c_str());
      ImGui::PopTextWrapPos();
    }
    ImGui::End();
  }
}

}  // namespace closeup::ui
