#include "host/frame/labels.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "host/analysis/quantitation.h"
#include "host/frame/decoration_style.h"
#include "host/frame/dirty_key.h"
#include "host/frame/layout_pass.h"
#include "host/frame/orientation.h"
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

std::string closeup_figures(const Closeup& c, const Scene& scene, const SceneVolumes& vols) {
  for (const std::string& n : c.volumes) {
    const Volume* v = vols.get(scene, n);
    // Over exactly what the closeup shows: its volume domain (3D) or slab (2D).
    if (v && v->modality == Modality::PT) return pet_units(*v).suv ? figure_text(c, SuvGrid(*v)) : std::string();
  }
  return {};
}

std::string closeup_label(const Closeup& c, const Scene& scene, double magnification, const std::string& figures) {
  std::string mods;
  for (const std::string& n : c.volumes) {
    const VolumeStyle* st = find_volume(scene, n);
    const std::string m = st ? (st->modality == Modality::Other ? n : modality_name(st->modality)) : n;
    if (mods.find(m) == std::string::npos) mods += (mods.empty() ? "" : "+") + m;
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, "  %.1fx", magnification);
  std::string s = mods + buf + figures;
  if (const std::string r = response_label(scene, c); !r.empty()) s += "\n" + r;
  if (!c.annotation.empty()) s += "\n" + c.annotation;
  return s;
}

std::string closeup_label(const Closeup& c, const Scene& scene, const SceneVolumes& vols, double magnification) {
  return closeup_label(c, scene, magnification, closeup_figures(c, scene, vols));
}

int label_font_px(int width, int height) {
  return std::max(decoration_style::kLabelMinFontPx, std::min(width, height) / decoration_style::kLabelFontDivisor);
}

namespace {

// What layout::place_labels reads for the frame's labels: each label's
// forms (its text as it is, then wrapped onto one or two more lines, as
// narrow as each line count allows: label_forms) and their boxes, the
// closeups' outlines and the obstacles (foreground, fans as drawn, the
// overview's scale bar and orientation letters).
struct LabelInputs {
  std::vector<std::vector<std::string>> texts;
  std::vector<std::vector<glm::dvec2>> forms;
  std::vector<layout::Outline> domains;
  std::vector<glm::dvec2> anchors;
  layout::LabelObstacles obstacles;
};

LabelInputs label_inputs(const std::vector<std::string>& labels, const std::vector<Closeup>& laid_out, int width,
                         int height, const std::vector<uint8_t>& foreground, const OverviewCamera& camera) {
  const int font = label_font_px(width, height);
  LabelInputs in;
  if (foreground.size() == size_t(width) * size_t(height)) {
    in.obstacles.foreground = foreground.data();
    in.obstacles.threshold = kForegroundThreshold;
  }
  in.obstacles.marks = label_marks(camera, width, height);
  for (size_t i = 0; i < labels.size(); ++i) {
    in.texts.push_back(label_forms(labels[i], font));
    in.forms.emplace_back();
    for (const std::string& t : in.texts.back()) in.forms.back().push_back(glm::dvec2(text_box(t, font)));
    in.domains.push_back(screen_domain(laid_out[i]));
    in.anchors.push_back(camera.project(laid_out[i].center_mm));
  }
  return in;
}

void set_fans(LabelInputs& in) {
  in.obstacles.fans.clear();
  for (size_t i = 0; i < in.domains.size(); ++i) in.obstacles.fans.push_back(layout::fan_for(in.domains[i], in.anchors[i]));
}

std::vector<layout::PlacedLabel> place(const LabelInputs& in, int width, int height) {
  return layout::place_labels(in.forms, in.domains, width, height, decoration_style::kLabelSpacing, in.obstacles);
}

bool all_touching_and_free(const std::vector<layout::PlacedLabel>& placed) {
  return std::all_of(placed.begin(), placed.end(), [](const layout::PlacedLabel& p) {
    return p.free && int(p.side) <= int(layout::LabelSide::Left);
  });
}

// Rounds of making room: a shrink changes the fans and frees places that
// earlier labels may then take, so the plain placement (label_runs) is
// checked again after each.
constexpr int kRoomRounds = 3;

}  // namespace

