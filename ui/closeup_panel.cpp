#include "ui/closeup_panel.h"

#include <cstdio>

#include "host/frame/displays.h"
#include "host/scene/response_table.h"
#include "host/scene/twins.h"


namespace closeup::ui {

namespace {

std::string fmt(const char* f, double a, double b = 0, double c = 0) {
  char buf[200];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

}  // namespace

std::vector<std::string> closeup_panel_lines(const Scene& scene, const SceneVolumes& vols, int index) {
  if (index < 0 || size_t(index) >= scene.closeups.size()) return {};
  const Closeup& c = scene.closeups[size_t(index)];
  const bool is3d = c.kind == CloseupKind::Volume3D;
  std::vector<std::string> out;
  out.push_back("closeup " + std::to_string(index) + ": " + (is3d ? "3D " : "2D ") +
                (is3d ? style3d_name(c.style3d) : style2d_name(c.style2d)) +
                (is3d ? std::string() : std::string(" ") + alignment_name(c.alignment)));
  std::string mods = "modalities:";
  for (const std::string& n : c.volumes) {
    const VolumeStyle* v = find_volume(scene, n);
    mods += " " + n + (v ? std::string(" (") + modality_name(v->modality) + ")" : std::string());
  }
  out.push_back(mods);
  out.push_back(fmt("centre (%.1f, %.1f, %.1f) mm", c.center_mm.x, c.center_mm.y, c.center_mm.z));
  out.push_back(is3d ? fmt("size %.1f mm (sphere diameter)", c.size_mm)
                     : fmt("size %.1f mm wide, slab %.1f mm", c.size_mm, c.thickness_mm));
  out.push_back(fmt("importance %.2f", c.importance) + (c.pinned ? ", pinned" : ""));
  // The window of each volume as this closeup shows it: its own, the
  // volume's, else the data's.
  for (const std::string& n : c.volumes) {
    const VolumeStyle* v = find_volume(scene, n);
    if (!v) continue;
    std::optional<glm::dvec2> w;
    std::optional<Lut> lut = v->lut;
    if (auto it = c.display.find(n); it != c.display.end()) {
      w = it->second.window;
      if (it->second.lut) lut = it->second.lut;
    }
    if (!w) w = v->window;
    if (!w)
      if (const Volume* data = vols.get(scene, n)) w = shown_volume(*v, *data).window;
    out.push_back("window " + n + (w ? fmt(" [%g, %g]", w->x, w->y) : std::string(" from the data")) +
                  (lut ? std::string(", ") + lut_name(*lut) : std::string()));
  }
  if (!c.annotation.empty()) out.push_back("annotation: " + c.annotation);
  if (c.hotspot != HotspotReview::None)
    out.push_back(c.hotspot == HotspotReview::Accepted ? "hotspot: accepted" : "hotspot: candidate (y accept, x reject)");
  // A follow-up reading: the closeup's time point and lesion, then the
  // whole response table.
  if (const std::string r = response_label(scene, c); !r.empty()) {
    const int twin = find_twin(scene, size_t(index));
    out.push_back(r + (twin >= 0 ? ", twin: closeup " + std::to_string(twin) : std::string(", no twin")));
  }
  for (const std::string& l : response_lines(scene.response)) out.push_back(l);
  return out;
}

}  // namespace closeup::ui
