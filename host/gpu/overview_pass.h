// Runs kernels/overview.cl: the overview MIP with volume-coordinate output,
// sampled, refined or exact (MipMode, docs/design.md "Accuracy").
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <glm/glm.hpp>

#include "host/scene/camera.h"
#include "host/gpu/cl_runtime.h"
#include "host/gpu/device_volumes.h"
#include "host/gpu/sample_counters.h"
#include "kernels/shared/packet.h"

namespace closeup {

struct OverviewImage {
  int width = 0, height = 0;
  std::vector<float> value;          // data units; NaN where the ray misses
  std::vector<glm::vec4> position;   // world mm of the max, w = depth; NaN on a miss
  std::vector<uint8_t> rgba;         // colour after window and LUT; alpha 0 on a miss
};

struct OverviewRequest {
  int volume = 0;                    // index into DeviceVolumes
  double step = 0.5;                 // units of the volume's smallest spacing
  glm::dvec2 window{0.0, 1.0};       // data units
  Lut lut = Lut::Gray;
  // Raw outputs wanted: value/position/depth must be exact. When false the
  // pass may also skip bricks below the window's low end.
  bool raw = true;
  // The max of the samples, or of the trilinear interpolant (exact, or
  // refined: within kRefineTolerance of it; kernels/mip_refine.h).
  MipMode mip = MipMode::Refined;
  // A ray stops once its max reaches the volume's own max (nothing ahead
  // can raise it: no output changes). false: every ray marches to its end
  // (benchmarks measure what the stop saves).
  bool stop_at_max = true;
};

// The refined MIP's largest error, as a fraction of the volume's range.
constexpr double kRefineTolerance = CU_REFINE_TOLERANCE;

// The build options of a pass that marches packets (overview, closeups).
std::string march_options(int packet, bool brick_skip);

class OverviewPass {
 public:
  // packet: rays per work-item (1, 4, 8 or 16; 0 = the context's choice,
  // ClContext::packet()). brick_skip=false marches every sample (for tests
  // and benchmarks). count_samples: the kernels' statistics build, and
  // counts() says what each run sampled and skipped.
  explicit OverviewPass(ClContext& cl, int packet = 0, bool brick_skip = true, bool count_samples = false);
  int packet() const { return packet_; }
  // What the last run() sampled and skipped (zero unless count_samples).
  const SampleCounts& counts() const { return counts_; }
  // Device buffers hold the outputs of the last run; read() copies them out.
  // They are re-created only for an image larger than any before, so
  // switching to a reduced resolution and back allocates nothing.
  void run(const OverviewCamera& cam, const DeviceVolumes& vols, const OverviewRequest& req);
  OverviewImage read();
  // Only the max values of the last run (the foreground needs no more).
  std::vector<float> read_values();
  // The exact max value and its world position (w: depth) at pixel (px, py)
  // of the last run's camera, whatever `req.raw` was: the work-group of that
  // pixel is re-cast with raw outputs (a 16 x 16-pixel tile; its colours do
  // not change) and the one pixel read back. NaN where the ray misses.
  glm::vec4 pick(const OverviewCamera& cam, const DeviceVolumes& vols, const OverviewRequest& req, int px, int py,
                 float* value);
  const ClMem& value_buffer() const { return value_; }
  const ClMem& position_buffer() const { return position_; }
  const ClMem& rgba_buffer() const { return rgba_; }

 private:
  ClContext& cl_;
  int packet_;
  ClKernel kernels_[2];  // sampled, the cell walk (refined, exact): each built on first use
  std::string options_;  // their build options but the mode
  ClKernel& kernel(MipMode m);
  std::unique_ptr<SampleCounters> counters_;  // with count_samples
  SampleCounts counts_;
  std::string stats_option_;  // the counting build's option ("" without)
  void set_counter_arg(cl_kernel k);
  // Writes the parameters and the kernel's arguments for a run.
  void prepare(const OverviewCamera& cam, const DeviceVolumes& vols, const OverviewRequest& req);

  ClMem params_, value_, position_, rgba_;
  int width_ = 0, height_ = 0;
  size_t capacity_ = 0;  // pixels the buffers hold
  glm::dvec3 origin_{0.0};   // of the last run's DeviceVolumes
  double depth_shift_ = 0;   // image plane moved by this along the view (mm)
  glm::vec4 to_world(glm::vec4 kernel_position) const;
};

}  // namespace closeup