LaidOut with_room_for_labels(LaidOut laid_out, const std::vector<Closeup>& scene_closeups,
                             const std::vector<std::string>& labels, int width, int height,
                             const std::vector<uint8_t>& foreground, const OverviewCamera& camera) {
  const std::vector<Closeup> closeups = with_screen_domains(scene_closeups, laid_out);
  if (labels.size() != closeups.size() || closeups.empty()) return laid_out;
  LabelInputs in = label_inputs(labels, closeups, width, height, foreground, camera);
  std::vector<bool> pinned;
  for (const Closeup& c : closeups) pinned.push_back(c.pinned);
  for (int round = 0; round < kRoomRounds; ++round) {
    set_fans(in);
    if (all_touching_and_free(place(in, width, height))) break;
    const std::vector<layout::Outline> before = in.domains;
    in.obstacles.anchors = in.anchors;
    layout::place_labels_making_room(in.forms, in.domains, width, height, decoration_style::kLabelSpacing,
                                     in.obstacles, nullptr, pinned);
    bool any = false;
    for (size_t i = 0; i < in.domains.size(); ++i) {
      const layout::Outline& o = in.domains[i];
      if (o.center_px == before[i].center_px && o.radius_px == before[i].radius_px && o.half_px == before[i].half_px)
        continue;
      any = true;
      ScreenDomain& d = laid_out.screen_domains[i];
      d.center_px = o.center_px;
      if (d.radius_px) d.radius_px = o.radius_px;
      if (d.size_px) d.size_px = 2.0 * o.half_px;
    }
    if (!any) break;
  }
  return laid_out;
}

const LaidOut& LabelRoom::update(const LaidOut& laid_out, const Scene& scene, const OverviewCamera& camera,
                                 const std::vector<uint8_t>& foreground, int foreground_generation,
                                 const std::function<const std::vector<std::string>&()>& labels) {
  // What with_room_for_labels reads: the image size, the foreground, the
  // laid-out screen domains, each closeup's kind, pin and projected anchor,
  // and the sizes of the labels' text boxes (the texts are kept by the
  // frame per closeup, so asking for them costs only their keys): an edit
  // that leaves all of these, such as turning a 3D closeup or a
  // magnification whose label keeps its width, makes no room again.
  const std::vector<std::string>& texts = labels();
  DirtyKey k;
  k.add(scene.image.width).add(scene.image.height).add(foreground_generation).add(laid_out.screen_domains.size());
  for (const ScreenDomain& d : laid_out.screen_domains) {
    k.add(d.center_px.has_value()).add(d.center_px.value_or(glm::dvec2(0.0)));
    k.add(d.radius_px.value_or(-1.0)).add(d.size_px.value_or(glm::dvec2(-1.0)));
  }
  for (const Closeup& c : scene.closeups) k.add(camera.project(c.center_mm)).add(c.kind).add(c.pinned);
  const int font = label_font_px(scene.image.width, scene.image.height);
  for (const std::string& t : texts) k.add(text_box(t, font));
  std::string key = k.str();
  if (key == key_) return roomy_;
  roomy_ = with_room_for_labels(laid_out, scene.closeups, texts, scene.image.width, scene.image.height, foreground,
                                camera);
  key_ = std::move(key);
  return roomy_;
}

std::vector<TextRun> label_runs(const std::vector<std::string>& labels, const std::vector<Closeup>& laid_out,
                                int width, int height, const std::vector<uint8_t>& foreground,
                                const OverviewCamera& camera) {
  LabelInputs in = label_inputs(labels, laid_out, width, height, foreground, camera);
  set_fans(in);
  const std::vector<layout::PlacedLabel> placed = place(in, width, height);
  const int font = label_font_px(width, height);
  std::vector<TextRun> runs;
  for (size_t i = 0; i < labels.size(); ++i) runs.push_back({in.texts[i][size_t(placed[i].form)], placed[i].origin_px, font});
  return runs;
}

