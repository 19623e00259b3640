#include "ui/stats_overlay.h"

#include <cstdio>

namespace closeup::ui {

PassRuns runs_between(const PassRuns& b, const PassRuns& a) {
  PassRuns d;
  d.displays = a.displays - b.displays;
  d.overview = a.overview - b.overview;
  d.layout = a.layout - b.layout;
  d.closeups = a.closeups - b.closeups;
  d.decorations = a.decorations - b.decorations;
  d.text = a.text - b.text;
  d.composite = a.composite - b.composite;
  d.closeup_tiles = a.closeup_tiles - b.closeup_tiles;
  return d;
}

namespace {
std::string format(const char* fmt, double a, double b = 0, double c = 0) {
  char buf[160];
  std::snprintf(buf, sizeof buf, fmt, a, b, c);
  return buf;
}
}  // namespace

std::vector<std::string> stats_lines(const FrameCost& c) {
  const FrameStats& t = c.stats;
  const PassRuns& r = c.ran;
  std::vector<std::string> out;
  out.push_back(format("frame %.1f ms, %.0f dispatches", c.frame_ms, double(c.dispatches)));
  if (r.displays + r.overview + r.layout + r.closeups + r.decorations + r.text + r.composite == 0) {
    out.push_back("unchanged: nothing re-rendered");
    return out;
  }
  std::string passes = "passes run:";
  const std::pair<const char*, int> each[] = {{"displays", r.displays}, {"overview", r.overview}, {"layout", r.layout},
                                              {"closeups", r.closeups}, {"decorations", r.decorations},
                                              {"text", r.text},         {"composite", r.composite}};
  for (const auto& [name, n] : each)
    if (n > 0) passes += std::string(" ") + name;
  out.push_back(passes);
  if (r.displays > 0) out.push_back(format("displays %.1f ms", t.displays_ms));
  if (r.overview > 0)
    out.push_back(t.overview_shift > 0 ? format("overview %.1f ms at 1/%.0f resolution", t.overview_ms,
                                                double(1 << t.overview_shift))
                                       : format("overview %.1f ms", t.overview_ms));
  if (r.layout > 0 || t.room_ms > 0.05)
    out.push_back(format("layout %.1f ms, of it the labels' room %.1f ms", t.layout_ms, t.room_ms));
  if (t.labels_ms > 0.05) out.push_back(format("labels and their PET figures %.1f ms", t.labels_ms));
  if (r.text > 0) out.push_back(format("text %.1f ms", t.text_ms));
  if (r.closeups > 0) out.push_back(format("closeups %.1f ms, %.0f tiles cast", t.closeups_ms, double(t.closeup_tiles)));
  out.push_back(format("decorations + text + composite %.1f ms, %.0f composite pixels", t.composite_ms,
                       double(t.composite_pixels)));
  for (std::string& l : format_frame_stats(c.stats)) out.push_back(std::move(l));
  return out;
}

}  // namespace closeup::ui
