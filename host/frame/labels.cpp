#include "host/frame/labels.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "host/frame/decoration_style.h"
#include "host/frame/layout_pass.h"
#include "host/scene/closeup_geometry.h"
#include "host/scene/display.h"
#include "layout/labels.h"

namespace closeup {

std::string closeup_label(const Closeup& c, const Scene& scene, const SceneVolumes& vols, double magnification) {
  std::string mods;
  double suvmax = std::numeric_limits<double>::quiet_NaN();
  for (const std::string& n : c.volumes) {
    const VolumeStyle* st = find_volume(scene, n);
    const std::string m = st ? (st->modality == Modality::Other ? n : modality_name(st->modality)) : n;
    if (mods.find(m) == std::string::npos) mods += (mods.empty() ? "" : "+") + m;
    const Volume* v = vols.get(scene, n);
    if (v && v->modality == Modality::PT && v->suv_factor > 0 && std::isnan(suvmax)) {
      // 3D: the volume domain's sphere; 2D: the sphere of the shown width.
      suvmax = max_in_sphere(*v, c.center_mm, 0.5 * c.size_mm) * v->suv_factor;
    }
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, "  %.1fx", magnification);
  std::string s = mods + buf;
  if (!std::isnan(suvmax)) {
    std::snprintf(buf, sizeof buf, "  SUVmax %.1f", suvmax);
    s += buf;
  }
  if (!c.annotation.empty()) s += "\n" + c.annotation;
  return s;
}

std::vector<std::string> closeup_labels(const std::vector<Closeup>& laid_out, const Scene& scene,
                                        const SceneVolumes& vols, const OverviewCamera& camera) {
  std::vector<std::string> out;
  for (const Closeup& c : laid_out) out.push_back(closeup_label(c, scene, vols, closeup_magnification(c, camera)));
  return out;
}

int label_font_px(int width, int height) {
  return std::max(decoration_style::kLabelMinFontPx, std::min(width, height) / decoration_style::kLabelFontDivisor);
}

std::vector<TextRun> label_runs(const std::vector<std::string>& labels, const std::vector<Closeup>& laid_out,
                                int width, int height) {
  const int font = label_font_px(width, height);
  std::vector<glm::dvec2> sizes;
  std::vector<layout::Outline> domains;
  for (size_t i = 0; i < labels.size(); ++i) {
    sizes.push_back(glm::dvec2(text_box(labels[i], font)));
    domains.push_back(screen_domain(laid_out[i]));
  }
  const std::vector<layout::PlacedLabel> placed =
      layout::place_labels(sizes, domains, width, height, decoration_style::kLabelSpacing);
  std::vector<TextRun> runs;
  for (size_t i = 0; i < labels.size(); ++i) runs.push_back({labels[i], placed[i].origin_px, font});
  return runs;
}

}  // namespace closeup
