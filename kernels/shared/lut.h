// Window and colour lookup tables. t in [0, 1] after the window.
#ifndef CLOSEUP_LUT_H
#define CLOSEUP_LUT_H

#include "cl_compat.h"
#include "params.h"

CU_FN float window_unit(float v, float lo, float hi) {
  return hi > lo ? clamp((v - lo) / (hi - lo), 0.0f, 1.0f) : (v >= hi ? 1.0f : 0.0f);
}

// RGB in [0, 1] of lookup table `lut` at t.
CU_FN float3 lut_rgb(int lut, float t) {
  t = clamp(t, 0.0f, 1.0f);
  if (lut == CU_LUT_INVERTED_GRAY) return cu_make_float3(1.0f - t, 1.0f - t, 1.0f - t);
  if (lut == CU_LUT_HOT)
    return cu_make_float3(clamp(3.0f * t, 0.0f, 1.0f), clamp(3.0f * t - 1.0f, 0.0f, 1.0f),
                          clamp(3.0f * t - 2.0f, 0.0f, 1.0f));
  if (lut == CU_LUT_RAINBOW)  // blue -> cyan -> green -> yellow -> red
    return cu_make_float3(clamp(fmin(4.0f * t - 2.0f, 1.0f), 0.0f, 1.0f),
                          clamp(fmin(4.0f * t, 4.0f - 4.0f * t), 0.0f, 1.0f),
                          clamp(fmin(2.0f - 4.0f * t, 1.0f), 0.0f, 1.0f));
  return cu_make_float3(t, t, t);
}

#endif
