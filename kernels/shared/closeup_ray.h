// Closeup ray set-up (docs/design.md "3D closeup", "2D closeup"), shared by the
// closeup pass, the picking of closeup IDs and the CPU reference: the
// pixel's offset from the screen-domain centre, its point on the closeup's
// plane, the analytic entry/exit of the spherical volume domain, and a 2D
// closeup's slab samples.
#ifndef CLOSEUP_CLOSEUP_RAY_H
#define CLOSEUP_CLOSEUP_RAY_H

#include "cl_compat.h"

// Offset (dx, dy_up) of pixel (px, py), py growing downwards, from the
// screen-domain centre (cx, cy): dx = px + 0.5 - cx, dy_up = cy - (py + 0.5).
CU_FN float2 closeup_pixel_offset(int px, int py, float cx, float cy) {
  return cu_make_float2((float)px + 0.5f - cx, cy - ((float)py + 0.5f));
}

// The plane point c + right dx k + up dy_up k of pixel offset `off`, with k
// mm per px: a 3D closeup's ray origin, a 2D closeup's slice point.
CU_FN float3 closeup_plane_point(float3 c, float3 right, float3 up, float2 off, float k) {
  return c + right * (off.x * k) + up * (off.y * k);
}

// Half the chord that the ray through the plane point of offset `off` (k mm
// per px) cuts from the sphere of radius R about c: sqrt(R^2 - rho^2), rho
// the point's distance from c. The ray is normal to the plane, so it runs
// over t in [-half_chord, half_chord] about its origin. Returns 0 when it
// misses the sphere (rho > R); a ray on the rim has a chord of length 0.
CU_FN int closeup_sphere_chord(float2 off, float k, float R, float* half_chord) {
  const float rho2 = (off.x * off.x + off.y * off.y) * k * k;
  if (rho2 > R * R) return 0;
  *half_chord = sqrt(R * R - rho2);
  return 1;
}

// A 2D closeup's slab of thickness_mm, sampled every step_mm: its samples
// lie at offsets s step_mm along the normal, |s| <= the returned half
// count, so |s step_mm| <= thickness_mm / 2 (a small guard keeps a slab of
// exactly an even number of steps whole); 0 (one sample) for no slab.
CU_FN int slab_half_count(float thickness_mm, float step_mm) {
  return thickness_mm > 0.0f ? (int)floor(0.5f * thickness_mm / step_mm + 1e-4f) : 0;
}

#endif
