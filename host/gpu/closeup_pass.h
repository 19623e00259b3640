// Runs kernels/closeups.cl: the closeup-ID buffer, then every closeup in
// one dispatch over a list of tiles: all those the closeups cover (run), or
// only the tiles an edit touched (run_tiles), whose pixels are re-cast while
// every other pixel keeps its values in the persistent output buffers.
#pragma once

#include <vector>

#include <glm/glm.hpp>

#include "host/gpu/cl_runtime.h"
#include "host/gpu/device_volumes.h"
#include "host/gpu/overview_pass.h"
#include "host/gpu/sample_counters.h"
#include "host/scene/display.h"
#include "host/scene/scene.h"
#include "kernels/shared/params.h"

namespace closeup {

constexpr int kTile = CU_TILE;       // tile edge (px) = work-group edge
constexpr float kOpacityCutoff = 0.99f;
// Ghosting (Closeup::ghosting) when the session gives nothing: the
// exponent of (1 - |n . v|), and the falloff distance as a fraction of the
// sphere's diameter (two radii: the whole sphere is ghosted, its rim 6%
// less; a smaller falloff_mm keeps ghosting near the focus).
constexpr double kGhostKappa = 2.0;
constexpr double kGhostFalloffOfDiameter = 1.0;

// The lattice step (in voxels of the closeup's finest volume) at which
// closeup `c` marches at a frame's step `step`. The compositing 3D styles
// (DVR, fusion, PET-modulated CT, ghosting) take the adaptive step
// (kernels/shared/classify.h): their lattice is kAdaptiveLatticeOfStep
// times the step and refines to CU_SUB_STEPS sub-steps where the opacity
// can change fast, so a uniform stretch is marched at twice the step and a
// fast one at half of it (bench/README.md "The adaptive step" measures
// both against the fixed steps). The others march at `step`.
constexpr double kAdaptiveLatticeOfStep = 2.0;
double closeup_step(const Closeup& c, double step);

// The parameter-buffer entry of one closeup (screen domain must be set).
// `device_volumes` are the device indices of its volumes, primary first;
// `step` is its lattice step (closeup_step).
CuCloseup make_cu_closeup(const Closeup& c, const std::vector<int>& device_volumes, const DeviceVolumes& vols,
                          const std::vector<ShownVolume>& shown, double step);

// How a volume is shown, as the kernels read it; its transfer function's
// table starts at `tf_offset` in the TF pool.
CuStyle cu_style(const ShownVolume& s, int tf_offset);
// How the composite colours closeup `c`'s image (shared/value_colour.h):
// its values through its windows and LUTs (`shown`: indexed by its style
// slots), or its colours as cast.
CuValueColour value_colour(const CuCloseup& c, const std::vector<ShownVolume>& shown);

// The march that casts a closeup (a CuMarch bit, kernels/shared/enums.h),
// as kernels/closeups.cl chooses it: by kind, style and volume count.
int closeup_march(bool is3d, int style, int volume_count);
// The marches a scene's closeups need: a closeup pass built with them
// (CloseupPass's `marches`) casts the scene's first frame.
int closeup_marches(const std::vector<Closeup>& closeups);

// kTile x kTile tiles touched by the closeups' screen domains (bounding boxes).
std::vector<cl_int2> covered_tiles(const std::vector<CuCloseup>& cus, int width, int height);

// Marks the tiles one closeup's screen domain touches (its bounding box, as
// covered_tiles) in a (tiles across) x (tiles down) grid.
void mark_tiles(const CuCloseup& c, int width, int height, std::vector<uint8_t>& mark);
// The marked tiles of such a grid, row by row.
std::vector<cl_int2> marked_tiles(const std::vector<uint8_t>& mark, int width, int height);

class CloseupPass {
 public:
  // packet: rays per work-item (shared/packet.h: 16, 8 or 4 on CPUs, 1 on
  // GPUs); 0 takes the context's choice (ClContext::packet()).
  // count_samples: the kernels' statistics build, and counts() says what
  // each cast sampled and skipped.
  // marches: the CuMarch bits its program is built with first (compiling
  // fewer is faster); a cast that needs another switches to the program of
  // every march. Picking always uses that one, built at its first use.
  explicit CloseupPass(ClContext& cl, bool brick_skip = true, int packet = 0, bool count_samples = false,
                       int marches = CU_MARCH_ALL);
  int packet() const { return packet_; }
  // What the colours of the last run / run_tiles sampled and skipped (zero
  // unless count_samples).
  const SampleCounts& counts() const { return counts_; }
  // Casts every closeup: the IDs of every pixel, the colours of the tiles
  // the closeups cover (with `colours`: else none, for run_colours to
  // cast), 0 elsewhere (cleared on the device).
  // `shown`: one per device volume (index = device index), then the styles
  // of closeup display overrides that CuCloseup::styles points at.
  void run(const std::vector<CuCloseup>& cus, const DeviceVolumes& vols, const std::vector<ShownVolume>& shown,
           int width, int height, bool colours = true);
  // Re-casts the IDs and colours of the pixels in `tiles` (kTile x kTile
  // tiles, (tx, ty)) from `cus`; every other pixel keeps what the last run
  // left. At a new image size it casts everything (run).
  void run_tiles(const std::vector<CuCloseup>& cus, const DeviceVolumes& vols, const std::vector<ShownVolume>& shown,
                 int width, int height, const std::vector<cl_int2>& tiles);
  // run_tiles in two halves, for a caller that reads the IDs before it
  // chooses which colours to cast: the IDs of the pixels in `tiles` (the
  // image size as the last run's), then the colours of `colour_tiles` from
  // those IDs (none: the colours stay as they are). preview_shift s > 0:
  // a preview, `colour_tiles` are tiles of the grid reduced 2^s times per
  // axis and only every 2^s-th pixel on each axis is cast (its block's
  // top-left), the same kernel at fewer rays.
  void run_ids(const std::vector<CuCloseup>& cus, const DeviceVolumes& vols, const std::vector<ShownVolume>& shown,
               const std::vector<cl_int2>& tiles);
  void run_colours(const DeviceVolumes& vols, const std::vector<cl_int2>& colour_tiles, int preview_shift = 0);
  // Casts closeup images whole, each into its own rectangle of `atlas`
  // (closeup_atlas.h), whatever lies over it: `tiles` lists (closeup, tile
  // x, tile y, 0) of kTile x kTile tiles of their bounding boxes,
  // `targets` per closeup (every closeup of the last upload) its
  // rectangle: first float4, the box's top-left image pixel, width |
  // height << 16. Full quality; after run or run_ids of the same closeups.
  void run_images(const DeviceVolumes& vols, const std::vector<cl_int4>& tiles, const std::vector<cl_int4>& targets,
                  const ClMem& atlas);
  // What pixel (px, py) of the last run shows, in world mm (w: the ray
  // parameter), for picking inside a closeup: kernels/closeups.cl
  // closeup_position says which sample that is per style. NaN where the
  // pixel shows no closeup or nothing of it.
  glm::vec4 position_at(const DeviceVolumes& vols, int px, int py);
  std::vector<int> read_ids();
  std::vector<glm::vec4> read_rgba();   // opaque where an ID is set; 0 elsewhere
  int width() const { return width_; }  // of the last run's image
  const ClMem& ids() const { return ids_; }
  const ClMem& rgba() const { return rgba_; }
  size_t tile_count() const { return tiles_; }  // tiles whose colours the last run cast

