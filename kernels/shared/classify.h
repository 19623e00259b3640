// Classification and compositing shared by the closeup styles and the CPU
// reference: transfer-function lookup, opacity correction for the step,
// front-to-back accumulation.
#ifndef CLOSEUP_CLASSIFY_H
#define CLOSEUP_CLASSIFY_H

#include "cl_compat.h"
#include "params.h"

// Position of value v in a TF table of n entries over [lo, hi].
CU_FN float tf_coord(float v, float lo, float hi, int n) {
  const float u = hi > lo ? (v - lo) / (hi - lo) : 0.0f;
  return clamp(u, 0.0f, 1.0f) * (float)(n - 1);
}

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
CU_FN float pet_modulated_extinction(float ct_alpha_per_mm, float u) {
  return fmax(ct_alpha_per_mm, 0.0f) * CU_PET_MODULATION_GAIN * u * u;
}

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
CU_FN float opacity_of_depth(float tau) {
  const float u = clamp(tau, 0.0f, CU_OPAQUE_DEPTH) * (1.0f / CU_OPAQUE_DEPTH);
  float o = u * (1.0f - u * (0.5f - u * (1.0f / 6.0f - u * (1.0f / 24.0f - u * (1.0f / 120.0f)))));
  o *= 2.0f - o;
  o *= 2.0f - o;
  o *= 2.0f - o;
  o *= 2.0f - o;
  o *= 2.0f - o;
  return tau >= CU_OPAQUE_DEPTH ? 1.0f : o;
}

#endif
