// The passes of a frame (frame.h) as objects: each holds the key of the
// inputs it last ran with and the outputs it made, which every frame that
// does not re-run it reuses. Each pass's key is defined beside the struct
// it covers. The display stage is in displays.h, the layout's key in
// layout_pass.h, the decorations' in decorations.h, the composite in
// gpu/composite_pass.h.
#pragma once

#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "host/frame/labels.h"
#include "host/frame/layout_pass.h"
#include "host/frame/text_overlay.h"
#include "host/gpu/cl_runtime.h"
#include "host/gpu/overview_pass.h"
#include "host/scene/camera.h"
#include "host/scene/display.h"
#include "host/scene/scene.h"
#include "kernels/shared/params.h"

namespace closeup {

// The overview: its last cast and what the composite colours it with.
struct OverviewOutputs {
  std::string key;                  // overview_key of the last cast
  OverviewCamera camera;            // of the last cast (reduced in a preview)
  OverviewRequest request;
  int shift = 0;                    // kPreviewShift after a preview cast, else 0
  bool raw = false;                 // the last cast had exact raw outputs, all read
  OverviewImage image;              // raw outputs when `raw`, else only `value` (full size)
  // The window and LUT the composite applies to the kept max values: a
  // change of them alone casts nothing.
  glm::dvec2 window{0, 1};
  Lut lut = Lut::Gray;
  bool light_background = false;    // the LUT is inverted grey
  std::vector<uint8_t> foreground;  // mask (W x H, 0 / 255) the layout keeps the closeups off
  std::vector<uint8_t> saliency;    // the values in their window: the layout's cost map
  int foreground_generation = 0;    // changes whenever `foreground` or `saliency` does
  // Whether a cast of `key` asking for `req` is the last cast recoloured:
  // the same key, raw outputs if asked for, and the window's low end not
  // below the cast's floor (values below it were not cast).
  bool serves(const std::string& key, const OverviewRequest& req) const;
};
// The inputs of an overview cast: the camera as cast, the volume, the
// step and the MIP mode; not the window or the LUT (the composite's).
std::string overview_key(const OverviewCamera& cam, const OverviewRequest& req);

// The layout: the closeups' screen domains (key: layout_key).
struct LayoutOutputs {
  std::string key;
  LaidOut laid_out;
  LabelRoom label_room;  // ... with room for their labels
  LaidOut shown;         // the last frame's screen domains, with that room (a preview keeps them)
};

// The closeups: the ID buffer, each closeup's image (in the atlas, or in
// image space) and where the composite finds it.
struct CloseupOutputs {
  std::string key;                        // the image size they were cast at
  std::vector<std::string> content_keys;  // per closeup: closeup_content_key ("|preview" after a preview)
  std::vector<CuCloseup> cast;            // per closeup: its entry (where it was)
  std::vector<bool> placed;               // per closeup: the frame showed its atlas image
  std::vector<cl_int4> placement;         // per closeup: where its image is, as uploaded
  ClGrowBuffer placement_buffer;
  std::vector<int> ids;                   // the closeup-ID buffer, read back
  // Per closeup: how the composite colours its image (value_colour), as
  // uploaded; a change of them alone re-colours (value_colour_generation).
  std::vector<CuValueColour> value_colours;
  ClGrowBuffer value_colour_buffer;
  int value_colour_generation = 0;
};
// Whether a closeup's cast reads the window and LUTs of its volume in slot
// `slot` (`shown`: indexed by its style slots): PET-modulated CT's for its
// PET (every volume's where none is a PET) and iso-surfaces'. The styles
// that classify samples by their transfer functions alone (DVR, fusion,
// ghosting) do not, nor those whose images keep values that the composite
// colours (2D, 3D MIP: value_colour).
bool reads_window(const CuCloseup& c, const std::vector<ShownVolume>& shown, int slot);
// A closeup's content: its parameter-buffer entry without its screen
// position, how each of its volumes is shown (`shown`: indexed by its
// style slots; the window and LUTs only where reads_window) and which data
// (the device set's generation). A change of colour that the style does not
// read keeps its image.
std::string closeup_content_key(const CuCloseup& c, const std::vector<ShownVolume>& shown, int volumes_generation);

// The decorations, as uploaded (key: decorations_key), and the tiles of the
// composite they touch, made for the run `tiles_for` (runs, width, height).
struct DecorationOutputs {
  std::string key;
  std::vector<CuDecoration> decorations;
  ClGrowBuffer buffer;
  glm::ivec3 tiles_for{-1, 0, 0};
};

// The text: labels, orientation marks, triads and scale bars as one
// coverage layer on the device.
struct TextOutputs {
  std::string key;                         // text_key
  TextLayer layer;                         // as uploaded (where it changed)
  ClMem buffer;
  int width = 0, height = 0;               // of `buffer`
  // Per closeup: its label, its PET figures (closeup_figures: they sum
  // over the closeup's voxels, too slow to redo every frame) and their keys.
  std::vector<std::string> label_keys, labels, figure_keys, figures;
};
// What closeup_label reads but its figures' text: the closeup's volume
// domain (a 3D closeup's sphere, however it turns) or slab, its volumes
// (their modalities, and which data: the generation), which figures, its
// lesion, annotation and magnification.
std::string label_key(const Closeup& c, const Scene& scene, double magnification, int volumes_generation);
// What closeup_figures reads: label_key's inputs but the magnification and
// the annotation.
std::string figures_key(const Closeup& c, const Scene& scene, int volumes_generation);
// The text's inputs: the labels, the screen domains and anchors, the views'
// axes and scales, the image size and the foreground the labels keep off.
std::string text_key(const std::vector<std::string>& labels, const std::vector<Closeup>& closeups,
                     const OverviewCamera& camera, int width, int height, int foreground_generation);

}  // namespace closeup
