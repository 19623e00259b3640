#include "host/gpu/sample_counters.h"

#include <array>
#include <cstring>

#include "kernels/shared/stats.h"

namespace closeup {

SampleCounts& SampleCounts::operator+=(const SampleCounts& o) {
  rays += o.rays;
  total += o.total;
  taken += o.taken;
  brick += o.brick;
  pixels_2d += o.pixels_2d;
  total_2d += o.total_2d;
  taken_2d += o.taken_2d;
  lookups += o.lookups;
  return *this;
}

SampleCounters::SampleCounters(ClContext& cl)
    : mem_(cl.buffer(CL_MEM_READ_WRITE, CU_STAT_COUNT * sizeof(cl_ulong))), halves_(!cl.info().int64_atomics) {}

void SampleCounters::zero(ClContext& cl) {
  const cl_ulong zero = 0;
  CLOSEUP_CL(clEnqueueFillBuffer(cl.queue(), mem_.get(), &zero, sizeof zero, 0, CU_STAT_COUNT * sizeof(cl_ulong), 0,
                                 nullptr, nullptr));
}

SampleCounts SampleCounters::read(ClContext& cl) const {
  std::array<cl_ulong, CU_STAT_COUNT> v{};
  cl.read_uncounted(mem_, sizeof v, v.data());
  if (halves_) {
    // (low, high) 32-bit pairs, in the same bytes.
    std::array<cl_uint, 2 * CU_STAT_COUNT> h{};
    static_assert(sizeof h == sizeof v, "two halves per counter");
    std::memcpy(h.data(), v.data(), sizeof h);
    for (int i = 0; i < CU_STAT_COUNT; ++i) v[size_t(i)] = cl_ulong(h[size_t(2 * i)]) | (cl_ulong(h[size_t(2 * i + 1)]) << 32);
  }
  SampleCounts c;
  c.rays = v[CU_STAT_RAYS];
  c.total = v[CU_STAT_TOTAL];
  c.taken = v[CU_STAT_TAKEN];
  c.brick = v[CU_STAT_BRICK];
  c.pixels_2d = v[CU_STAT_PIXELS_2D];
  c.total_2d = v[CU_STAT_TOTAL_2D];
  c.taken_2d = v[CU_STAT_TAKEN_2D];
  c.lookups = v[CU_STAT_LOOKUPS];
  return c;
}

}  // namespace closeup
