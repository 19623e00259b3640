// The sample counters of a marching pass (kernels/shared/stats.h): what its
// last dispatch sampled and skipped, read from a small device buffer that
// the statistics build of its kernels (-DCU_STATS=1) adds to.
#pragma once

#include <cstdint>
#include <string>

#include "host/gpu/cl_runtime.h"

namespace closeup {

// Per pass, over its rays (one per pixel it cast). See kernels/shared/stats.h
// for what each count means; the exact MIP counts trilinear cells.
struct SampleCounts {
  uint64_t rays = 0;    // rays with at least one sample
  uint64_t total = 0;   // samples a march without any skip would take
  uint64_t taken = 0;   // samples evaluated
  uint64_t brick = 0;   // samples in bricks crossed in one step
  uint64_t pixels_2d = 0, total_2d = 0, taken_2d = 0;  // 2D closeups' slab samples
  uint64_t lookups = 0;  // MIP: look-ups in the brick grid and its coarse level
  // Samples the rays stopped before (early ray termination and the like).
  uint64_t stopped() const { return total >= taken + brick ? total - taken - brick : 0; }
  // Fraction of `total` not evaluated (0 without samples).
  double skipped_fraction() const { return total > 0 ? 1.0 - double(taken) / double(total) : 0.0; }
  SampleCounts& operator+=(const SampleCounts& o);
};

class SampleCounters {
 public:
  explicit SampleCounters(ClContext& cl);
  // The build options that compile the counting in (and say how the
  // kernels add to this buffer).
  std::string build_option() const { return halves_ ? " -DCU_STATS=1 -DCU_STATS_HALVES=1" : " -DCU_STATS=1"; }
  // Zeroes the counters (before a dispatch; a fill, no transfer).
  void zero(ClContext& cl);
  // The counts since the last zero() (a read the context does not count).
  SampleCounts read(ClContext& cl) const;
  const ClMem& mem() const { return mem_; }

 private:
  ClMem mem_;
  bool halves_;  // no 64-bit atomics: each counter is two 32-bit words
};

}  // namespace closeup
