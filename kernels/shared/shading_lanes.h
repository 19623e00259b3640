// The shading and ghosting model (shared/shading.h) at one lane width
// (shared/lanes.h), per sample. Needs classify_lanes.h at the same width
// (opacity_of_depth). No include guard: included once per width.

// The weight of the normal of a gradient of length gl (data units per mm).
CU_FN CU_LANE_REAL CU_LANE_FN(normal_weight)(CU_LANE_REAL gl, const CuStyle* s) {
  const float eps = fmax(CU_GRADIENT_EPS * (s->tf_hi - s->tf_lo), 1e-30f);
  return clamp((gl - eps) / eps, (CU_LANE_REAL)0.0f, (CU_LANE_REAL)1.0f);
}

// The facing |n . v| of world gradient (gx, gy, gz) (length gl, normal
// weight wn) for view axis `forward`: 1 where there is no normal.
CU_FN CU_LANE_REAL CU_LANE_FN(gradient_facing)(CU_LANE_REAL gx, CU_LANE_REAL gy, CU_LANE_REAL gz, CU_LANE_REAL gl,
                                               float3 forward, CU_LANE_REAL wn) {
  const CU_LANE_REAL c = cu_select(
      (CU_LANE_REAL)1.0f,
      clamp(fabs(gx * forward.x + gy * forward.y + gz * forward.z) / gl, (CU_LANE_REAL)0.0f, (CU_LANE_REAL)1.0f),
      gl > 0.0f);
  return 1.0f - wn * (1.0f - c);
}

// The shaded colour (r, g, b), in place, of a sample facing the viewer by
// ndv with normal weight wn: unchanged when style s does not shade.
CU_FN void CU_LANE_FN(shade_channels)(const CuStyle* s, CU_LANE_REAL ndv, CU_LANE_REAL wn, CU_LANE_REAL* r,
                                      CU_LANE_REAL* g, CU_LANE_REAL* b) {
  if (s->shade == 0) return;
  const CU_LANE_REAL k = s->ambient + s->diffuse * ndv;
  const CU_LANE_REAL spec =
      s->specular > 0.0f ? wn * s->specular * pow(ndv, (CU_LANE_REAL)s->shininess) : (CU_LANE_REAL)0.0f;
  *r = clamp(*r * k + spec, (CU_LANE_REAL)0.0f, (CU_LANE_REAL)1.0f);
  *g = clamp(*g * k + spec, (CU_LANE_REAL)0.0f, (CU_LANE_REAL)1.0f);
  *b = clamp(*b * k + spec, (CU_LANE_REAL)0.0f, (CU_LANE_REAL)1.0f);
}

// A sample of colour (r, g, b) with world gradient (gx, gy, gz) of length
// gl, lit by style s for view axis `forward` (in place); returns its facing
// |n . v| (for ghosting).
CU_FN CU_LANE_REAL CU_LANE_FN(light_sample)(const CuStyle* s, CU_LANE_REAL gx, CU_LANE_REAL gy, CU_LANE_REAL gz,
                                            CU_LANE_REAL gl, float3 forward, CU_LANE_REAL* r, CU_LANE_REAL* g,
                                            CU_LANE_REAL* b) {
  const CU_LANE_REAL wn = CU_LANE_FN(normal_weight)(gl, s);
  const CU_LANE_REAL ndv = CU_LANE_FN(gradient_facing)(gx, gy, gz, gl, forward, wn);
  CU_LANE_FN(shade_channels)(s, ndv, wn, r, g, b);
  return ndv;
}

// Gradient-magnitude modulation of the extinction: 1 when off.
CU_FN CU_LANE_REAL CU_LANE_FN(gradient_opacity_factor)(const CuStyle* s, CU_LANE_REAL gl) {
  return s->gradient_scale > 0.0f ? fmin((CU_LANE_REAL)1.0f, gl / s->gradient_scale) : (CU_LANE_REAL)1.0f;
}

// Ghosting's factor on the context's extinction (shared/shading.h): at
// facing ndv and squared distance d2 (mm^2) from the focus,
// 1 - w (1 - (1 - ndv)^kappa) with w = 1 / (1 + (d / falloff)^4).
CU_FN CU_LANE_REAL CU_LANE_FN(ghost_factor)(CU_LANE_REAL ndv, float kappa, CU_LANE_REAL d2, float falloff_mm) {
  const CU_LANE_REAL q = d2 * (1.0f / (falloff_mm * falloff_mm));
  const CU_LANE_REAL w = 1.0f / (1.0f + q * q);
  const CU_LANE_REAL g = pow(clamp(1.0f - ndv, (CU_LANE_REAL)0.0f, (CU_LANE_REAL)1.0f), (CU_LANE_REAL)kappa);
  return 1.0f - w * (1.0f - g);
}

// A step-corrected opacity a with its extinction scaled by f >= 0.
CU_FN CU_LANE_REAL CU_LANE_FN(scale_extinction)(CU_LANE_REAL a, CU_LANE_REAL f) {
  const CU_LANE_REAL depth = -f * log1p(-fmin(a, (CU_LANE_REAL)CU_MAX_STEP_OPACITY));
  return cu_select(CU_LANE_FN(opacity_of_depth)(depth), a, f == 1.0f);
}

// The iso-surface style's colour (r, g, b), in place from its base colour,
// at facing ndv (shared/shading.h).
CU_FN void CU_LANE_FN(iso_shade)(CU_LANE_REAL ndv, CU_LANE_REAL* r, CU_LANE_REAL* g, CU_LANE_REAL* b) {
  const CU_LANE_REAL diffuse = CU_ISO_AMBIENT + CU_ISO_DIFFUSE * ndv;
  const CU_LANE_REAL spec = CU_ISO_SPECULAR * pow(ndv, (CU_LANE_REAL)CU_ISO_SHININESS);
  *r = clamp(*r * diffuse + spec, (CU_LANE_REAL)0.0f, (CU_LANE_REAL)1.0f);
  *g = clamp(*g * diffuse + spec, (CU_LANE_REAL)0.0f, (CU_LANE_REAL)1.0f);
  *b = clamp(*b * diffuse + spec, (CU_LANE_REAL)0.0f, (CU_LANE_REAL)1.0f);
}
