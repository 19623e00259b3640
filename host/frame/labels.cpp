#include "host/frame/labels.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "host/analysis/quantitation.h"
#include "host/frame/decoration_style.h"
#include "host/frame/layout_pass.h"
#include "host/scene/closeup_geometry.h"
#include "host/scene/twins.h"
#include "layout/labels.h"

namespace closeup {

namespace {

// " SUVmax 12.0  SUVpeak 9.8 ..." for the figures the closeup asks for: its
// lesion's (quantify_closeup), or a note that it shows only physiological
// uptake; "domain SUVmax" is the maximum over all it shows.
std::string figure_text(const Closeup& c, const SuvGrid& pet) {
  static const std::vector<std::string> kDefault = {"suvmax"};
  const std::vector<std::string>& want = c.figures ? *c.figures : kDefault;
  if (want.empty()) return "";
  auto asked = [&](const char* f) { return std::find(want.begin(), want.end(), f) != want.end(); };
  QuantitationRequest req;
  req.peak = asked("suvpeak");
  const Quantitation q = quantify_closeup(c, pet, req);
  if (q.domain_voxels == 0) return "";
  // SUVmax, SULmax, SUVbsa max; without an SUV factor "max": figures in stored units.
  const char* unit = q.units.prefix.c_str();
  std::string s;
  char buf[160];
  auto add = [&](const char* fmt, double x) {
    std::snprintf(buf, sizeof buf, fmt, unit, x);
    s += buf;
  };
  if (!q.has_lesion && !q.physiological.empty()) s += "  physiological uptake only (" + q.physiological + ")";
  if (q.has_lesion) {
    if (asked("suvmax")) add("  %smax %.1f", q.suvmax);
    if (asked("suvpeak")) add("  %speak %.1f", q.suvpeak);
  }
  if (q.has_lesion && !q.lesion.region.empty()) {
    if (asked("suvmean")) add("  %smean %.1f", q.lesion.suvmean);
    if (asked("mtv")) {
      std::snprintf(buf, sizeof buf, "  MTV %.1f ml", q.lesion.mtv_ml);
      s += buf;
    }
    if (asked("tlg")) {
      std::snprintf(buf, sizeof buf, "  TLG %.1f", q.lesion.tlg);
      s += buf;
    }
  }
  if (asked("domain_suvmax")) add("  domain %smax %.1f", q.domain_suvmax);
  return s;
}

}  // namespace

std::string closeup_label(const Closeup& c, const Scene& scene, const SceneVolumes& vols, double magnification) {
  std::string mods;
  const Volume* pet = nullptr;
  for (const std::string& n : c.volumes) {
    const VolumeStyle* st = find_volume(scene, n);
    const std::string m = st ? (st->modality == Modality::Other ? n : modality_name(st->modality)) : n;
    if (mods.find(m) == std::string::npos) mods += (mods.empty() ? "" : "+") + m;
    const Volume* v = vols.get(scene, n);
    if (v && v->modality == Modality::PT && !pet) pet = v;
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, "  %.1fx", magnification);
  std::string s = mods + buf;
  // Over exactly what the closeup shows: its volume domain (3D) or slab (2D).
  if (pet && pet_units(*pet).suv) s += figure_text(c, SuvGrid(*pet));
  if (const std::string r = response_label(scene, c); !r.empty()) s += "\n" + r;
  if (!c.annotation.empty()) s += "\n" + c.annotation;
  return s;
}

int label_font_px(int width, int height) {
  return std::max(decoration_style::kLabelMinFontPx, std::min(width, height) / decoration_style::kLabelFontDivisor);
}

std::vector<TextRun> label_runs(const std::vector<std::string>& labels, const std::vector<Closeup>& laid_out,
                                int width, int height, const std::vector<uint8_t>& foreground,
                                const OverviewCamera& camera) {
  const int font = label_font_px(width, height);
  std::vector<glm::dvec2> sizes;
  std::vector<layout::Outline> domains;
  layout::LabelObstacles obstacles;
  if (foreground.size() == size_t(width) * size_t(height)) {
    obstacles.foreground = foreground.data();
    obstacles.threshold = kForegroundThreshold;
  }
  for (size_t i = 0; i < labels.size(); ++i) {
    sizes.push_back(glm::dvec2(text_box(labels[i], font)));
    domains.push_back(screen_domain(laid_out[i]));
  }
  for (const Closeup& c : laid_out) obstacles.fans.push_back(layout::fan_for(screen_domain(c), camera.project(c.center_mm)));
  const std::vector<layout::PlacedLabel> placed =
      layout::place_labels(sizes, domains, width, height, decoration_style::kLabelSpacing, obstacles);
  std::vector<TextRun> runs;
  for (size_t i = 0; i < labels.size(); ++i) runs.push_back({labels[i], placed[i].origin_px, font});
  return runs;
}

}  // namespace closeup
