// One frame of a scene (docs/design.md "One frame") as a sequence of passes, each
// an object holding its own inputs' dirty key and its outputs
// (frame_passes.h), re-run only when that key changed:
//
//   displays     how each volume is shown in each view      (displays.h)
//   overview     the overview MIP and its foreground       (gpu/overview_pass)
//   layout       the closeups' screen domains               (layout_pass.h)
//   closeups     every closeup in one dispatch              (gpu/closeup_pass)
//   decorations  shadows, fans, borders, anchor markers     (decorations.h)
//   text         the labels, placed and rasterised          (labels.h)
//   composite    all of it into the RGBA8 image             (gpu/composite_pass)
//
// So an unchanged overview is not re-cast, an unchanged closeup set is not
// re-run, an annotation edit re-runs only the text and the composite, and an
// unchanged frame dispatches nothing. FrameRenderer::runs() counts each pass.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "host/frame/displays.h"
#include "host/frame/frame_passes.h"
#include "host/frame/frame_stats.h"
#include "host/frame/labels.h"
#include "host/frame/layout_pass.h"
#include "host/frame/scene_volumes.h"
#include "host/frame/text_overlay.h"
#include "host/gpu/cl_runtime.h"
#include "host/gpu/closeup_atlas.h"
#include "host/gpu/closeup_pass.h"
#include "host/gpu/composite_pass.h"
#include "host/gpu/device_volumes.h"
#include "host/gpu/overview_pass.h"
#include "host/scene/camera.h"
#include "host/scene/scene.h"
#include "layout/quality.h"

namespace closeup {

struct Frame {
  OverviewCamera camera;
  std::vector<Closeup> closeups;   // with their screen domains after the layout
  std::vector<int> ids;            // per pixel, -1 where no closeup
  std::vector<uint8_t> rgba;       // the composite, W x H x 4
  layout::Quality quality;         // of the layout
  FrameStats stats;                // what the frame cost and cast (frame_stats.h)
};

struct FrameOptions {
  bool run_layout = true;          // false: closeups without a screen domain sit at their anchors
  // Cast the overview with exact raw outputs (value, position, depth) and
  // read them into overview(); else only its colours are exact (the colour
  // path skips bricks below the window's floor) and only its values are read
  // (the foreground). overview() and overview_at() are exact either way.
  bool read_overview = false;
  // While the overview rotates (a drag): the overview at a reduced
  // resolution (kPreviewShift), colour only, nothing read back, and the
  // closeups kept where they are (no layout, so no re-cast), while fans and
  // shadows follow the anchors, and the text (labels, orientation marks) as
  // it was. The next frame without it refines.
  bool preview = false;
  // A preview that lays the closeups out all the same (from their screen
  // domains, so they glide: the viewer's cine), against the foreground of
  // the last full cast.
  bool preview_layout = false;
  // While an input edits closeups (a drag or scroll): every closeup that
  // must be cast this frame (its content changed) is cast as a preview,
  // every 2^kPreviewShift-th pixel on each axis by the same kernel, the
  // composite interpolating the rest; nothing of it is kept in the atlas.
  // The next frame without it refines those closeups to full quality.
  bool preview_closeups = false;
  // Closeups whose anchor has turned behind the body fade (decorations.h
  // behind_fade): the rotating overview of `closeup cine` and of the
  // viewer's play toggle.
  bool fade_behind = false;

  // Either preview: the labels keep the PET figures they have (a closeup's
  // figures quantify its voxels, too slow for every step of a hand); the
  // next full frame makes them.
  bool keeps_figures() const { return preview || preview_closeups; }
};

// The overview of a preview frame is cast at 1 / 2^kPreviewShift of the
// image's resolution on each axis.
constexpr int kPreviewShift = 1;

// How many times each pass has run since the renderer was made (its warm-up
// frame included): what dirty tracking saves is observable here.
struct PassRuns {
  int displays = 0, overview = 0, layout = 0, closeups = 0, decorations = 0, text = 0, composite = 0;
  size_t closeup_tiles = 0;  // tiles cast by all closeup passes together
};

class FrameRenderer;
std::unique_ptr<FrameRenderer> make_frame_renderer(ClContext& cl, bool count_samples, bool progress,
                                                   int marches = CU_MARCH_ALL);

class FrameRenderer {
 public:
  // Builds every kernel and runs each of the frame's passes once on a tiny
  // frame (PoCL compiles a kernel per local size at its first enqueue), so
  // the first real frame is not a compile; picking compiles at its first
  // use (prepare_picking).
  // count_samples: the passes' statistics build (Frame::stats holds their
  // sample counts; the images are the same). packet: rays per work-item
  // (0: the context's choice).
  // marches: the closeup program's marches to build first (CloseupPass).
  explicit FrameRenderer(ClContext& cl, bool count_samples = false, int packet = 0, int marches = CU_MARCH_ALL);
  Frame render(const Scene& scene, const SceneVolumes& vols, const FrameOptions& opt = {});
  // The same into `f`, reusing its buffers: the viewer's frames, where a
  // fresh 1024^2 ID buffer and image every frame cost more than the
  // passes (page faults of new allocations on each copy).
  void render_into(Frame& f, const Scene& scene, const SceneVolumes& vols, const FrameOptions& opt = {});
  // The raw outputs of the last overview cast (its camera's size: reduced
  // after a preview frame); when that cast was colour only, it is re-cast
  // with exact outputs first.
  const OverviewImage& overview();
  // What the overview shows at window pixel (x, y) of the last frame: the
  // world position of the max sample (w: depth) and, in `value`, the max;
  // exact, computed for that pixel when the raw outputs were not read. NaN
  // where the ray misses.
  glm::vec4 overview_at(int x, int y, float* value = nullptr);
  // What a closeup shows at window pixel (x, y) of the last frame (world mm
  // of its first visible sample, CloseupPass::position_at); NaN where none.
  glm::vec4 closeup_at(int x, int y);
  // Compiles the picking kernel (PoCL compiles at a kernel's first
  // enqueue) without picking: the viewer's first idle moment, so that the
  // first click inside a closeup does not wait for it. Needs a frame.
  void prepare_picking();
  // The composite then writes `image` (an OpenCL image made from the
  // viewer's GL texture, cl_khr_gl_sharing, of the scene's image size),
  // acquired and released around each dispatch; nothing is read back and
  // Frame::rgba stays empty. GL must have finished with the texture.
  void share_output(ClMem image, int width, int height);
  // The overview foreground mask (W x H, 0 / 255) the layout pass keeps the
  // closeups off: the viewer's drag layout uses the same one.
  const std::vector<uint8_t>& foreground() const { return overview_out_.foreground; }
  // Forgets what was run: the next frame re-runs every pass and casts every
  // closeup again (benchmarks).
  void invalidate();
  const PassRuns& runs() const { return runs_; }
  // Host wall time of building the kernels and their warm-up (measured by
  // make_frame_renderer), and of the last bricking and upload of the volumes.
  double kernels_ms() const { return kernels_ms_; }
  double volumes_upload_ms() const { return volumes_upload_ms_; }
  // The closeup pass's float colours of the last frame (raw output): per
  // pixel, what the closeup on top shows (its atlas image, or its preview
  // where it was one), 0 where no closeup is.
  std::vector<glm::vec4> closeup_rgba();

