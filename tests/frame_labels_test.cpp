// The frame's labels as the frame places them (layout pass, room for the
// labels, label_runs): every label box off the overview's foreground, off
// every closeup, every other label, every fan and the overview's scale bar
// and orientation letters, on the demo scene, a hotspot session and 20
// random scenes; long labels wrap at spaces. The overlap checks here are the
// test's own geometry (box against circle, box, triangle), not layout/'s.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "host/analysis/hotspots.h"
#include "host/frame/frame.h"
#include "host/frame/labels.h"
#include "host/frame/layout_pass.h"
#include "host/frame/orientation.h"
#include "host/frame/text_overlay.h"
#include "host/scene/closeup_geometry.h"
#include "layout/fan.h"
#include "tests/test_device.h"
#include "tests/test_scenes.h"

namespace closeup {
namespace {

struct Box {
  glm::dvec2 lo, hi;
};

bool boxes_overlap(const Box& a, const Box& b) {
  return a.lo.x < b.hi.x && a.hi.x > b.lo.x && a.lo.y < b.hi.y && a.hi.y > b.lo.y;
}

// Open overlap of a box and a closeup's screen domain (circle or box),
// 1e-6 px tolerance for labels that touch.
bool box_over_closeup(const Box& b, const Closeup& c) {
  const glm::dvec2 m = *c.center_px;
  if (c.kind == CloseupKind::Volume3D) {
    const glm::dvec2 q = glm::clamp(m, b.lo, b.hi);
    return glm::distance(q, m) < *c.radius_px - 1e-6;
  }
  const glm::dvec2 h = 0.5 * *c.size_px - 1e-6;
  return boxes_overlap(b, {m - h, m + h});
}

// Open overlap of a box and a triangle: does any point of one lie strictly
// inside the other, or do edges properly cross (sampled along the edges at
// 0.25 px, enough for px-sized decisions).
bool box_over_triangle(const Box& b, const glm::dvec2 t[3]) {
  auto in_tri = [&](glm::dvec2 p) {
    double s[3];
    for (int k = 0; k < 3; ++k) {
      const glm::dvec2 e = t[(k + 1) % 3] - t[k], d = p - t[k];
      s[k] = e.x * d.y - e.y * d.x;
    }
    return (s[0] > 1e-9 && s[1] > 1e-9 && s[2] > 1e-9) || (s[0] < -1e-9 && s[1] < -1e-9 && s[2] < -1e-9);
  };
  auto in_box = [&](glm::dvec2 p) { return p.x > b.lo.x && p.x < b.hi.x && p.y > b.lo.y && p.y < b.hi.y; };
  for (int k = 0; k < 3; ++k) {
    const glm::dvec2 a = t[k], e = t[(k + 1) % 3] - a;
    const int n = std::max(1, int(std::ceil(glm::length(e) / 0.25)));
    for (int s = 0; s <= n; ++s)
      if (in_box(a + e * (double(s) / n))) return true;
  }
  const glm::dvec2 corners[4] = {b.lo, {b.hi.x, b.lo.y}, b.hi, {b.lo.x, b.hi.y}};
  for (const glm::dvec2& p : corners)
    if (in_tri(p)) return true;
  return false;
}

// Counts of what the frame's labels cover in one laid-out frame.
struct Covered {
  long foreground_px = 0;
  int closeups = 0, labels = 0, fans = 0, marks = 0;
  int touching = 0;  // labels within the side spacing of their closeup's box
};

// The overview's scale bar and orientation letters as drawn (text boxes and
// line bounds), without any halo.
std::vector<Box> overview_marks(const OverviewCamera& camera, int W, int H) {
  const OrientationMarks m = orientation_marks(camera, {}, W, H, label_font_px(W, H));
  std::vector<Box> boxes;
  for (const TextRun& r : m.runs) boxes.push_back({r.origin_px, r.origin_px + glm::dvec2(text_box(r.text, r.font_px))});
  for (const Segment& sg : m.segments) {
    const glm::dvec2 h(0.5 * sg.width_px);
    boxes.push_back({glm::min(sg.a, sg.b) - h, glm::max(sg.a, sg.b) + h});
  }
  return boxes;
}

Covered frame_labels(const Scene& scene, const SceneVolumes& vols, const std::vector<Closeup>& laid_out,
                     const OverviewCamera& camera, const std::vector<uint8_t>& fg) {
  const int W = scene.image.width, H = scene.image.height;
  std::vector<std::string> texts;
  for (const Closeup& c : laid_out) texts.push_back(closeup_label(c, scene, vols, closeup_magnification(c, camera)));
  const std::vector<TextRun> runs = label_runs(texts, laid_out, W, H, fg, camera);
  Covered cov;
  const std::vector<Box> marks = overview_marks(camera, W, H);
  std::vector<Box> boxes;
  for (const TextRun& r : runs) boxes.push_back({r.origin_px, r.origin_px + glm::dvec2(text_box(r.text, r.font_px))});
  for (size_t i = 0; i < boxes.size(); ++i) {
    const Box& b = boxes[i];
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x)
        if (x + 0.5 >= b.lo.x && x + 0.5 < b.hi.x && y + 0.5 >= b.lo.y && y + 0.5 < b.hi.y &&
            fg[size_t(y) * W + x] > kForegroundThreshold)
          ++cov.foreground_px;
    for (const Closeup& c : laid_out) cov.closeups += box_over_closeup(b, c) ? 1 : 0;
    for (size_t j = 0; j < i; ++j) cov.labels += boxes_overlap(b, boxes[j]) ? 1 : 0;
    for (const Closeup& c : laid_out) {
      const layout::Fan f = layout::fan_for(screen_domain(c), camera.project(c.center_mm));
      const glm::dvec2 t[3] = {f.anchor_px, f.p0, f.p1};
      cov.fans += f.visible && box_over_triangle(b, t) ? 1 : 0;
    }
    for (const Box& m : marks) cov.marks += boxes_overlap(b, m) ? 1 : 0;
    const glm::dvec2 m = *laid_out[i].center_px;
    const glm::dvec2 h = laid_out[i].kind == CloseupKind::Volume3D ? glm::dvec2(*laid_out[i].radius_px)
                                                                     : 0.5 * *laid_out[i].size_px;
    const glm::dvec2 gap = glm::max(glm::max(b.lo - (m + h), (m - h) - b.hi), glm::dvec2(0.0));
    cov.touching += std::max(gap.x, gap.y) <= 6.0 + 1e-6 ? 1 : 0;
  }
  return cov;
}

void expect_clear(const Covered& c, const std::string& what) {
  EXPECT_EQ(c.foreground_px, 0) << what;
  EXPECT_EQ(c.closeups, 0) << what << ": label over a closeup";
  EXPECT_EQ(c.labels, 0) << what << ": label over a label";
  EXPECT_EQ(c.fans, 0) << what << ": label over a fan";
  EXPECT_EQ(c.marks, 0) << what << ": label over the scale bar or an orientation letter";
}

TEST(FrameLabels, DemoSceneLabelsCoverNothing) {
  ClContext& cl = test_context();
  PhantomScene ps(1024, 1024);
  FrameRenderer fr(cl);
  const Frame f = fr.render(ps.scene, ps.vols);
  expect_clear(frame_labels(ps.scene, ps.vols, f.closeups, f.camera, fr.foreground()), "demo");
}

// Touching labels measured 2026-12-20 (1024 px): the demo 8 of 8 and the
// hotspot session 8 of 9 (before long labels wrapped and the marks were
// obstacles: 7 of 8 and 3 of 9).
TEST(FrameLabels, DemoSceneLabelsTouchTheirCloseups) {
  ClContext& cl = test_context();
  PhantomScene ps(1024, 1024);
  FrameRenderer fr(cl);
  const Frame f = fr.render(ps.scene, ps.vols);
  EXPECT_EQ(frame_labels(ps.scene, ps.vols, f.closeups, f.camera, fr.foreground()).touching, int(f.closeups.size()));
}

TEST(FrameLabels, HotspotSessionLabelsCoverNothing) {
  ClContext& cl = test_context();
  PhantomScene ps(1024, 1024);
  // The session `closeup hotspots --out` writes (hotspot_closeups).
  ps.scene.closeups = hotspot_closeups(find_hotspots(ps.ph.pet), ps.scene, "PET");
  ASSERT_GE(ps.scene.closeups.size(), 3u);
  FrameRenderer fr(cl);
  const Frame f = fr.render(ps.scene, ps.vols);
  const Covered c = frame_labels(ps.scene, ps.vols, f.closeups, f.camera, fr.foreground());
  expect_clear(c, "hotspot session");
  EXPECT_GE(c.touching, int(f.closeups.size()) - 1) << "hotspot labels touching their closeups";
}

// The words of a text in order (lines and spaces dropped).
std::vector<std::string> words_of(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  std::vector<std::string> w;
  for (size_t k = 0; (k = s.find_first_not_of(' ', k)) != std::string::npos;) {
    const size_t e = std::min(s.find(' ', k), s.size());
    w.push_back(s.substr(k, e - k));
    k = e;
  }
  return w;
}

// Reference for the balanced wrap: over every way of breaking the text's
// lines at spaces onto at most max_lines lines (a break drops the spaces
// there), the smallest width (text_box) of the widest line.
int narrowest_on(const std::string& text, size_t max_lines, int font) {
  std::vector<std::string> lines;
  size_t start = 0;
  for (size_t nl; (nl = text.find('\n', start)) != std::string::npos; start = nl + 1) lines.push_back(text.substr(start, nl - start));
  lines.push_back(text.substr(start));
  // Each line as (gap before, word) pairs; the break points are the gaps
  // between its words.
  struct Part {
    std::string gap, word;
  };
  std::vector<std::vector<Part>> parts;
  size_t gaps = 0;
  for (const std::string& line : lines) {
    parts.emplace_back();
    for (size_t k = 0; k < line.size();) {
      const size_t ws = line.find_first_not_of(' ', k);
      if (ws == std::string::npos) break;
      const size_t we = std::min(line.find(' ', ws), line.size());
      parts.back().push_back({line.substr(k, ws - k), line.substr(ws, we - ws)});
      k = we;
    }
    gaps += parts.back().empty() ? 0 : parts.back().size() - 1;
  }
  int best = std::numeric_limits<int>::max();
  for (std::uint64_t breaks = 0; breaks < (std::uint64_t(1) << gaps); ++breaks) {
    size_t bit = 0, count = 0;
    int widest = 0;
    for (const std::vector<Part>& ps : parts) {
      std::string cur = ps.empty() ? "" : ps[0].gap + ps[0].word;
      for (size_t w = 1; w < ps.size(); ++w, ++bit) {
        if (breaks >> bit & 1) {
          widest = std::max(widest, text_box(cur, font).x);
          ++count;
          cur = ps[w].word;
        } else {
          cur += ps[w].gap + ps[w].word;
        }
      }
      widest = std::max(widest, text_box(cur, font).x);
      ++count;
    }
    if (count <= max_lines) best = std::min(best, widest);
  }
  return best;
}

// A label's forms: its text as it is, then broken at spaces onto one or
// two more lines, each as narrow as its line count allows (against the
// exhaustive reference above), every word kept in order; a line already
// that narrow stays whole.
TEST(FrameLabels, LongLabelsWrapBalancedOntoFewLines) {
  const int font = label_font_px(1024, 1024);
  const std::vector<std::string> texts = {
      "CT+PT  2.0x  physiological uptake only (bladder)\nspot beside bladder",
      "CT+PT  3.1x\nH9 SUVmax 3.9 MTV 0.6 ml",
      "CT+PT  0.7x  H8 SUVmax 5.3 MTV 139.8 ml (myocardium)",
      "CT+PT  2.0x  SUVmax 10.0\nPR (SULpeak -45%)\nsuspicious focus, follow up in 3 months"};
  for (const std::string& text : texts) {
    const std::vector<std::string> forms = label_forms(text, font);
    const size_t lines = size_t(std::count(text.begin(), text.end(), '\n')) + 1;
    const size_t most = lines + 2;
    ASSERT_GE(forms.size(), 2u) << text;
    EXPECT_EQ(forms[0], text);
    for (size_t f = 1; f < forms.size(); ++f) {
      const size_t n = size_t(std::count(forms[f].begin(), forms[f].end(), '\n')) + 1;
      const size_t before = size_t(std::count(forms[f - 1].begin(), forms[f - 1].end(), '\n')) + 1;
      EXPECT_GT(n, before) << forms[f];
      EXPECT_LE(n, most) << forms[f];
      EXPECT_LT(text_box(forms[f], font).x, text_box(forms[f - 1], font).x) << forms[f];
      // The box spans the lines' glyphs, whose left bearings differ by a
      // pixel or two: the reference compares line widths.
      EXPECT_NEAR(text_box(forms[f], font).x, narrowest_on(text, n, font), 2) << forms[f];
      EXPECT_EQ(words_of(forms[f]), words_of(text)) << forms[f];
    }
  }
  // The hotspot session's H9 label: its first line stays whole and its
  // second breaks once, then twice (not onto five short lines).
  const std::vector<std::string> h9 = label_forms(texts[1], font);
  ASSERT_EQ(h9.size(), 3u);
  for (size_t f = 1; f < h9.size(); ++f) EXPECT_EQ(h9[f].rfind("CT+PT  3.1x\n", 0), 0u) << h9[f];
  // A short label stays on one line.
  EXPECT_EQ(label_forms("CT  2.0x", font).size(), 1u);
}

// Random closeups anchored in the phantom's body (PET voxels above a tenth
// of its maximum), 4 to 12 of them, random importance and annotations, laid
// out by the frame's layout pass and given room for their labels as the
// frame does, against the demo overview's foreground.
TEST(FrameLabels, TwentyRandomScenesLabelsCoverNothing) {
  ClContext& cl = test_context();
  PhantomScene ps(1024, 1024);
  FrameRenderer fr(cl);
  const Frame demo = fr.render(ps.scene, ps.vols);
  const std::vector<uint8_t> fg = fr.foreground();
  const Volume& pet = ps.ph.pet;
  const double top = pet.max_value();
  const glm::dmat4 to_world = pet.voxel_to_world();
  std::vector<glm::dvec3> body;
  for (int z = 0; z < pet.dims.z; ++z)
    for (int y = 0; y < pet.dims.y; ++y)
      for (int x = 0; x < pet.dims.x; ++x)
        if (pet.value(x, y, z) > 0.1 * top) body.push_back(glm::dvec3(to_world * glm::dvec4(x, y, z, 1.0)));
  ASSERT_FALSE(body.empty());
  const std::vector<std::string> notes = {"", "lesion", "node, left axilla", "suspicious focus, follow up in 3 months"};
  std::mt19937 rng(20261220);
  for (int scene_no = 0; scene_no < 20; ++scene_no) {
    Scene s = ps.scene;
    s.closeups.clear();
    const int n = 4 + int(rng() % 9);
    for (int i = 0; i < n; ++i) {
      Closeup c = ps.scene.closeups[size_t(i) % ps.scene.closeups.size()];
      c.center_px.reset();
      c.radius_px.reset();
      c.size_px.reset();
      c.center_mm = body[rng() % body.size()];
      c.importance = 0.2 + 0.8 * double(rng() % 1000) / 1000.0;
      c.annotation = notes[rng() % notes.size()];
      s.closeups.push_back(c);
    }
    const LayoutPassInput in{&s, &demo.camera, &fg, true};
    LaidOut laid = lay_out(in);
    std::vector<std::string> texts;
    const std::vector<Closeup> shown = with_screen_domains(s.closeups, laid);
    for (const Closeup& c : shown) texts.push_back(closeup_label(c, s, ps.vols, closeup_magnification(c, demo.camera)));
    laid = with_room_for_labels(laid, s.closeups, texts, 1024, 1024, fg, demo.camera);
    expect_clear(frame_labels(s, ps.vols, with_screen_domains(s.closeups, laid), demo.camera, fg),
                 "random scene " + std::to_string(scene_no) + " (" + std::to_string(n) + " closeups)");
  }
}

}  // namespace
}  // namespace closeup
