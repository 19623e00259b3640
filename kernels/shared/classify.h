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

// PET-modulated CT (paper section 5): the CT's opacity per mm scaled by the
// squared PET uptake u in [0, 1] (after the PET window) and a gain, so
// high-uptake tissue turns opaque while low-uptake context stays faint.
#define CU_PET_MODULATION_GAIN 40.0f
CU_FN float pet_modulated_alpha(float ct_alpha_per_mm, float u) {
  return fmin(1.0f, ct_alpha_per_mm * CU_PET_MODULATION_GAIN * u * u);
}

#endif