 private:
  friend std::unique_ptr<FrameRenderer> make_frame_renderer(ClContext& cl, bool count_samples, bool progress,
                                                            int marches);

  void warm_up(int marches);
  void upload_volumes(const Scene& scene, const SceneVolumes& vols);
  int device_index(const Scene& scene, const std::string& name) const;
  void displays_pass(const Scene& scene, const SceneVolumes& vols, const Frame& f);
  void overview_pass(const Scene& scene, const FrameOptions& opt, Frame& f);
  // The foreground from the kept full-size overview values and `window`.
  void update_foreground(glm::dvec2 window);
  void layout_pass(const Scene& scene, const SceneVolumes& vols, const FrameOptions& opt, Frame& f);
  void closeups_pass(const Scene& scene, const FrameOptions& opt, Frame& f);
  std::vector<CuCloseup> device_closeups(const Scene& scene, const Frame& f) const;
  std::vector<bool> update_value_colours(const std::vector<CuCloseup>& cus, int width, int height);
  std::vector<cl_int2> changed_tiles(const std::vector<CuCloseup>& cus, const std::vector<std::string>& keys,
                                     const std::vector<bool>& placed, const std::vector<bool>& recoloured,
                                     int width, int height, std::vector<bool>& changed) const;
  void cast_previews(const std::vector<CuCloseup>& cus, const std::vector<cl_int2>& tiles,
                     const std::vector<bool>& placed, const std::vector<bool>& changed, std::vector<bool>& preview,
                     Frame& f);
  void cast_images(const std::vector<CuCloseup>& cus, const std::vector<std::string>& keys,
                   std::vector<bool>& placed, int width, int height);
  void decorations_pass(const Volume& reference, const FrameOptions& opt, const Frame& f);
  void text_pass(const Scene& scene, const SceneVolumes& vols, bool keep_figures, Frame& f);
  // The labels' texts, each made again only where its key changed (its PET
  // figures only where theirs did, and not at all with `keep_figures`, a
  // preview: the next full frame makes them); the time goes to
  // f.stats.labels_ms.
  const std::vector<std::string>& labels_of(const Scene& scene, const SceneVolumes& vols, bool keep_figures,
                                            Frame& f);
  void composite_pass(Frame& f);
  // The device work since `before` (dispatches, transfers) as a PassCost.
  PassCost cost_since(const PassCost& before) const;
  PassCost device_now() const;

  ClContext& cl_;
  bool count_samples_;
  double kernels_ms_ = 0, volumes_upload_ms_ = 0;
  OverviewPass overview_;
  CloseupPass closeups_;
  CompositePass composite_;
  PassRuns runs_;
  // Device volumes: those in use, uploaded once while the set is the same.
  std::unique_ptr<DeviceVolumes> device_;
  DisplayVolumes device_set_;  // the scene index of each device volume, the set's generation
  // Each pass's key and outputs (frame_passes.h), kept for the frames that
  // do not re-run it.
  Displays displays_;
  OverviewOutputs overview_out_;
  LayoutOutputs layout_out_;
  CloseupOutputs closeups_out_;
  CloseupAtlas atlas_;  // closeup images by content, placed by the composite
  DecorationOutputs decorations_out_;
  TextOutputs text_out_;
  // Where the composite must be re-run, grown by each pass that ran since
  // the last composite.
  CompositeRegion dirty_;
};

// A FrameRenderer; when `progress` and stdout is a terminal, one line says
// that the kernels are being built if that lasts more than half a second
// (a cold PoCL cache compiles every kernel from source). `marches`: as
// FrameRenderer's (a scene's, closeup_marches, for its first frame).
std::unique_ptr<FrameRenderer> make_frame_renderer(ClContext& cl, bool count_samples, bool progress, int marches);

}  // namespace closeup
