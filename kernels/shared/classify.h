// Classification shared by the closeup styles and the host: the TF
// coordinate, opacity correction for the step, the opacity of an optical
// depth. The per-sample functions are written once for every lane width
// (classify_lanes.h); here at the scalar width.
#ifndef CLOSEUP_CLASSIFY_H
#define CLOSEUP_CLASSIFY_H

#include "cl_compat.h"
#include "lanes.h"
#include "params.h"

// Opacity of a step of dt_mm for a TF opacity given per millimetre:
// 1 - (1 - a)^dt, so the accumulated opacity does not depend on the step.
CU_FN float opacity_for_step(float alpha_per_mm, float dt_mm) {
  const float a = clamp(alpha_per_mm, 0.0f, 1.0f);
  return a >= 1.0f ? 1.0f : 1.0f - pow(1.0f - a, dt_mm);
}

// PET-modulated CT (paper section 5) in optical-depth form: the CT's TF
// opacity per mm, scaled by a gain and the squared PET uptake u in [0, 1]
// (after the PET window), is the tissue's extinction coefficient sigma (per
// mm), so high-uptake tissue turns opaque while low-uptake context stays
// faint; a step of dt mm then has opacity 1 - exp(-sigma dt), independent of
// how the ray is divided into steps.
#define CU_PET_MODULATION_GAIN 40.0f

// The opacity 1 - exp(-tau) of an optical depth tau >= 0 with
// multiplications only, so that a style that modulates opacity per sample
// calls no transcendental per sample (a vector pow or exp costs several
// times a whole trilinear sample on CPUs): a degree-5 Taylor polynomial of
// 1 - exp(-tau / 32), then five doublings of the depth (an opacity o of depth
// d has opacity o (2 - o) at depth 2d). Computed as an opacity, not as
// 1 - transmittance, so thin steps keep their relative accuracy. In exact
// arithmetic the error stays below 1e-8; float rounding adds about 1e-7 per
// doubling. Depths from CU_OPAQUE_DEPTH on (exp(-32) ~ 1e-14) are opaque.
#define CU_OPAQUE_DEPTH 32.0f

// The adaptive step of the compositing styles (docs/design.md "Adaptive
// step"): the ray samples the lattice t = k dt, each sample standing for
// the step [t - dt / 2, t + dt / 2] (the midpoint rule). Where the TF can
// change fast within a lattice sample's cell, the steps of that sample and
// of both its neighbours are sampled again at the midpoints of CU_SUB_STEPS
// sub-steps, each with its sub-step's opacity, in place of the samples. The
// measure is the variation of the step table's premultiplied colour and
// opacity over the cell's value range (its eight corners' min and max,
// which bound the interpolant; a prefix table per step table,
// host/scene/transfer_function.h variation_prefix), the largest over the
// volumes a sample classifies (PET-modulated CT: pet_ct_variation); a cell
// varies fast where it exceeds CuCloseup::refine_bound. The decision reads
// only stored voxels and tables, never a difference of computed colours, so
// every packet width refines the same steps; a transparent (skipped)
// brick's cells vary by nothing. Refining a step keeps the midpoint rule,
// so a partly refined ray gains no bias. Uniform or transparent stretches
// keep the coarse step. The first and last samples of a chord stand for
// their steps clipped to the chord (packet_march.h PacketChords), which the
// whole-step lattice gets wrong by up to half a step of what the sphere's
// surface cuts. refine_bound 0 is the fixed step (whole steps at the ends
// too, as the same-step references integrate); the closeups
// default to CU_DEFAULT_REFINE_BOUND on a lattice of twice the frame's step
// (host/gpu/closeup_pass.h closeup_step), so uniform stretches take twice
// the step and fast ones half of it (bench/README.md "The adaptive step"
// measures it against the fixed steps). At every step the ray ends where
// its accumulated opacity reaches the cutoff (packet_composite, then
// opaque: packet_end_ray), so early termination costs no step error either.
#define CU_SUB_STEPS 4
#define CU_DEFAULT_REFINE_BOUND 0.01f

#include "lane_scalar.h"
#include "classify_lanes.h"

#endif
