// Window and colour lookup tables. t in [0, 1] after the window. The
// functions are written once for every lane width (lut_lanes.h); here at
// the scalar width, with lut_rgb as a float3.
#ifndef CLOSEUP_LUT_H
#define CLOSEUP_LUT_H

#include "cl_compat.h"
#include "lanes.h"
#include "params.h"

#include "lane_scalar.h"
#include "lut_lanes.h"

// RGB in [0, 1] of lookup table `lut` at t.
CU_FN float3 lut_rgb(int lut, float t) {
  float r, g, b;
  lut_channels(lut, t, &r, &g, &b);
  return cu_make_float3(r, g, b);
}

#endif