 private:
  // Uploads the frame, the parameters, the styles and the TF pool.
  void upload(const std::vector<CuCloseup>& cus, const std::vector<ShownVolume>& shown, const DeviceVolumes& vols,
              size_t tile_count);
  // IDs of `id_tiles` tiles of `id_tile_list`, then the colours of
  // `colour_tiles` (image tiles, into rgba_).
  void cast(const DeviceVolumes& vols, size_t id_tiles, const ClMem& id_tile_list,
            const std::vector<cl_int2>& colour_tiles);
  // The closeups kernel over `tiles` (kernels/closeups.cl: image tiles
  // (-1, x, y) or closeup tiles (id, x, y)) into rgba_ or `atlas`.
  void colours(const DeviceVolumes& vols, const std::vector<cl_int4>& tiles, const ClMem& atlas);
  void resize(int width, int height);
  // The kernels of the program that holds at least `marches` (the one of
  // every march unless those built cover them already).
  void use_marches(int marches);

  ClContext& cl_;
  std::string options_;  // of the program of every march
  int marches_ = 0;      // those the kernels hold
  ClKernel ids_kernel_, closeups_kernel_, position_kernel_;
  CuFrame frame_host_{};  // as last uploaded
  ClMem frame_, ids_, rgba_, all_tiles_, position_;
  ClGrowBuffer params_, styles_, tf_, tf_prefix_, tiles_buf_, id_tiles_buf_, colour_tiles_buf_, targets_buf_;
  int width_ = 0, height_ = 0;
  size_t tiles_ = 0;
  int packet_ = 1;
  std::unique_ptr<SampleCounters> counters_;  // with count_samples
  SampleCounts counts_;
};

}  // namespace closeup
