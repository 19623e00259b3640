#include "host/frame/orientation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace closeup {

namespace {

// Below this size (px) a closeup carries no marks: they would cover it.
constexpr double kMinMarkedClosePx = 64.0;
constexpr double kMarginPx = 3.0;
constexpr double kBarWidthPx = 2.0;
constexpr double kTriadArmFraction = 0.16;  // of a 3D closeup's radius

void add_text(OrientationMarks& m, const std::string& text, glm::dvec2 top_left, int font) {
  if (!text.empty()) m.runs.push_back({text, top_left, font});
}

// Markers inside the box [lo, hi] (px), one at the middle of each edge.
void add_markers(OrientationMarks& m, const EdgeMarkers& e, glm::dvec2 lo, glm::dvec2 hi, int font) {
  const glm::dvec2 mid = 0.5 * (lo + hi);
  const glm::dvec2 l = glm::dvec2(text_box(e.left, font)), r = glm::dvec2(text_box(e.right, font));
  const glm::dvec2 t = glm::dvec2(text_box(e.top, font)), b = glm::dvec2(text_box(e.bottom, font));
  add_text(m, e.left, {lo.x + kMarginPx, mid.y - 0.5 * l.y}, font);
  add_text(m, e.right, {hi.x - kMarginPx - r.x, mid.y - 0.5 * r.y}, font);
  add_text(m, e.top, {mid.x - 0.5 * t.x, lo.y + kMarginPx}, font);
  add_text(m, e.bottom, {mid.x - 0.5 * b.x, hi.y - kMarginPx - b.y}, font);
}

// A scale bar whose left end is at `left` (px, the bar's baseline), its
// length written above it.
void add_bar(OrientationMarks& m, const ScaleBar& bar, glm::dvec2 left, int font) {
  if (!(bar.length_px > 0)) return;
  m.segments.push_back({left, left + glm::dvec2(bar.length_px, 0.0), kBarWidthPx});
  // End ticks make the length readable against any background.
  for (double x : {0.0, bar.length_px})
    m.segments.push_back({left + glm::dvec2(x, -0.3 * font), left + glm::dvec2(x, 0.0), kBarWidthPx});
  const glm::dvec2 tb = glm::dvec2(text_box(bar.text, font));
  add_text(m, bar.text, {left.x + 0.5 * (bar.length_px - tb.x), left.y - 0.4 * font - tb.y}, font);
}

}  // namespace

std::string direction_letters(const glm::dvec3& d) {
  struct Part {
    double size;
    char letter;
  };
  Part p[3] = {{std::abs(d.x), d.x >= 0 ? 'R' : 'L'}, {std::abs(d.y), d.y >= 0 ? 'A' : 'P'},
               {std::abs(d.z), d.z >= 0 ? 'S' : 'I'}};
  std::stable_sort(p, p + 3, [](const Part& a, const Part& b) { return a.size > b.size; });
  if (!(p[0].size > 0)) return "";
  std::string s(1, p[0].letter);
  if (p[1].size >= 0.5 * p[0].size) s += p[1].letter;
  return s;
}

EdgeMarkers edge_markers(const glm::dvec3& right, const glm::dvec3& up) {
  return {direction_letters(-right), direction_letters(right), direction_letters(up), direction_letters(-up)};
}

ScaleBar scale_bar(double mm_per_px, double max_px) {
  ScaleBar b;
  if (!(mm_per_px > 0) || !(max_px > 0) || !std::isfinite(mm_per_px)) return b;
  const double max_mm = mm_per_px * max_px;
  double p = std::pow(10.0, std::floor(std::log10(max_mm)));
  for (double f : {5.0, 2.0, 1.0})
    if (f * p <= max_mm * (1 + 1e-12)) {
      b.length_mm = f * p;
      break;
    }
  if (b.length_mm == 0) b.length_mm = p;  // rounding at a power of ten
  b.length_px = b.length_mm / mm_per_px;
  char buf[32];
  if (b.length_mm >= 1.0) std::snprintf(buf, sizeof buf, "%.0f mm", b.length_mm);
  else std::snprintf(buf, sizeof buf, "%.*f mm", int(std::ceil(-std::log10(b.length_mm) - 1e-9)), b.length_mm);
  b.text = buf;
  return b;
}

std::array<TriadAxis, 3> axis_triad(const CloseupAxes& a, double len) {
  const glm::dvec3 e[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const char letters[3] = {'R', 'A', 'S'};
  std::array<TriadAxis, 3> t;
  for (int i = 0; i < 3; ++i) t[size_t(i)] = {glm::dvec2(glm::dot(e[i], a.right), -glm::dot(e[i], a.up)) * len, letters[i]};
  return t;
}

OrientationMarks orientation_marks(const OverviewCamera& cam, const std::vector<Closeup>& laid_out, int W, int H,
                                   int font) {
  OrientationMarks m;
  add_markers(m, edge_markers(cam.right, cam.up), {0, 0}, {W, H}, font);
  const ScaleBar overview_bar = scale_bar(cam.pixel_mm, 0.25 * W);
  add_bar(m, overview_bar, {kMarginPx + 0.5 * font, H - kMarginPx - 0.5 * font}, font);
  const int small = std::max(8, int(std::lround(0.8 * font)));
  for (const Closeup& c : laid_out) {
    if (!c.center_px) continue;
    const glm::dvec2 ctr = *c.center_px;
    const CloseupAxes ax = closeup_axes(c);
    const double k = closeup_mm_per_px(c);
    if (c.kind == CloseupKind::Slice2D) {
      if (!c.size_px || std::min(c.size_px->x, c.size_px->y) < kMinMarkedClosePx) continue;
      const glm::dvec2 half = 0.5 * *c.size_px;
      add_markers(m, edge_markers(ax.right, ax.up), ctr - half, ctr + half, small);
      add_bar(m, scale_bar(k, 0.4 * c.size_px->x), {ctr.x - half.x + kMarginPx + 0.5 * small, ctr.y + half.y - kMarginPx - 0.5 * small},
              small);
    } else {
      if (!c.radius_px || 2.0 * *c.radius_px < kMinMarkedClosePx) continue;
      const double r = *c.radius_px;
      // Triad in the lower left, inside the circle.
      const glm::dvec2 o = ctr + glm::dvec2(-0.55 * r, 0.45 * r);
      for (const TriadAxis& t : axis_triad(ax, kTriadArmFraction * r)) {
        if (glm::length(t.tip_px) < 1.0) continue;  // along the view direction: nothing to draw
        m.segments.push_back({o, o + t.tip_px, 1.5});
        const glm::dvec2 tb = glm::dvec2(text_box(std::string(1, t.letter), small));
        const glm::dvec2 dir = t.tip_px / glm::length(t.tip_px);
        add_text(m, std::string(1, t.letter), o + t.tip_px + dir * (0.5 * small) - 0.5 * tb, small);
      }
      // Scale bar at the bottom, centred.
      const ScaleBar bar = scale_bar(k, 0.6 * r);
      add_bar(m, bar, {ctr.x - 0.5 * bar.length_px, ctr.y + 0.8 * r}, small);
    }
  }
  return m;
}

}  // namespace closeup
