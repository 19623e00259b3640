// Ray set-up shared by every pass: pixel rays of the overview camera and the
// ray / index-box intersection, with the sample lattice t = k * dt.
#ifndef CLOSEUP_RAY_H
#define CLOSEUP_RAY_H

#include "cl_compat.h"

// Point on the image plane for pixel (px, py), py growing downwards
// (docs/design.md: c + right (px + 0.5 - W/2) s + up (H/2 - py - 0.5) s).
CU_FN float3 image_plane_point(float3 c, float3 right, float3 up, int w, int h, float s, int px, int py) {
  const float dx = ((float)px + 0.5f - 0.5f * (float)w) * s;
  const float dy = (0.5f * (float)h - (float)py - 0.5f) * s;
  return c + right * dx + up * dy;
}

// Maps a world point through the rows of a 3x4 affine.
CU_FN float3 affine_point(cu_float4 r0, cu_float4 r1, cu_float4 r2, float3 p) {
  return cu_make_float3(r0.x * p.x + r0.y * p.y + r0.z * p.z + r0.w,
                        r1.x * p.x + r1.y * p.y + r1.z * p.z + r1.w,
                        r2.x * p.x + r2.y * p.y + r2.z * p.z + r2.w);
}
CU_FN float3 affine_vector(cu_float4 r0, cu_float4 r1, cu_float4 r2, float3 d) {
  return cu_make_float3(r0.x * d.x + r0.y * d.y + r0.z * d.z, r1.x * d.x + r1.y * d.y + r1.z * d.z,
                        r2.x * d.x + r2.y * d.y + r2.z * d.z);
}

// One slab of the slab method. A zero direction component keeps the interval
// when the origin lies inside the slab (boundaries included) and empties it
// otherwise, so rays lying in a face plane are handled without dividing by 0.
CU_FN void clip_slab(float o, float d, float lo, float hi, float* t0, float* t1) {
  if (d == 0.0f) {
    if (o < lo || o > hi) {
      *t0 = 1.0f;
      *t1 = -1.0f;
    }
    return;
  }
  const float inv = 1.0f / d;
  float ta = (lo - o) * inv, tb = (hi - o) * inv;
  if (ta > tb) {
    const float tmp = ta;
    ta = tb;
    tb = tmp;
  }
  *t0 = fmax(*t0, ta);
  *t1 = fmin(*t1, tb);
}

// Ray o + t d (index space) against the index box [-0.5, n - 0.5]^3, t in
// [tmin, tmax]. Returns 1 and the interval when they meet.
CU_FN int ray_index_box(float3 o, float3 d, int nx, int ny, int nz, float tmin, float tmax, float* t0,
                        float* t1) {
  float a = tmin, b = tmax;
  clip_slab(o.x, d.x, -0.5f, (float)nx - 0.5f, &a, &b);
  clip_slab(o.y, d.y, -0.5f, (float)ny - 0.5f, &a, &b);
  clip_slab(o.z, d.z, -0.5f, (float)nz - 0.5f, &a, &b);
  *t0 = a;
  *t1 = b;
  return a <= b;
}

// Sample lattice: samples sit at t = k dt for integer k, so neighbouring rays
// and every skipping strategy visit exactly the same points.
// CU_NO_SAMPLE (the largest int) is the lattice index of "no sample": a ray
// whose max was never taken, and the empty span [CU_NO_SAMPLE, -CU_NO_SAMPLE]
// that a packet's lattice range grows from.
#define CU_NO_SAMPLE 0x7fffffff
CU_FN int lattice_first(float t0, float dt) { return (int)ceil(t0 / dt); }
CU_FN int lattice_last(float t1, float dt) { return (int)floor(t1 / dt); }
// Where a march resumes after skipping up to t_exit: the last sample before
// the exit, one back to absorb rounding at the boundary, capped just past
// k_last. Callers still advance by at least one sample (no stall).
CU_FN int lattice_before_exit(float t_exit, float dt, int k_last) {
  return (int)fmin(ceil(t_exit / dt) - 1.0f, (float)k_last + 1.0f);
}

#endif
