// The frame's text pass: what each closeup's label says and where it goes
// (layout/labels.h places the boxes), rasterised by text_overlay.h.
#pragma once

#include <string>
#include <vector>

#include "host/frame/scene_volumes.h"
#include "host/frame/text_overlay.h"
#include "host/scene/camera.h"
#include "host/scene/scene.h"

namespace closeup {

// The text overlay of a closeup: its modalities and magnification
// ("CT+PT  3.2x"), then, when it shows a PET whose values read as SUV, the
// figures its `figures` key asks for (default SUVmax) of the lesion it shows
// (host/analysis/quantitation.h: within the 3D volume domain or the 2D slab,
// never a physiological organ; "physiological uptake only (bladder)" when
// that is all it shows), then its annotation when it has one.
std::string closeup_label(const Closeup& c, const Scene& scene, const SceneVolumes& vols, double magnification);

// The labels' font size in a width x height image, px.
int label_font_px(int width, int height);

// Label i next to closeup i, placed by the rule of layout/labels.h: off the
// overview's foreground (`foreground`, width*height, may be empty), the
// closeups, the other labels and the fans (anchors projected by `camera`).
std::vector<TextRun> label_runs(const std::vector<std::string>& labels, const std::vector<Closeup>& laid_out,
                                int width, int height, const std::vector<uint8_t>& foreground,
                                const OverviewCamera& camera);

}  // namespace closeup
