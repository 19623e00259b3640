// Shaded volume rendering and ghosting of the 3D closeups (docs/design-notes.md
// "Shading and ghosting"), per sample, for the scalar path of
// kernels/closeups.cl; kernels/packet_march.h has the same model per lane.
//
// The normal is the world gradient of the interpolated field: central
// differences of +-1 voxel along each of the volume's index axes, mapped to
// world by the transpose of world_to_index (the inverse-transpose of the
// voxel -> world linear part), per mm. Differences along the index axes keep
// the stencil at the volume's own resolution whatever its spacing and
// orientation (a PET of 4 mm voxels and a CT of 1 mm voxels each get a
// one-voxel stencil), and give the iso style's normals.
//
// Light: a headlight. The closeup camera is orthographic, so the light, the
// view direction and the half vector are all v = -forward and the one cosine
// is |n . v| (two-sided: the sign of the gradient does not matter). A sample
// of colour c is shown as c (ambient + diffuse |n.v|) + specular |n.v|^shininess,
// clamped to [0, 1]. Where the gradient vanishes there is no normal: the
// sample is lit as if it faced the viewer, without the highlight. Noise
// and quantisation give homogeneous tissue small gradients of random
// direction, so "vanishes" is a band: a gradient below CU_GRADIENT_EPS of
// the TF's data range per mm counts as none, one above twice that as a full
// normal, and between the two the facing |n.v| and the highlight blend
// linearly (normal weight wn in [0, 1]): no speckle, no jump, no NaN.
//
// Opacity changes (gradient-magnitude modulation, ghosting) scale the
// extinction per mm, before the step correction: a step-corrected opacity
// a of extinction depth tau = -ln(1 - a) becomes 1 - exp(-f tau), so the
// image does not depend on the step.
#ifndef CLOSEUP_SHADING_H
#define CLOSEUP_SHADING_H

#include "cl_compat.h"
#include "classify.h"
#include "params.h"

#define CU_GRADIENT_EPS 0.01f
// The gradient (six extra samples) is taken only for a sample whose
// opacity over its step of dt mm is at least CU_SHADE_MIN_OPACITY_PER_MM dt
// (PET-modulated CT: whose optical depth is): a fainter sample, which adds
// next to nothing, is taken to have no normal (lit as facing, ghosted as
// facing, zero gradient magnitude). Per mm, so the image stays independent
// of the step.
#define CU_SHADE_MIN_OPACITY_PER_MM 0.002f
// A step-corrected opacity is capped below 1 before its depth is taken, so
// a factor of 0 on an opaque sample gives 0, not NaN.
#define CU_MAX_STEP_OPACITY 0.9999999f

// Whether volume style `s` needs the sample's gradient (shading or
// gradient-magnitude modulation); ghosting needs it for the context too.
CU_FN int style_needs_gradient(const CuStyle* s) { return s->shade != 0 || s->gradient_scale > 0.0f; }

// The weight of the normal of a gradient of length gl (data units per mm).
CU_FN float normal_weight(float gl, const CuStyle* s) {
  const float eps = fmax(CU_GRADIENT_EPS * (s->tf_hi - s->tf_lo), 1e-30f);
  return clamp((gl - eps) / eps, 0.0f, 1.0f);
}

// The facing |n . v| of world gradient g (length gl, normal weight wn) for
// view axis `forward`: 1 where there is no normal.
CU_FN float gradient_facing(float3 g, float gl, float3 forward, float wn) {
  const float c = gl > 0.0f ? clamp(fabs(dot(g, forward)) / gl, 0.0f, 1.0f) : 1.0f;
  return 1.0f - wn * (1.0f - c);
}

// The shaded colour of a sample of colour rgb facing the viewer by ndv.
CU_FN float3 shade_rgb(const CuStyle* s, float3 rgb, float ndv, float wn) {
  if (s->shade == 0) return rgb;
  const float spec = wn > 0.0f && s->specular > 0.0f ? wn * s->specular * pow(ndv, s->shininess) : 0.0f;
  const float k = s->ambient + s->diffuse * ndv;
  return cu_make_float3(clamp(rgb.x * k + spec, 0.0f, 1.0f), clamp(rgb.y * k + spec, 0.0f, 1.0f),
                        clamp(rgb.z * k + spec, 0.0f, 1.0f));
}

// Gradient-magnitude modulation of the extinction: 1 when off.
CU_FN float gradient_opacity_factor(const CuStyle* s, float gl) {
  return s->gradient_scale > 0.0f ? fmin(1.0f, gl / s->gradient_scale) : 1.0f;
}

// Ghosting (context-preserving, after Bruckner et al., and importance-driven
// after Viola et al.): the context's extinction scaled by
// (1 - |n.v|)^kappa, transparent where it faces the viewer, opaque at its
// silhouettes, and that scaling faded out with the squared distance d2 from
// the focus (the closeup's centre) by the weight 1 / (1 + (d / falloff)^4):
// about 1 within the falloff distance, 1/2 at it, vanishing beyond.
CU_FN float ghost_factor(float ndv, float kappa, float d2, float falloff_mm) {
  const float q = d2 / (falloff_mm * falloff_mm);
  const float w = 1.0f / (1.0f + q * q);
  const float g = pow(clamp(1.0f - ndv, 0.0f, 1.0f), kappa);
  return 1.0f - w * (1.0f - g);
}

// A step-corrected opacity a with its extinction scaled by f >= 0.
CU_FN float scale_extinction(float a, float f) {
  if (f == 1.0f) return a;
  return opacity_of_depth(-f * log1p(-fmin(a, CU_MAX_STEP_OPACITY)));
}

#endif
