// The window and the colour lookup tables (shared/lut.h) at one lane width
// (shared/lanes.h). No include guard: included once per width.

// Position of v in the window [lo, hi], in [0, 1]; a window of zero width is
// a step at hi.
CU_FN CU_LANE_REAL CU_LANE_FN(window_unit)(CU_LANE_REAL v, float lo, float hi) {
  return hi > lo ? clamp((v - lo) / (hi - lo), (CU_LANE_REAL)0.0f, (CU_LANE_REAL)1.0f)
                 : cu_select((CU_LANE_REAL)0.0f, (CU_LANE_REAL)1.0f, v >= hi);
}

// RGB in [0, 1] of lookup table `lut` at t, per channel.
CU_FN void CU_LANE_FN(lut_channels)(int lut, CU_LANE_REAL t, CU_LANE_REAL* r, CU_LANE_REAL* g, CU_LANE_REAL* b) {
  const CU_LANE_REAL zero = (CU_LANE_REAL)0.0f, one = (CU_LANE_REAL)1.0f;
  t = clamp(t, zero, one);
  if (lut == CU_LUT_INVERTED_GRAY) {
    *r = *g = *b = 1.0f - t;
  } else if (lut == CU_LUT_HOT) {
    *r = clamp(3.0f * t, zero, one);
    *g = clamp(3.0f * t - 1.0f, zero, one);
    *b = clamp(3.0f * t - 2.0f, zero, one);
  } else if (lut == CU_LUT_RAINBOW) {  // blue -> cyan -> green -> yellow -> red
    *r = clamp(fmin(4.0f * t - 2.0f, one), zero, one);
    *g = clamp(fmin(4.0f * t, 4.0f - 4.0f * t), zero, one);
    *b = clamp(fmin(2.0f - 4.0f * t, one), zero, one);
  } else {
    *r = *g = *b = t;
  }
}
