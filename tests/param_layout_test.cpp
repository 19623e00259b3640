// The parameter structs are written once (kernels/shared/params.h); the
// device compiler must lay them out exactly as the host does.
#include <gtest/gtest.h>

#include <cstddef>
#include <vector>

#include "kernels/shared/params.h"
#include "tests/test_device.h"

namespace closeup {
namespace {

TEST(ParamLayout, KernelReportsTheHostsSizesAndOffsets) {
  ClContext& cl = test_context();
  const std::vector<int> host = {
      int(sizeof(CuVolume)),    int(offsetof(CuVolume, dims)),       int(offsetof(CuVolume, brick_dims)),
      int(offsetof(CuVolume, voxel_offset)), int(offsetof(CuVolume, value_scale)), int(offsetof(CuVolume, min_spacing_mm)),
      int(sizeof(CuOverview)),  int(offsetof(CuOverview, width)),    int(offsetof(CuOverview, perspective)),
      int(offsetof(CuOverview, volume)), int(offsetof(CuOverview, pixel_mm)),
      int(offsetof(CuOverview, lut)), int(offsetof(CuOverview, skip_floor)),
      int(sizeof(CuStyle)),     int(offsetof(CuStyle, tf_offset)),   int(offsetof(CuStyle, modality)),
      int(sizeof(CuCloseup)),   int(offsetof(CuCloseup, volumes)),   int(offsetof(CuCloseup, tf_step_offsets)),
      int(offsetof(CuCloseup, styles)),
      int(offsetof(CuCloseup, screen_x)), int(offsetof(CuCloseup, radius_px)), int(offsetof(CuCloseup, size_mm)),
      int(offsetof(CuCloseup, kind)), int(offsetof(CuCloseup, style)), int(offsetof(CuCloseup, volume_count)),
      int(offsetof(CuCloseup, mm_per_px)), int(offsetof(CuCloseup, ghost_kappa)),
      int(sizeof(CuFrame)),     int(offsetof(CuFrame, background)), int(offsetof(CuFrame, width)),
      int(offsetof(CuFrame, closeup_count)), int(offsetof(CuFrame, tile_count)),
      int(sizeof(CuDecoration)), int(offsetof(CuDecoration, kind)), int(offsetof(CuDecoration, fan_visible)),
      int(offsetof(CuDecoration, shadow_band_px)), int(offsetof(CuDecoration, marker_px)),
      int(sizeof(CuComposite)), int(offsetof(CuComposite, text_rgba)), int(offsetof(CuComposite, width)),
      int(offsetof(CuComposite, decoration_count)),
      -1};
  ClKernel k = cl.kernel("layout_report.cl", "", "layout_report");
  std::vector<ClMem> bufs;
  for (size_t bytes : {sizeof(CuVolume), sizeof(CuOverview), sizeof(CuStyle), sizeof(CuCloseup), sizeof(CuFrame),
                       sizeof(CuDecoration), sizeof(CuComposite)})
    bufs.push_back(cl.buffer(CL_MEM_READ_ONLY, bytes));
  ClMem out = cl.buffer(CL_MEM_WRITE_ONLY, 64 * sizeof(int));
  set_args(k.get(), bufs[0], bufs[1], bufs[2], bufs[3], bufs[4], bufs[5], bufs[6], out);
  const size_t one = 1;
  CLOSEUP_CL(clEnqueueNDRangeKernel(cl.queue(), k.get(), 1, nullptr, &one, &one, 0, nullptr, nullptr));
  std::vector<int> dev(64, 0);
  cl.read(out, dev.size() * sizeof(int), dev.data());
  for (size_t i = 0; i < host.size(); ++i) EXPECT_EQ(dev[i], host[i]) << "entry " << i;
}

}  // namespace
}  // namespace closeup
