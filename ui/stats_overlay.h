// The viewer's stats toggle (key t): how long the last frame took and what
// it re-rendered, as text lines for the overlay. Plain C++ (no ImGui), so a
// test reads the same lines the window shows. More counters (samples,
// bytes, samples: host/frame/frame_stats) follow, as `render --stats` prints them.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "host/frame/frame.h"
#include "host/frame/frame_stats.h"

namespace closeup::ui {

// What one frame cost: its renderer's stats, the passes it ran (the
// difference of FrameRenderer::runs() across it), the OpenCL dispatches it
// enqueued and the wall time from the edit to the image.
struct FrameCost {
  FrameStats stats;  // times, dispatches, bytes, tiles and (counted) samples per pass
  PassRuns ran;
  size_t dispatches = 0;
  double frame_ms = 0.0;
};

// `after` - `before`, pass by pass.
PassRuns runs_between(const PassRuns& before, const PassRuns& after);

// "frame 12.3 ms, 5 dispatches", the passes run with their times, tiles
// cast, composite pixels, then format_frame_stats (bytes, samples taken and
// skipped); "unchanged: nothing re-rendered" for a frame that ran no pass.
std::vector<std::string> stats_lines(const FrameCost& cost);

}  // namespace closeup::ui
