// The session file: a whole closeup configuration (volumes and how they are
// shown, overview camera, closeups with their volume and screen domains,
// layout constants) as JSON that reopens interactively, the paper's
// "interactive report".
//
// Format v1 (top level `"closeup_session": 1`):
//   volumes   [{name, path, modality, window?, lut?, fused_lut?, tf?}]
//             path absolute or relative to the session file's folder;
//             tf = [[value, r, g, b, a], ...] in data units, sorted by value;
//             window = [lo, hi] in data units (a PET with an SUV factor:
//             SUV) or a preset name (window_preset.h: "lung", "suv-0-10",
//             "auto", ...)
//   image     {width, height}                                  (optional)
//   overview  {reference, view, azimuth, elevation, fov_mm, center_mm,
//              step, lut, window, perspective, mip}           (optional)
//             mip "sampled"|"refined"|"exact" (scene.h MipMode; default refined); the older
//             "exact_mip": true reads as "exact"
//   closeups  [{kind "2d"|"3d", volumes [names], style, center_mm, size_mm,
//              3D: rotation [w,x,y,z], iso_value, radius_px;
//              2D: alignment, normal, thickness_mm, slab "mip"|"mean", size_px;
//              importance, center_px, squeeze (the layout's shrink, (0, 1]), pinned, annotation,
//              display {VOLUME: {window, lut, tf, iso}}}]      (optional)
//             display: this closeup's own way of showing the named volumes
//             (one of its own), over the volume's style; iso (3D, first
//             volume) is another way to write its iso_value
//   layout    {c_c, c_d, c_a, min_size, max_size}              (optional)
//
// Format v2 (`"closeup_session": 2`, follow-up reading, docs/design.md "Time
// points"): as v1, but the volumes are listed per study instead of at the top:
//   timepoints [{name, transform?, volumes [as v1]}]
//             in reading order (baseline, follow-up); the first is the
//             reference world; a later one's transform (ITK .tfm or 4x4,
//             host/io/transform_io.h) registers all its volumes to it.
//             Volume names are unique across time points.
//   closeups[].lesion   the lesion ("L1") a closeup shows; a baseline closeup
//             and its follow-up twin share it
//   response  {units, patient, hottest_change_pct, lesions [{lesion, status
//             "matched"|"new"|"gone", category, baseline {present, suvmax,
//             suvpeak, mtv_ml, tlg}, follow_up {...}, suvmax_change_pct,
//             suvpeak_change_pct, mtv_change_pct, tlg_change_pct}]}
//             (optional) the figures `closeup compare` measured
//             (host/analysis/response.h); a change is null where the
//             baseline figure is 0
// A scene without time points is written as v1.
// Missing optional keys take the defaults in scene.h; volumes without
// window/lut/fused_lut/tf get default_style(modality)'s. A 2D closeup's
// `slab` folds into its style (slice + slab mip = style mip).
//
// Errors (closeup::Error) are one line: "<file>: <key path> <why>", e.g.
// "session.json: closeups[2].size_mm must be > 0"; JSON syntax errors give
// "<file>:<line>:<column>: ...". Unknown keys are warned about (closeup::warn)
// with their key path and otherwise ignored, so newer files still open.
#pragma once

#include <string>

#include "host/scene/scene.h"

namespace closeup {

// The newest format, written when the scene holds time points; a scene of
// one study is written as version 1, which every reader opens.
constexpr int kSessionVersion = 2;

// Reads and parses a session file; relative volume paths resolve against
// the file's folder, and every volume path must exist (file or folder).
Scene load_session(const std::string& path);

// Parses session text. `base_dir` is the folder relative volume paths
// resolve against (empty = current directory); `source_name` prefixes every
// message. With check_files, each resolved volume path must exist.
Scene parse_session(const std::string& json_text, const std::string& base_dir,
                    const std::string& source_name, bool check_files = true);

// Pretty JSON with a fixed key order (the order of the format above).
// Volume paths are written relative to `base_dir` when the volume lies below
// it, else absolute; an empty base_dir writes absolute paths.
std::string session_to_json(const Scene& scene, const std::string& base_dir);

// Writes session_to_json(scene, folder of path) to a temporary file next to
// `path`, then renames it over `path`. Throws Error when it cannot.
void save_session(const Scene& scene, const std::string& path);

}  // namespace closeup
