// The shading and ghosting model (shared/shading.h) at one lane width
// (shared/lanes.h), per sample. Needs classify_lanes.h at the same width
// (opacity_of_depth). No include guard: included once per width.

// log2 of x > 0 (finite, normal) with multiplications and one division:
// x = m 2^e from its bits, m in [sqrt(1/2), sqrt(2)), and
// ln m = 2 atanh(t), t = (m - 1) / (m + 1), |t| < 0.172, by its series to
// t^9 (the next term is below 1e-9). Powers in the shading model go through
// this and exp2_nonpositive rather than pow(), which costs several times a
// whole sample on CPUs.
CU_FN CU_LANE_REAL CU_LANE_FN(log2_positive)(CU_LANE_REAL x) {
  const CU_LANE_INT bits = CU_LANE_AS_INT(x);
  CU_LANE_INT e = ((bits >> 23) & 0xff) - 127;
  CU_LANE_REAL m = CU_LANE_AS_REAL((bits & 0x007fffff) | 0x3f800000);  // in [1, 2)
  const CU_LANE_INT big = m > 1.41421356f;
  m = cu_select(m, 0.5f * m, big);
  e = cu_select(e, e + 1, big);
  const CU_LANE_REAL t = (m - 1.0f) / (m + 1.0f), t2 = t * t;
  const CU_LANE_REAL ln_m =
      2.0f * t * (1.0f + t2 * (1.0f / 3.0f + t2 * (1.0f / 5.0f + t2 * (1.0f / 7.0f + t2 * (1.0f / 9.0f)))));
  return CU_LANE_TO_REAL(e) + ln_m * 1.44269504f;  // 1 / ln 2
}

// 2^y for y <= 0 with multiplications only: y = n + f, n an integer and
// |f| <= 1/2, 2^f = e^(f ln 2) by its Taylor series to degree 7 (the next
// term is below 1e-8) and 2^n from its bits; 0 below 2^-126.
CU_FN CU_LANE_REAL CU_LANE_FN(exp2_nonpositive)(CU_LANE_REAL y) {
  const CU_LANE_REAL n = floor(fmax(y, (CU_LANE_REAL)-126.0f) + 0.5f);
  const CU_LANE_REAL g = (y - n) * 0.69314718f;
  const CU_LANE_REAL p =
      1.0f +
      g * (1.0f + g * (0.5f + g * (1.0f / 6.0f + g * (1.0f / 24.0f + g * (1.0f / 120.0f + g * (1.0f / 720.0f + g * (1.0f / 5040.0f)))))));
  const CU_LANE_REAL two_n = CU_LANE_AS_REAL((CU_LANE_TO_INT(n) + 127) << 23);
  return cu_select(p * two_n, (CU_LANE_REAL)0.0f, y < -126.0f);
}

// x^e for x in [0, 1] and e >= 0 (0^0 = 1). A whole exponent up to 32
// (the default shininess and ghosting's kappa) by repeated squaring: a few
// multiplications instead of the log and exp (the exponent is uniform, so
// the loop is too).
CU_FN CU_LANE_REAL CU_LANE_FN(pow_unit)(CU_LANE_REAL x, float e) {
  if (e == 0.0f) return (CU_LANE_REAL)1.0f;
  if (e <= 32.0f && e == floor(e)) {
    CU_LANE_REAL p = (CU_LANE_REAL)1.0f, q = fmax(x, (CU_LANE_REAL)0.0f);
    for (int n = (int)e;; n >>= 1) {
      if (n & 1) p *= q;
      if (n <= 1) break;
      q *= q;
    }
    return p;
  }
  const CU_LANE_REAL p = CU_LANE_FN(exp2_nonpositive)(e * CU_LANE_FN(log2_positive)(fmax(x, (CU_LANE_REAL)1e-30f)));
  return cu_select(p, (CU_LANE_REAL)0.0f, x <= 0.0f);
}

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
      s->specular > 0.0f ? wn * s->specular * CU_LANE_FN(pow_unit)(ndv, s->shininess) : (CU_LANE_REAL)0.0f;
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
  const CU_LANE_REAL g = CU_LANE_FN(pow_unit)(clamp(1.0f - ndv, (CU_LANE_REAL)0.0f, (CU_LANE_REAL)1.0f), kappa);
  return 1.0f - w * (1.0f - g);
}

// A step-corrected opacity a with its extinction scaled by f >= 0: its
// depth -ln(1 - a) (to about 1e-7 absolute) times f.
CU_FN CU_LANE_REAL CU_LANE_FN(scale_extinction)(CU_LANE_REAL a, CU_LANE_REAL f) {
  const CU_LANE_REAL keep = 1.0f - fmin(a, (CU_LANE_REAL)CU_MAX_STEP_OPACITY);
  const CU_LANE_REAL depth = -f * 0.69314718f * CU_LANE_FN(log2_positive)(keep);
  return cu_select(CU_LANE_FN(opacity_of_depth)(depth), a, f == 1.0f);
}

// The iso-surface style's colour (r, g, b), in place from its base colour,
// at facing ndv (shared/shading.h).
CU_FN void CU_LANE_FN(iso_shade)(CU_LANE_REAL ndv, CU_LANE_REAL* r, CU_LANE_REAL* g, CU_LANE_REAL* b) {
  const CU_LANE_REAL diffuse = CU_ISO_AMBIENT + CU_ISO_DIFFUSE * ndv;
  const CU_LANE_REAL spec = CU_ISO_SPECULAR * CU_LANE_FN(pow_unit)(ndv, CU_ISO_SHININESS);
  *r = clamp(*r * diffuse + spec, (CU_LANE_REAL)0.0f, (CU_LANE_REAL)1.0f);
  *g = clamp(*g * diffuse + spec, (CU_LANE_REAL)0.0f, (CU_LANE_REAL)1.0f);
  *b = clamp(*b * diffuse + spec, (CU_LANE_REAL)0.0f, (CU_LANE_REAL)1.0f);
}
