// What one frame cost: per pass, its host wall time, the dispatches, the
// bytes uploaded and read back, what it cast (tiles, the overview's
// resolution, the pixels composited) and, when the renderer counts samples
// (FrameRenderer's count_samples), the samples taken and skipped. `closeup render --stats` prints it; the viewer's stats
// show the same lines (format_frame_stats).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "host/gpu/sample_counters.h"

namespace closeup {

// The device work of one pass of a frame (or of the volume upload before
// the passes).
struct PassCost {
  size_t dispatches = 0;
  size_t uploaded_bytes = 0, read_back_bytes = 0;
  PassCost& operator+=(const PassCost& o);
};

struct FrameStats {
  // volumes: the device volumes' upload; composite: decorations, text and
  // the composite with its read-back.
  PassCost volumes, overview, closeups, composite;
  // Host wall time per pass; composite_ms: decorations, text and the composite.
  double overview_ms = 0, layout_ms = 0, closeups_ms = 0, composite_ms = 0;
  // ... and of the stages within them: the display stage (before the
  // overview); the labels' room (LabelRoom, within layout_ms); the labels'
  // texts and PET figures (within layout_ms or composite_ms, whichever made
  // them first); the text layer (within composite_ms).
  double displays_ms = 0, room_ms = 0, labels_ms = 0, text_ms = 0;
  bool overview_cast = false, closeups_cast = false;  // what this frame actually dispatched
  bool overview_recoloured = false;  // a new window or LUT applied to the kept overview values, no cast
  size_t closeup_tiles = 0;       // CU_TILE^2-pixel tiles whose closeup colours this frame cast
  int overview_shift = 0;         // the overview shown is cast at 1 / 2^shift of the image's size (preview)
  size_t composite_pixels = 0;    // pixels the composite re-ran this frame (the region the passes changed)
  int preview_closeups = 0;       // closeups shown as previews (FrameOptions::preview_closeups) this frame
  bool samples_counted = false;   // the counts below were taken
  SampleCounts overview_samples;  // trilinear cells with the exact MIP
  SampleCounts closeup_samples;   // 3D closeups' samples, and the 2D ones' slab samples
  PassCost total() const;
};

// The stats as lines of text, one pass a line (no trailing newlines).
std::vector<std::string> format_frame_stats(const FrameStats& s);

// What the first frame waited for, host wall time: building the kernels
// (with their first enqueue, where PoCL compiles per local size; a cold
// PoCL cache compiles them from source), loading the volumes (beside the
// kernels' build, on another thread), bricking and uploading them, and the
// first frame's passes. The viewer's first frame is a preview (its
// closeups at a quarter of the rays): refine_ms is the full-quality frame
// that follows it; shown_ms is when the first frame was on screen (or
// written), counted from the process's start.
struct StartupCost {
  double kernels_ms = 0, volumes_load_ms = 0, volumes_upload_ms = 0, first_frame_ms = 0;
  double refine_ms = 0, shown_ms = 0;  // 0: not measured
};
// "startup: kernels 812 ms, volumes loaded 640 ms, bricked and uploaded 95 ms, first frame 310 ms"
// then, where measured, ", full quality 120 ms after it" and ", shown 1400 ms after the process started".
std::string format_startup(const StartupCost& s);
// Wall time since this process started (Linux: /proc/self/stat, 10 ms
// resolution); 0 where it cannot be read.
double ms_since_process_start();
// "frames: p50 12.3 ms, p95 30.1 ms, max 41.0 ms (of the last 120)": host
// wall time of the frames in `ms` (empty: "").
std::string format_frame_percentiles(const std::vector<double>& ms);

}  // namespace closeup
