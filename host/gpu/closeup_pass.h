// Runs kernels/closeups.cl: the closeup-ID buffer, then every closeup in
// one dispatch over the tiles the closeups cover.
#pragma once

#include <vector>

#include <glm/glm.hpp>

#include "host/gpu/cl_runtime.h"
#include "host/gpu/device_volumes.h"
#include "host/gpu/overview_pass.h"
#include "host/scene/scene.h"
#include "host/scene/transfer_function.h"
#include "kernels/shared/params.h"

namespace closeup {

// How one device volume is shown in closeups.
struct ShownVolume {
  Modality modality = Modality::Other;
  glm::dvec2 window{0, 1};
  Lut lut = Lut::Gray, fused_lut = Lut::Gray;
  TfTable tf;
};

constexpr int kTile = CU_TILE;       // tile edge (px) = work-group edge
constexpr float kOpacityCutoff = 0.99f;
constexpr float kGhostContext = 0.3f;  // ghosting: opacity scale of the context

// The parameter-buffer entry of one closeup (screen domain must be set).
// `device_volumes` are the device indices of its volumes, primary first.
CuCloseup make_cu_closeup(const Closeup& c, const std::vector<int>& device_volumes, const DeviceVolumes& vols,
                          const std::vector<ShownVolume>& shown, double step);

// kTile x kTile tiles touched by the closeups' screen domains (bounding boxes).
std::vector<cl_int2> covered_tiles(const std::vector<CuCloseup>& cus, int width, int height);

class CloseupPass {
 public:
  // packet: rays per work-item (shared/packet.h: 16, 8 or 4 on CPUs, 1 on
  // GPUs); 0 takes the context's choice (ClContext::packet()).
  explicit CloseupPass(ClContext& cl, bool brick_skip = true, int packet = 0);
  int packet() const { return packet_; }
  // `shown`: one per device volume (index = device index), then the styles
  // of closeup display overrides that CuCloseup::styles points at.
  void run(const std::vector<CuCloseup>& cus, const DeviceVolumes& vols, const std::vector<ShownVolume>& shown,
           int width, int height);
  std::vector<int> read_ids();
  std::vector<glm::vec4> read_rgba();   // opaque where an ID is set; untouched (0) elsewhere
  const ClMem& ids() const { return ids_; }
  const ClMem& rgba() const { return rgba_; }
  size_t tile_count() const { return tiles_; }

 private:
  ClContext& cl_;
  ClKernel ids_kernel_, closeups_kernel_;
  ClMem frame_, params_, ids_, rgba_, tiles_buf_, styles_, tf_, tf_prefix_;
  int width_ = 0, height_ = 0;
  size_t tiles_ = 0;
  int packet_ = 1;
};

}  // namespace closeup
