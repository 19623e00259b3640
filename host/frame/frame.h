// One frame of a scene (DESIGN.md "One frame"): overview, layout of the
// closeups' screen domains, the closeup pass, the composite. Keeps device
// state between frames and re-runs only what changed (dirty tracking): an
// unchanged overview is not re-cast, unchanged closeups are not re-cast, an
// unchanged frame dispatches nothing.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "host/scene/camera.h"
#include "host/gpu/cl_runtime.h"
#include "host/gpu/closeup_pass.h"
#include "host/gpu/device_volumes.h"
#include "host/gpu/overview_pass.h"
#include "host/scene/scene.h"
#include "layout/layout.h"
#include "layout/quality.h"

namespace closeup {

// The scene's volumes that some view uses, loaded (nullptr for the others:
// a modality no view uses is neither loaded nor uploaded).
struct SceneVolumes {
  std::vector<std::unique_ptr<Volume>> by_index;  // parallel to Scene::volumes
  const Volume* get(const Scene& s, const std::string& name) const;
};
SceneVolumes load_scene_volumes(const Scene& scene);
// Indices of the scene volumes the overview or a closeup uses.
std::vector<size_t> used_volumes(const Scene& scene);

struct FrameTimings {
  double overview_ms = 0, layout_ms = 0, closeups_ms = 0, composite_ms = 0;
  bool overview_cast = false, closeups_cast = false;  // what this frame actually dispatched
};

struct Frame {
  OverviewCamera camera;
  std::vector<Closeup> closeups;   // with their screen domains after the layout
  std::vector<int> ids;            // per pixel, -1 where no closeup
  std::vector<uint8_t> rgba;       // the composite, W x H x 4
  layout::Quality quality;         // of the layout
  FrameTimings timings;
};

struct FrameOptions {
  bool run_layout = true;          // false: closeups without a screen domain sit at their anchors
  bool read_overview = false;      // fill overview() (raw outputs)
};

class FrameRenderer {
 public:
  // Builds every kernel and runs each once on a tiny frame (PoCL compiles a
  // kernel per local size at its first enqueue), so the first real frame is
  // not a compile.
  explicit FrameRenderer(ClContext& cl);
  Frame render(const Scene& scene, const SceneVolumes& vols, const FrameOptions& opt = {});
  const OverviewImage& overview() const { return overview_image_; }
  // Forgets what was cast: the next frame re-runs every pass (benchmarks).
  void invalidate() {
    overview_key_.clear();
    closeups_key_.clear();
  }
  // The closeup pass's float colours of the last frame (raw output).
  std::vector<glm::vec4> closeup_rgba() { return closeups_.read_rgba(); }

 private:
  void warm_up();

  ClContext& cl_;
  OverviewPass overview_;
  CloseupPass closeups_;
  ClKernel composite_;
  std::unique_ptr<DeviceVolumes> device_;
  std::vector<const Volume*> device_set_;
  std::vector<ShownVolume> shown_;
  OverviewImage overview_image_;
  std::string overview_key_, closeups_key_;
  std::vector<uint8_t> foreground_;  // overview foreground mask (layout hull, quality)
  ClMem comp_, decos_, text_, out_;
  int width_ = 0, height_ = 0;
};

// How scene volume `style` is shown, with data-derived defaults.
ShownVolume shown_volume(const VolumeStyle& style, const Volume& v);

// The text overlay of a closeup: its modalities and magnification
// ("CT+PT  3.2x", with SUVmax of the volume domain when a PET with a known
// SUV factor is shown), then its annotation when it has one.
std::string closeup_label(const Closeup& c, const Scene& scene, const SceneVolumes& vols, double magnification);

}  // namespace closeup
