// Shaded volume rendering and ghosting of the 3D closeups (docs/design-notes.md
// "Shading and ghosting"), per sample. The functions are written once for
// every lane width (shading_lanes.h): here at the scalar width, and in
// kernels/packet_march.h at the packet's.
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
#include "lanes.h"
#include "params.h"

#define CU_GRADIENT_EPS 0.01f
// The gradient (24 voxels beyond the sample's cell, packet_gradient in
// kernels/packet_march.h) is taken only for a sample whose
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

// The iso-surface style: an opaque surface of base colour CU_ISO_BASE_*,
// lit by the same headlight, two-sided, with fixed coefficients:
// base (ambient + diffuse |n.v|) + specular |n.v|^shininess, clamped to
// [0, 1]; |n.v| = 1 where the gradient vanishes. Its normal is the index
// gradient's central difference mapped to world like the others. A
// second volume tints the base through its fused LUT (kernels/packet_march.h).
#define CU_ISO_BASE_R 0.92f
#define CU_ISO_BASE_G 0.88f
#define CU_ISO_BASE_B 0.80f
#define CU_ISO_AMBIENT 0.2f
#define CU_ISO_DIFFUSE 0.7f
#define CU_ISO_SPECULAR 0.25f
#define CU_ISO_SHININESS 32.0f

#include "lane_scalar.h"
#include "shading_lanes.h"

#endif
