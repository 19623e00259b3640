// Classification (shared/classify.h) at one lane width (shared/lanes.h):
// the TF coordinate, the opacity of an optical depth and PET-modulated CT's
// depth. No include guard: included once per width.

// Position of value v in a TF table of CU_TF_ENTRIES entries over [lo, hi],
// in [0, CU_TF_ENTRIES - 1].
CU_FN CU_LANE_REAL CU_LANE_FN(tf_coord)(CU_LANE_REAL v, float lo, float hi) {
  const float scale = hi > lo ? (float)(CU_TF_ENTRIES - 1) / (hi - lo) : 0.0f;
  return clamp((v - lo) * scale, (CU_LANE_REAL)0.0f, (CU_LANE_REAL)(float)(CU_TF_ENTRIES - 1));
}

// The opacity 1 - exp(-tau) of an optical depth tau >= 0 with
// multiplications only (shared/classify.h says why and how accurate).
CU_FN CU_LANE_REAL CU_LANE_FN(opacity_of_depth)(CU_LANE_REAL tau) {
  const CU_LANE_REAL u = clamp(tau, (CU_LANE_REAL)0.0f, (CU_LANE_REAL)CU_OPAQUE_DEPTH) * (1.0f / CU_OPAQUE_DEPTH);
  CU_LANE_REAL o = u * (1.0f - u * (0.5f - u * (1.0f / 6.0f - u * (1.0f / 24.0f - u * (1.0f / 120.0f)))));
  o *= 2.0f - o;
  o *= 2.0f - o;
  o *= 2.0f - o;
  o *= 2.0f - o;
  o *= 2.0f - o;
  return cu_select(o, (CU_LANE_REAL)1.0f, tau >= CU_OPAQUE_DEPTH);
}

// PET-modulated CT's optical depth over a step of dt mm: the CT's TF
// opacity per mm, times the gain and the squared PET uptake u in [0, 1]
// (shared/classify.h), is the extinction per mm.
CU_FN CU_LANE_REAL CU_LANE_FN(pet_modulated_depth)(CU_LANE_REAL ct_alpha_per_mm, CU_LANE_REAL u, float dt) {
  return fmax(ct_alpha_per_mm, (CU_LANE_REAL)0.0f) * (CU_PET_MODULATION_GAIN * dt) * u * u;
}

// The adaptive step's measure for PET-modulated CT (shared/classify.h): a
// bound on how much a step's optical depth changes over a sample's cells,
// from the CT step table's variation v over the CT cell (about the change
// of the TF opacity per mm times dt), the sample's CT opacity per mm a and
// the PET cell's windowed uptake range [u_lo, u_hi]: the gain times
// u_hi^2 v + (a dt + v)(u_hi^2 - u_lo^2).
CU_FN CU_LANE_REAL CU_LANE_FN(pet_ct_variation)(CU_LANE_REAL v, CU_LANE_REAL a, CU_LANE_REAL u_lo, CU_LANE_REAL u_hi,
                                                float dt) {
  const CU_LANE_REAL hi2 = u_hi * u_hi;
  return CU_PET_MODULATION_GAIN * (hi2 * v + (fmax(a, (CU_LANE_REAL)0.0f) * dt + v) * (hi2 - u_lo * u_lo));
}

// The opacity over one of CU_SUB_STEPS (4) sub-steps of a step whose
// opacity is a: 1 - (1 - a)^(1/4), as a / ((1 + x)(1 + x^2)) with
// x = (1 - a)^(1/4), free of the cancellation of 1 - x for faint samples.
CU_FN CU_LANE_REAL CU_LANE_FN(sub_step_opacity)(CU_LANE_REAL a) {
  const CU_LANE_REAL x = sqrt(sqrt(1.0f - clamp(a, (CU_LANE_REAL)0.0f, (CU_LANE_REAL)1.0f)));
  return a / ((1.0f + x) * (1.0f + x * x));
}
