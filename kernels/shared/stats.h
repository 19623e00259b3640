// Sample counters: what a marching pass sampled and what
// it skipped, so tests and benchmarks can prove a skip happened. Compiled in
// only with -DCU_STATS=1 (a second program build that the passes ask for
// when statistics are wanted): without it every macro below is empty and
// the kernels are the same code as before.
//
// A work-item counts in private registers (CuCounts) and adds them to the
// pass's small global buffer of ulong counters once, at its end: 64-bit
// atomics where the device has cl_khr_int64_base_atomics (PoCL 3.1 does),
// else the low and high 32-bit halves with a carry.
//
// Counts are per ray (a lane of a packet is one ray) and per lattice sample
// t = k * dt of the ray's range, however many volumes a sample reads:
//   rays   rays with at least one lattice sample in their range
//   total  the lattice samples of those ranges: what a march without any
//          skip would take
//   taken  samples the march evaluated for a live ray
//   brick  samples inside bricks the march crossed in one step
// total - taken - brick are the samples the ray stopped before (early ray
// termination at the opacity cutoff, an iso ray past its first crossing, a
// MIP closeup ray past its window's top). Refinement and shading lookups
// (iso bisection, gradients) are not lattice samples and are not counted.
// 2D closeups count their slab samples apart: pixels, total (every slab
// sample of every volume) and taken (those inside the volume's box).
// The refined and exact MIP (mip_refine.h) count trilinear cells instead of
// samples: total = the cells the ray visits and the bricks or coarse cells
// it crosses in one step (brick), taken = cells whose cubic it solved; the
// rest were rejected by their corners (they cannot raise the max enough).
#ifndef CLOSEUP_STATS_H
#define CLOSEUP_STATS_H

#define CU_STAT_RAYS 0
#define CU_STAT_TOTAL 1
#define CU_STAT_TAKEN 2
#define CU_STAT_BRICK 3
#define CU_STAT_PIXELS_2D 4
#define CU_STAT_TOTAL_2D 5
#define CU_STAT_TAKEN_2D 6
#define CU_STAT_LOOKUPS 7  // MIP: the packet's (or ray's) look-ups in the brick grid and its coarse level
#define CU_STAT_COUNT 8  // counters in a pass's buffer (ulong each)

// The counting build's counters argument (CU_STATS_KERNEL_PARAM, each
// counting kernel's last): its index in the `overview` kernel
// (overview.cl) and in the `closeups` kernel (closeups.cl).
#define CU_OVERVIEW_COUNTS_ARG 7
#define CU_CLOSEUPS_COUNTS_ARG 13

#ifdef __OPENCL_VERSION__

#ifndef CU_STATS
#define CU_STATS 0
#endif

#if CU_STATS
typedef struct {
  uint v[CU_STAT_COUNT];
  uint lanes;  // 2D packets: bit l set for the lanes of the closeup being shaded
} CuCounts;

// The host says which (SampleCounters::build_option): CU_STATS_HALVES=1
// where the device lacks cl_khr_int64_base_atomics.
#ifndef CU_STATS_HALVES
#define CU_STATS_HALVES 0
#endif
#if !CU_STATS_HALVES
#pragma OPENCL EXTENSION cl_khr_int64_base_atomics : enable
#define CU_STATS_BUFFER __global ulong*
void cu_stats_flush(const CuCounts* c, __global ulong* out) {
  for (int i = 0; i < CU_STAT_COUNT; ++i)
    if (c->v[i]) atom_add(&out[i], (ulong)c->v[i]);
}
#else
// Two 32-bit halves per counter (low, high): a carry out of the low word
// goes to the high one.
#define CU_STATS_BUFFER __global uint*
void cu_stats_flush(const CuCounts* c, __global uint* out) {
  for (int i = 0; i < CU_STAT_COUNT; ++i) {
    if (!c->v[i]) continue;
    const uint old = atomic_add(&out[2 * i], c->v[i]);
    if (old + c->v[i] < old) atomic_inc(&out[2 * i + 1]);
  }
}
#endif

// A kernel's extra last argument, its counters and the flush at its end.
#define CU_STATS_KERNEL_PARAM , CU_STATS_BUFFER cu_stats_out
#define CU_STATS_BEGIN                 \
  CuCounts cu_counts_store = {{0}, 0}; \
  CuCounts* cu_counts = &cu_counts_store;
#define CU_STATS_FLUSH cu_stats_flush(cu_counts, cu_stats_out)
// A function that counts takes the counters as its extra last parameter.
#define CU_STATS_PARAM , CuCounts* cu_counts
#define CU_STATS_ARG , cu_counts
#define CU_COUNT(slot, n) (cu_counts->v[slot] += (uint)(n))
#else
#define CU_STATS_KERNEL_PARAM
#define CU_STATS_BEGIN
#define CU_STATS_FLUSH ((void)0)
#define CU_STATS_PARAM
#define CU_STATS_ARG
#define CU_COUNT(slot, n) ((void)0)
#endif

#endif  // __OPENCL_VERSION__

#endif
