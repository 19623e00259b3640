#include "host/gpu/overview_pass.h"

#include <cmath>
#include <limits>

#include "host/core/error.h"
#include "kernels/shared/stats.h"

namespace closeup {

std::string march_options(int packet, bool brick_skip) {
  if (!CU_PACKET_VALID(packet)) throw Error("packet width " + std::to_string(packet) + " must be 1, 4, 8 or 16");
  // Paired voxel loads go with packets: both are the CPU path.
  return "-DPACKET=" + std::to_string(packet) + " -DBRICK_SKIP=" + (brick_skip ? "1" : "0") +
         " -DVOXEL_PAIRS=" + (packet > 1 ? "1" : "0");
}

OverviewPass::OverviewPass(ClContext& cl, int packet, bool brick_skip, bool count_samples)
    : cl_(cl), packet_(packet == 0 ? cl.packet() : packet) {
  if (count_samples) {
    counters_ = std::make_unique<SampleCounters>(cl);
    stats_option_ = counters_->build_option();
  }
  options_ = march_options(packet_, brick_skip) + stats_option_;
  kernel(MipMode::Refined);  // the default: built up front
  params_ = cl.buffer(CL_MEM_READ_ONLY, sizeof(CuOverview));
}

// Refined and exact share the cell walk's build (kernels/mip_refine.h).
ClKernel& OverviewPass::kernel(MipMode m) {
  ClKernel& k = kernels_[m == MipMode::Sampled ? 0 : 1];
  if (!k.get()) k = cl_.kernel("overview.cl", options_ + " -DMIP_MODE=" + (m == MipMode::Sampled ? "0" : "1"), "overview");
  return k;
}

void OverviewPass::prepare(const OverviewCamera& cam, const DeviceVolumes& vols, const OverviewRequest& req) {
  if (req.volume < 0 || size_t(req.volume) >= vols.cu().size()) throw Error("overview volume index out of range");
  const CuVolume& v = vols.cu()[size_t(req.volume)];
  const DeviceInfo& d = cl_.info();
  if (size_t(cam.width) > d.image2d_max_width || size_t(cam.height) > d.image2d_max_height ||
      double(cam.width) * cam.height * 16 > double(d.max_alloc))
    throw Error("image size " + std::to_string(cam.width) + "x" + std::to_string(cam.height) +
                " exceeds the device's limits (" + std::to_string(d.image2d_max_width) + "x" +
                std::to_string(d.image2d_max_height) + ")");
  if (!(req.step > 0) || !std::isfinite(req.step)) throw Error("step must be > 0");
  CuOverview p{};
  // Kernel coordinates are relative to the volumes' origin (DeviceVolumes::
  // origin_mm). An orthographic camera's image plane also moves along the
  // view direction to the origin's depth by a whole number of steps: every
  // ray keeps its sample lattice t = k * dt (the same points), but t stays
  // small where the data is, so a camera 10^6 mm away loses no precision.
  const double dt_mm = req.step * v.min_spacing_mm;
  origin_ = vols.origin_mm();
  depth_shift_ = cam.perspective ? 0.0 : dt_mm * std::round(glm::dot(origin_ - cam.center, cam.forward) / dt_mm);
  const glm::dvec3 c = cam.center + cam.forward * depth_shift_ - origin_;
  p.center = cu_float4{float(c.x), float(c.y), float(c.z), 0};
  p.right = cu_float4{float(cam.right.x), float(cam.right.y), float(cam.right.z), 0};
  p.up = cu_float4{float(cam.up.x), float(cam.up.y), float(cam.up.z), 0};
  p.forward = cu_float4{float(cam.forward.x), float(cam.forward.y), float(cam.forward.z), 0};
  p.width = cam.width;
  p.height = cam.height;
  p.perspective = cam.perspective ? 1 : 0;
  p.volume = req.volume;
  p.pixel_mm = float(cam.pixel_mm);
  p.step_mm = float(dt_mm);
  p.eye_distance_mm = float(cam.eye_distance_mm);
  p.window_lo = float(req.window.x);
  p.window_hi = float(req.window.y);
  p.lut = int(req.lut);
  p.skip_floor = -std::numeric_limits<float>::infinity();
  if (!req.raw) p.skip_floor = float((req.window.x - v.value_offset) / v.value_scale);
  p.done_at = req.stop_at_max ? vols.stored_max(size_t(req.volume)) : std::numeric_limits<float>::infinity();
  // Stored values run from 0 (the volume's min) to stored_max.
  p.refine_tolerance = req.mip == MipMode::Refined ? float(kRefineTolerance * vols.stored_max(size_t(req.volume))) : 0.0f;
  cl_.write(params_, sizeof(p), &p);

  const size_t n = size_t(cam.width) * cam.height;
  if (n > capacity_) {
    value_ = cl_.buffer(CL_MEM_READ_WRITE, n * sizeof(float));
    position_ = cl_.buffer(CL_MEM_READ_WRITE, n * 4 * sizeof(float));
    rgba_ = cl_.buffer(CL_MEM_READ_WRITE, n * 4);
    capacity_ = n;
  }
  width_ = cam.width;
  height_ = cam.height;
  cl_kernel k = kernel(req.mip).get();
  set_args(k, params_, vols.params(), vols.voxels(), vols.bricks(), value_, position_, rgba_);
  set_counter_arg(k);
}

// The counting build's kernels take the counters as their last argument.
void OverviewPass::set_counter_arg(cl_kernel k) {
  if (counters_) set_arg(k, CU_OVERVIEW_COUNTS_ARG, counters_->mem());
}

void OverviewPass::run(const OverviewCamera& cam, const DeviceVolumes& vols, const OverviewRequest& req) {
  prepare(cam, vols, req);
  if (counters_) counters_->zero(cl_);
  // CU_TILE x CU_TILE-pixel work-groups (best on PoCL), of packets of
  // PW x PH rays.
  const size_t pw = CU_PACKET_WIDTH(packet_), ph = CU_PACKET_HEIGHT(packet_);
  const size_t gx = (size_t(cam.width) + pw - 1) / pw, gy = (size_t(cam.height) + ph - 1) / ph;
  run_2d(cl_, kernel(req.mip).get(), gx, gy, CU_TILE / pw, CU_TILE / ph);
  if (counters_) counts_ = counters_->read(cl_);
}

glm::vec4 OverviewPass::pick(const OverviewCamera& cam, const DeviceVolumes& vols, const OverviewRequest& req, int px,
                             int py, float* value) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  if (value) *value = nan;
  if (px < 0 || py < 0 || px >= cam.width || py >= cam.height) return glm::vec4(nan);
  OverviewRequest exact = req;
  exact.raw = true;
  prepare(cam, vols, exact);
  // The pixel's work-group only, at the local size every run uses (PoCL
  // compiles a kernel per local size): its tile, with exact raw outputs.
  const size_t pw = CU_PACKET_WIDTH(packet_), ph = CU_PACKET_HEIGHT(packet_);
  const size_t local[2] = {CU_TILE / pw, CU_TILE / ph};
  const size_t offset[2] = {size_t(px / CU_TILE) * local[0], size_t(py / CU_TILE) * local[1]};
  cl_.enqueue(kernel(req.mip).get(), 2, offset, local, local);
  const size_t i = size_t(py) * cam.width + px;
  glm::vec4 pos;
  cl_.read(position_, sizeof pos, &pos, i * sizeof pos);
  if (value) cl_.read(value_, sizeof(float), value, i * sizeof(float));
  return to_world(pos);
}

// Back to world mm and to depth from the camera's own image plane.
glm::vec4 OverviewPass::to_world(glm::vec4 q) const {
  return glm::vec4(glm::dvec3(q) + origin_, double(q.w) + depth_shift_);
}

std::vector<float> OverviewPass::read_values() {
  std::vector<float> v(size_t(width_) * height_);
  cl_.read(value_, v.size() * sizeof(float), v.data());
  return v;
}

OverviewImage OverviewPass::read() {
  OverviewImage img;
  img.width = width_;
  img.height = height_;
  const size_t n = size_t(width_) * height_;
  img.value.resize(n);
  img.position.resize(n);
  img.rgba.resize(n * 4);
  cl_.read(value_, n * sizeof(float), img.value.data());
  cl_.read(position_, n * sizeof(glm::vec4), img.position.data());
  for (glm::vec4& q : img.position) q = to_world(q);
  cl_.read(rgba_, n * 4, img.rgba.data());
  return img;
}

}  // namespace closeup
