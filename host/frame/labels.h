// The frame's text pass: what each closeup's label says and where it goes
// (layout/labels.h places the boxes), rasterised by text_overlay.h.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "host/frame/layout_pass.h"
#include "host/frame/scene_volumes.h"
#include "host/frame/text_overlay.h"
#include "host/scene/camera.h"
#include "host/scene/scene.h"
#include "layout/labels.h"

namespace closeup {

// The text overlay of a closeup: its modalities and magnification
// ("CT+PT  3.2x"), then, when it shows a PET whose values read as SUV, the
// figures its `figures` key asks for (default SUVmax) of the lesion it shows
// (host/analysis/quantitation.h: within the 3D volume domain or the 2D slab,
// never a physiological organ; "physiological uptake only (bladder)" when
// that is all it shows), then its annotation when it has one.
std::string closeup_label(const Closeup& c, const Scene& scene, const SceneVolumes& vols, double magnification);
// The same from the label's PET figures, made apart (closeup_figures): they
// sum over the closeup's voxels, and neither the magnification nor the
// annotation changes them.
std::string closeup_label(const Closeup& c, const Scene& scene, double magnification, const std::string& figures);
// The PET figures of closeup_label (empty without a PET read in SUV).
std::string closeup_figures(const Closeup& c, const Scene& scene, const SceneVolumes& vols);

// The labels' font size in a width x height image, px.
int label_font_px(int width, int height);

// The laid-out screen domains with room for the labels (`labels[i]` the text
// of scene closeup i): where label_runs would find no free place touching
// a closeup, that closeup shrinks about its centre (to 85%, 70% or 55%)
// or moves nearby before its label leaves it (layout::place_labels_making_room,
// up to three rounds). Runs between the layout and the closeups, so that the
// closeups are drawn at the sizes their labels left them.
// Pinned closeups keep their size and place.
LaidOut with_room_for_labels(LaidOut laid_out, const std::vector<Closeup>& scene_closeups,
                             const std::vector<std::string>& labels, int width, int height,
                             const std::vector<uint8_t>& foreground, const OverviewCamera& camera);

// The frame's room step with its dirty key: with_room_for_labels again only
// when the laid-out screen domains, the anchors, the pins, the foreground
// or the sizes of the labels' texts changed; `labels` gives the texts (for the closeups
// before the room is made: their magnification), asked every frame, so it
// must keep them between frames.
class LabelRoom {
 public:
  const LaidOut& update(const LaidOut& laid_out, const Scene& scene, const OverviewCamera& camera,
                        const std::vector<uint8_t>& foreground, int foreground_generation,
                        const std::function<const std::vector<std::string>&()>& labels);

 private:
  std::string key_;
  LaidOut roomy_;
};

// A label's forms, as layout::place_labels tries them: the text as it is,
// then, when it is wider than ten font sizes, broken at spaces onto one
// more line, then two more, each as narrow as its line count allows (the
// balanced break: lines already that narrow stay whole) and kept only when
// narrower than the form before.
std::vector<std::string> label_forms(const std::string& text, int font_px);

// The boxes of what the text layer draws over the overview besides labels
// (orientation.h: its scale bar and edge letters, halo included), which
// labels must not cover.
std::vector<layout::LabelObstacles::Mark> label_marks(const OverviewCamera& camera, int width, int height);

// Label i next to closeup i, placed by the rule of layout/labels.h: off the
// overview's foreground (`foreground`, width*height, may be empty), the
// closeups, the other labels, the fans (anchors projected by `camera`) and
// the overview's scale bar and orientation letters; a label that finds no
// place touching its closeup on one line tries two, then three
// (label_forms), and the run holds the text as placed.
std::vector<TextRun> label_runs(const std::vector<std::string>& labels, const std::vector<Closeup>& laid_out,
                                int width, int height, const std::vector<uint8_t>& foreground,
                                const OverviewCamera& camera);

}  // namespace closeup
