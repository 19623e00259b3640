// The parameter structs are written once (kernels/shared/params.h), each
// with its field list; the device compiler must lay out every listed field
// exactly as the host does.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <string>
#include <vector>

#include "kernels/shared/params.h"
#include "tests/test_device.h"

namespace closeup {
namespace {

struct Entry {
  std::string what;
  int value;
};

// The host's layout in the order kernels/layout_report.cl reports it.
std::vector<Entry> host_layout() {
  std::vector<Entry> e;
#define CU_HOST_FIELD(S, f)                                                    \
  e.push_back({#S "." #f " offset", int(offsetof(S, f))}); \
  e.push_back({#S "." #f " size", int(sizeof(S::f))});
#define CU_HOST_STRUCT(S, FIELDS)                 \
  e.push_back({"sizeof " #S, int(sizeof(S))}); \
  FIELDS(CU_HOST_FIELD)
  CU_PARAM_STRUCTS(CU_HOST_STRUCT)
#undef CU_HOST_STRUCT
#undef CU_HOST_FIELD
  e.push_back({"end marker", -1});
  return e;
}

TEST(ParamLayout, KernelReportsTheHostsOffsetsAndSizesOfEveryField) {
  ClContext& cl = test_context();
  const std::vector<Entry> host = host_layout();
  const size_t largest = std::max({sizeof(CuVolume), sizeof(CuOverview), sizeof(CuStyle), sizeof(CuCloseup),
                                   sizeof(CuFrame), sizeof(CuDecoration), sizeof(CuComposite)});
  ClKernel k = cl.kernel("layout_report.cl", "", "layout_report");
  ClMem base = cl.buffer(CL_MEM_READ_ONLY, largest);
  ClMem out = cl.buffer(CL_MEM_WRITE_ONLY, host.size() * sizeof(int));
  set_args(k.get(), base, out);
  const size_t one = 1;
  CLOSEUP_CL(clEnqueueNDRangeKernel(cl.queue(), k.get(), 1, nullptr, &one, &one, 0, nullptr, nullptr));
  std::vector<int> dev(host.size(), 0);
  cl.read(out, dev.size() * sizeof(int), dev.data());
  for (size_t i = 0; i < host.size(); ++i) EXPECT_EQ(dev[i], host[i].value) << host[i].what;
}

}  // namespace
}  // namespace closeup