namespace {

// A label wider than this many font sizes may wrap (label_forms), onto up
// to this many more lines than it has.
constexpr double kWrapMinEms = 10.0;
constexpr int kMaxExtraLines = 2;

// A text's lines, and its words with the spaces before each ("  " between
// a label's fields, " " within one).
std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  size_t start = 0;
  for (size_t nl; (nl = text.find('\n', start)) != std::string::npos; start = nl + 1) lines.push_back(text.substr(start, nl - start));
  lines.push_back(text.substr(start));
  return lines;
}

// Line `line` broken at spaces into lines no wider than max_px where the
// words allow (a longer word keeps a line of its own): greedily, so it
// takes the fewest lines that width allows.
std::vector<std::string> break_line(const std::string& line, double max_px, int font_px) {
  std::vector<std::string> out;
  std::string cur, gap;
  size_t k = 0;
  while (k < line.size()) {
    const size_t word_start = line.find_first_not_of(' ', k);
    if (word_start == std::string::npos) break;
    const size_t word_end = std::min(line.find(' ', word_start), line.size());
    const std::string word = line.substr(word_start, word_end - word_start);
    gap = line.substr(k, word_start - k);
    if (cur.empty()) cur = out.empty() ? gap + word : word;
    else if (text_box(cur + gap + word, font_px).x <= max_px) cur += gap + word;
    else {
      out.push_back(cur);
      cur = word;
    }
    k = word_end;
  }
  if (!cur.empty() || out.empty()) out.push_back(cur);
  return out;
}

// Every line of the text broken at max_px, joined again.
std::string wrap_at(const std::vector<std::string>& lines, double max_px, int font_px) {
  std::string wrapped;
  for (const std::string& line : lines)
    for (const std::string& part : break_line(line, max_px, font_px)) wrapped += (wrapped.empty() ? "" : "\n") + part;
  return wrapped;
}

size_t line_count(const std::string& text) { return size_t(std::count(text.begin(), text.end(), '\n')) + 1; }

// The text on at most `lines` lines, as narrow as that allows: the smallest
// width (whole px) at which the greedy breaks take no more lines, found by
// bisection (the line count only falls as the width grows). Lines already
// narrower stay whole.
std::string balanced_wrap(const std::vector<std::string>& lines, size_t max_lines, int width_px, int font_px) {
  int lo = 0, hi = width_px;  // hi: the text as it is fits
  while (hi - lo > 1) {
    const int mid = lo + (hi - lo) / 2;
    (line_count(wrap_at(lines, mid, font_px)) <= max_lines ? hi : lo) = mid;
  }
  return wrap_at(lines, hi, font_px);
}

}  // namespace

std::vector<std::string> label_forms(const std::string& text, int font_px) {
  std::vector<std::string> forms = {text};
  const int width = text_box(text, font_px).x;
  if (width <= kWrapMinEms * font_px) return forms;
  const std::vector<std::string> lines = split_lines(text);
  for (size_t n = lines.size() + 1; n <= lines.size() + kMaxExtraLines; ++n) {
    const std::string wrapped = balanced_wrap(lines, n, width, font_px);
    // Only a form narrower than the last one is worth a try.
    if (text_box(wrapped, font_px).x < text_box(forms.back(), font_px).x) forms.push_back(wrapped);
  }
  return forms;
}

std::vector<layout::LabelObstacles::Mark> label_marks(const OverviewCamera& camera, int width, int height) {
  const int font = label_font_px(width, height);
  const OrientationMarks marks = orientation_marks(camera, {}, width, height, font);
  std::vector<layout::LabelObstacles::Mark> boxes;
  // The text layer's halo reaches past a glyph or a line.
  const glm::dvec2 halo(decoration_style::kLabelHaloPx);
  for (const TextRun& r : marks.runs)
    boxes.push_back({r.origin_px - halo, r.origin_px + glm::dvec2(text_box(r.text, r.font_px)) + halo});
  for (const Segment& sg : marks.segments) {
    const glm::dvec2 pad = halo + glm::dvec2(0.5 * sg.width_px);
    boxes.push_back({glm::min(sg.a, sg.b) - pad, glm::max(sg.a, sg.b) + pad});
  }
  return boxes;
}

}  // namespace closeup
