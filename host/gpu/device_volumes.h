// The scene's volumes on the device: one voxel pool (ushort), one brick pool
// (ushort2 min/max) and one CuVolume array, so a pass takes the same four
// arguments however many volumes it samples.
#pragma once

#include <string>
#include <vector>

#include "host/gpu/cl_runtime.h"
#include "host/core/volume.h"
#include "kernels/shared/params.h"

namespace closeup {

// `origin_mm`: the world point the kernels' coordinates are relative to
// (DeviceVolumes::origin_mm), so world_to_index maps (world - origin).
CuVolume to_cu_volume(const Volume& v, cl_uint voxel_offset, cl_uint brick_offset,
                      glm::dvec3 origin_mm = glm::dvec3(0.0));

// Whether the MIP cell walk should look up the bricks of a volume with brick
// grid b (CuVolume::walk_skips_bricks). A look-up costs the whole packet
// where any of its rays enters a brick, and pays only where a brick's max
// lies below what the ray has met. The walk skips where the grid shows
// bricks that are certain to be skippable (a max at or below another
// brick's min: a ray that has crossed that brick skips them), or where rays
// cross enough bricks (kWalkSkipBricksPerRay, the cube root of the count)
// for their running max to leave bricks behind; not on a small grid of
// bricks that all overlap in value (small noisy volumes: the max of each
// brick's noise stays above what the smooth interpolant reaches).
constexpr double kWalkSkipBricksPerRay = 4.0;
bool walk_skips_bricks(const BrickGrid& b);

class DeviceVolumes {
 public:
  // Uploads `volumes` (in this order: index i in kernels = volumes[i]).
  // Refuses, before allocating, a set that exceeds the device's max
  // allocation or global memory, saying what it needs and what there is.
  // Test and diagnostic knob: the environment variable
  // CLOSEUP_DEVICE_MEMORY_BYTES (a whole number of bytes) lowers both
  // limits to at most that, so that a small volume shows how a large one is
  // refused; the error then names the cap.
  // coarse: also the coarse level of the brick grid (shared/bricks.h: the
  // min/max of 4^3 bricks, after all volumes' bricks in the brick pool),
  // with which MIP rays cross empty space in one step; false: bricks only
  // (benchmarks measure what it saves).
  DeviceVolumes(ClContext& cl, const std::vector<const Volume*>& volumes, bool coarse = true);
  const ClMem& params() const { return params_; }
  const ClMem& voxels() const { return voxels_; }
  const ClMem& bricks() const { return bricks_; }
  const std::vector<CuVolume>& cu() const { return cu_; }
  size_t bytes() const { return bytes_; }
  // Volume i's largest stored value (the max of its bricks): no trilinear
  // sample exceeds it.
  float stored_max(size_t i) const { return stored_max_.at(i); }
  // The kernels work in world mm relative to this point (the centre of the
  // first volume's box), never in absolute world floats: a volume 10^5 mm
  // from the world origin keeps float's full precision near its data
  // (docs/design.md "World space"). Hosts subtract it from every world point
  // they pass to a kernel and add it to every world point read back.
  glm::dvec3 origin_mm() const { return origin_mm_; }

 private:
  std::vector<CuVolume> cu_;
  std::vector<float> stored_max_;
  ClMem params_, voxels_, bricks_;
  size_t bytes_ = 0;
  glm::dvec3 origin_mm_{0.0};
};

}  // namespace closeup
