// Runs kernels/composite.cl (docs/design.md "One frame", step 3): the
// layers the other passes left on the device (the overview's values and
// colours, the closeups' IDs, images and previews, the decorations and the
// text) into the frame's RGBA8 image, re-run only where the passes changed
// it: every other pixel of the image, and of its read-back copy, keeps what
// the last composite wrote.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "host/gpu/cl_runtime.h"
#include "kernels/shared/packet.h"
#include "kernels/shared/params.h"

namespace closeup {

// Where the composite must be re-run, grown by each pass that ran since the
// last composite: a few disjoint rectangles of pixels [x0, x1) x [y0, y1)
// (a moved closeup, its fan and its label are apart from the others; one
// bounding box of them all would cover most of the image).
struct CompositeRegion {
  struct Rect {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  };
  std::vector<Rect> rects;
  void add(int x0, int y0, int x1, int y1);
  void add_all(int width, int height) { add(0, 0, width, height); }
  bool empty() const { return rects.empty(); }
};

// The device buffers the composite reads, as the passes left them.
struct CompositeLayers {
  const ClMem* decorations;      // CuDecoration per closeup
  const ClMem* overview_rgba;    // the overview cast's colours (alpha: the ray met the volume)
  const ClMem* overview_values;  // its max values, coloured here with the window and LUT
  const ClMem* ids;              // closeup on top per pixel
  const ClMem* closeups;         // closeup colours cast in image space (previews, unplaced images)
  const ClMem* text;             // text coverage, 2 bytes per pixel
  const ClMem* placement;        // per closeup: where its image lies in the atlas
  const ClMem* atlas;            // the closeup images (closeup_atlas.h)
  const ClMem* value_colours;    // per closeup: how its image is coloured (CuValueColour)
};

class CompositePass {
 public:
  explicit CompositePass(ClContext& cl);
  // The key of the composite's inputs: its parameters and the generation
  // of each layer it reads (how often the pass that makes it has run).
  static std::string key(const CuComposite& comp, const std::vector<int>& layer_generations);
  // Whether `key` differs from the last run's (or nothing has run).
  bool stale(const std::string& key) const { return key != key_; }
  // Per composite tile (CU_TILE^2 pixels, row by row), the decorations it can
  // touch: tile t's are list[first[t] .. first[t + 1]).
  void set_decoration_tiles(const std::vector<int>& first, const std::vector<int>& list);
  // Composites the rectangles of `dirty` (the whole image where the output
  // is new) and empties it; returns the pixels composited.
  size_t run(const std::string& key, const CuComposite& comp, const CompositeLayers& layers, CompositeRegion& dirty);
  // The image, read back (empty with a shared output).
  const std::vector<uint8_t>& rgba() const { return rgba_; }
  // Writes `image` (an OpenCL image made from the viewer's GL texture,
  // cl_khr_gl_sharing, of the frame's size), acquired and released around
  // each dispatch, and reads nothing back.
  void share_output(ClMem image, int width, int height);
  // Dispatches the last run's arguments once at a tile offset: PoCL
  // compiles a dispatch at an offset apart from one at offset zero, and the
  // first frame's composite runs at zero.
  void warm_up_offset();
  // The next run composites the whole image.
  void forget() { key_.clear(); }

 private:
  // The dirty rectangles in CU_TILE-pixel steps (the work-group), clipped to the image.
  std::vector<CompositeRegion::Rect> groups(const CompositeRegion& dirty, int width, int height) const;

  ClContext& cl_;
  ClKernel kernel_;
  ClMem comp_, out_;  // out_: the RGBA8 image
  ClGrowBuffer tile_first_, tile_decos_;
  std::string key_;
  std::vector<uint8_t> rgba_;
  int width_ = 0, height_ = 0;
  bool shared_ = false;  // out_ is the viewer's GL texture
};

}  // namespace closeup
