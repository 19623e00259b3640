// Exact overview MIP (issue 11 item 2): the maximum of the trilinear
// interpolant along each ray, not of its samples. Inside one trilinear cell
// the interpolant along a ray is a cubic in t, so its maximum lies at a
// point where the ray crosses a cell face or at a root of the cubic's
// derivative. Each ray walks the cells it crosses (3D DDA in index space)
// and takes that exact maximum; bricks whose max (with apron) cannot raise
// the running max are crossed in one step, as in the sampled MIP.
//
// Same arguments and outputs as overview.cl's kernel (value, world position
// of the max and its depth, colour), one ray per work-item: the DDA's
// branches differ per ray, so there is no packet version.
//
// Edges: sampling clamps to the edge voxels (DESIGN.md), so in the outer
// half-voxel of the box a coordinate is constant; the DDA treats those as
// cells of their own along that axis.

#include "shared/params.h"
#include "shared/ray.h"
#include "shared/sampling.h"
#include "shared/lut.h"
#include "shared/stats.h"

// Cell coordinates along one axis: cell c covers [c, c + 1) of the clamped
// index coordinate; c = -1 is the low border half-voxel and c = n - 1 the
// high one (n = 1: one border cell).
typedef struct Axis {
  float o, d;  // ray in index space along this axis
  int n;
} Axis;

// Where the interpolant's local coordinate along this axis stands for cell
// c: u(t) = alpha + beta * t, with the cell's base voxel `base`.
void axis_local(Axis a, int c, int* base, float* alpha, float* beta) {
  if (a.n == 1) {
    *base = 0;
    *alpha = 0.0f;
    *beta = 0.0f;
  } else if (c < 0) {  // below voxel 0: clamped to 0
    *base = 0;
    *alpha = 0.0f;
    *beta = 0.0f;
  } else if (c >= a.n - 1) {  // above voxel n - 1: clamped to n - 1
    *base = a.n - 2;
    *alpha = 1.0f;
    *beta = 0.0f;
  } else {
    *base = c;
    *alpha = a.o - (float)c;
    *beta = a.d;
  }
}

// The t at which the ray leaves cell c along this axis (INFINITY when
// parallel).
float axis_exit(Axis a, int c) {
  if (a.d > 0.0f) return ((float)(c + 1) - a.o) / a.d;
  if (a.d < 0.0f) return ((float)c - a.o) / a.d;
  return INFINITY;
}

int axis_cell(Axis a, float t) {
  const float x = a.o + a.d * t;
  return clamp((int)floor(x), -1, a.n - 1);
}

// Trilinear interpolant of the corners at local (u, v, w).
float trilinear(const float* k, float u, float v, float w) {
  const float c00 = mix(k[0], k[1], u), c10 = mix(k[2], k[3], u);
  const float c01 = mix(k[4], k[5], u), c11 = mix(k[6], k[7], u);
  return mix(mix(c00, c10, v), mix(c01, c11, v), w);
}

__kernel void exact_mip(__global const CuOverview* cam_in, __global const CuVolume* volumes,
                        __global const ushort* voxels, __global const ushort2* bricks,
                        __global float* out_value, __global float4* out_position, __global uchar4* out_rgba
                        CU_STATS_KERNEL_PARAM) {
  const CuOverview cam = *cam_in;
  const CuVolume vol = volumes[cam.volume];
  const int W = cam.width, H = cam.height;
  const int px = (int)get_global_id(0), py = (int)get_global_id(1);
  if (px >= W || py >= H) return;
  const int out = py * W + px;

  const float3 c = cu_xyz(cam.center), right = cu_xyz(cam.right), up = cu_xyz(cam.up), fwd = cu_xyz(cam.forward);
  const float3 p = image_plane_point(c, right, up, W, H, cam.pixel_mm, px, py);
  float3 o = p, d = fwd;
  float tmin = -INFINITY;
  if (cam.perspective) {
    o = c - fwd * cam.eye_distance_mm;
    d = normalize(p - o);
    tmin = 0.0f;
  }
  const float3 oi = affine_point(vol.world_to_index[0], vol.world_to_index[1], vol.world_to_index[2], o);
  const float3 di = affine_vector(vol.world_to_index[0], vol.world_to_index[1], vol.world_to_index[2], d);
  const int nx = vol.dims.x, ny = vol.dims.y, nz = vol.dims.z;
  float t0, t1;
  if (!ray_index_box(oi, di, nx, ny, nz, tmin, INFINITY, &t0, &t1)) {
    out_value[out] = NAN;
    out_position[out] = (float4)(NAN, NAN, NAN, NAN);
    out_rgba[out] = (uchar4)(0, 0, 0, 0);
    return;
  }
  CU_STATS_BEGIN
  CU_COUNT(CU_STAT_RAYS, 1);

  const Axis ax[3] = {{oi.x, di.x, nx}, {oi.y, di.y, ny}, {oi.z, di.z, nz}};
  __global const ushort* vox = voxels + vol.voxel_offset;
  __global const ushort2* br = bricks + vol.brick_offset;
  const int bnx = vol.brick_dims.x, bny = vol.brick_dims.y;
  // Running max in stored units; colour-only frames start at the floor.
  float best = cam.skip_floor;
  float tbest = NAN;

  // 3D DDA: the cell along each axis is stepped by whole cells at each face
  // crossing (never re-derived from a rounded position, which can stall on
  // a face). Entry cells come from the entry point, clamped to the box.
  int cell[3];
  for (int a = 0; a < 3; ++a) cell[a] = axis_cell(ax[a], t0);
  float t = t0;
  int guard = 2 * (nx + ny + nz) + 16;  // a ray crosses at most nx + ny + nz + 3 faces
  while (guard-- > 0) {
    // At the volume's max (done_at) no cell ahead can raise it; a tie keeps
    // the first, so stopping changes nothing.
    if (!isnan(tbest) && best >= cam.done_at) break;
    int base[3];
    float alpha[3], beta[3];
    float te = t1;
    int exit_axis = -1;
    for (int a = 0; a < 3; ++a) {
      axis_local(ax[a], cell[a], &base[a], &alpha[a], &beta[a]);
      const float ta = axis_exit(ax[a], cell[a]);
      if (ta < te) {
        te = ta;
        exit_axis = a;
      }
    }
    te = fmax(te, t);
    // The cell's brick: cross it whole when it cannot raise the max.
    const int bi = base[0] >> CU_BRICK_SHIFT, bj = base[1] >> CU_BRICK_SHIFT, bk = base[2] >> CU_BRICK_SHIFT;
    const float bmax = (float)br[bi + bnx * (bj + bny * bk)].y;
    if (bmax < best || (bmax <= best && !isnan(tbest))) {
      // Cells whose base lies in brick b span coordinates [16b, 16b + 16),
      // the first and last brick extended over the border cells.
      float tb = t1;
      int axis = -1, next = 0;
      for (int a = 0; a < 3; ++a) {
        if (ax[a].d == 0.0f) continue;
        const int b = a == 0 ? bi : a == 1 ? bj : bk;
        const int lo = b == 0 ? -1 : b * CU_BRICK;
        const int hi = (b + 1) * CU_BRICK >= ax[a].n - 1 ? ax[a].n : (b + 1) * CU_BRICK;
        const float ta = ((float)(ax[a].d > 0.0f ? hi : lo) - ax[a].o) / ax[a].d;
        if (ta < tb) {
          tb = ta;
          axis = a;
          next = ax[a].d > 0.0f ? hi : lo - 1;
        }
      }
      if (axis < 0 || tb >= t1) break;
      t = fmax(tb, t);
#if CU_STATS
      // The cells crossed: one per face crossing from this cell to the next.
      int crossed = 0;
      for (int a = 0; a < 3; ++a) crossed += abs((a == axis ? next : axis_cell(ax[a], t)) - cell[a]);
      CU_COUNT(CU_STAT_TOTAL, crossed);
      CU_COUNT(CU_STAT_BRICK, crossed);
#endif
      for (int a = 0; a < 3; ++a) cell[a] = a == axis ? next : axis_cell(ax[a], t);
      if (next < -1 || next > ax[axis].n - 1) break;
      continue;
    }
    CU_COUNT(CU_STAT_TOTAL, 1);
    float k[8];
    const int b0 = bricked_offset(base[0], base[1], base[2], bnx, bny);
    const int sy = CU_BRICK_STORED, sz = CU_BRICK_STORED * CU_BRICK_STORED;
    k[0] = vox[b0];
    k[1] = vox[b0 + 1];
    k[2] = vox[b0 + sy];
    k[3] = vox[b0 + sy + 1];
    k[4] = vox[b0 + sz];
    k[5] = vox[b0 + sz + 1];
    k[6] = vox[b0 + sz + sy];
    k[7] = vox[b0 + sz + sy + 1];
    // The interpolant never exceeds its corners: a cell whose corners cannot
    // raise the max needs no cubic.
    const float kmax = fmax(fmax(fmax(k[0], k[1]), fmax(k[2], k[3])), fmax(fmax(k[4], k[5]), fmax(k[6], k[7])));
    if (kmax > best || isnan(tbest)) {
      CU_COUNT(CU_STAT_TAKEN, 1);
      // Candidates: both ends of the segment and the roots of f'(t) inside.
      float cand[4] = {t, te, NAN, NAN};
      {
        // f along the ray, local parameter s = t' - t: u = u0 + du s, ...
        const float u0 = alpha[0] + beta[0] * t, v0 = alpha[1] + beta[1] * t, w0 = alpha[2] + beta[2] * t;
        const float du = beta[0], dv = beta[1], dw = beta[2];
        // Trilinear as a0 + a1 u + a2 v + a3 w + a4 uv + a5 uw + a6 vw + a7 uvw.
        const float a1 = k[1] - k[0], a2 = k[2] - k[0], a3 = k[4] - k[0];
        const float a4 = k[3] - k[2] - k[1] + k[0], a5 = k[5] - k[4] - k[1] + k[0], a6 = k[6] - k[4] - k[2] + k[0];
        const float a7 = k[7] - k[6] - k[5] - k[3] + k[4] + k[2] + k[1] - k[0];
        // f'(s) = q0 + q1 s + q2 s^2 (derivative of the cubic).
        const float q0 = a1 * du + a2 * dv + a3 * dw + a4 * (u0 * dv + v0 * du) + a5 * (u0 * dw + w0 * du) +
                         a6 * (v0 * dw + w0 * dv) + a7 * (du * v0 * w0 + dv * u0 * w0 + dw * u0 * v0);
        const float q1 = 2.0f * (a4 * du * dv + a5 * du * dw + a6 * dv * dw +
                                 a7 * (du * dv * w0 + du * dw * v0 + dv * dw * u0));
        const float q2 = 3.0f * a7 * du * dv * dw;
        const float L = te - t;
        if (fabs(q2) > 1e-12f * (fabs(q1) + fabs(q0) + 1e-30f)) {
          const float disc = q1 * q1 - 4.0f * q2 * q0;
          if (disc >= 0.0f) {
            const float sq = sqrt(disc);
            // Numerically stable pair of roots.
            const float qq = -0.5f * (q1 + copysign(sq, q1));
            const float r0 = qq / q2, r1 = qq != 0.0f ? q0 / qq : r0;
            if (r0 > 0.0f && r0 < L) cand[2] = t + r0;
            if (r1 > 0.0f && r1 < L) cand[3] = t + r1;
          }
        } else if (q1 != 0.0f) {
          const float r = -q0 / q1;
          if (r > 0.0f && r < L) cand[2] = t + r;
        }
      }
      for (int i = 0; i < 4; ++i) {
        const float tc = cand[i];
        if (isnan(tc)) continue;
        const float f = trilinear(k, clamp(alpha[0] + beta[0] * tc, 0.0f, 1.0f),
                                  clamp(alpha[1] + beta[1] * tc, 0.0f, 1.0f), clamp(alpha[2] + beta[2] * tc, 0.0f, 1.0f));
        if ((f > best || isnan(tbest)) && f >= cam.skip_floor) {
          best = f;
          tbest = tc;
        }
      }
    }
    if (exit_axis < 0 || te >= t1) break;
    t = te;
    cell[exit_axis] += ax[exit_axis].d > 0.0f ? 1 : -1;
    if (cell[exit_axis] < -1 || cell[exit_axis] > ax[exit_axis].n - 1) break;
  }

  const bool found = !isnan(tbest);
  const float value = vol.value_offset + vol.value_scale * (found ? best : cam.skip_floor);
  const float3 pos = o + d * tbest;
  out_value[out] = value;  // a hit: its max, or the floor when everything was skipped
  out_position[out] = found ? (float4)(pos, dot(pos - c, fwd)) : (float4)(NAN, NAN, NAN, NAN);
  const float3 rgb = lut_rgb(cam.lut, window_unit(value, cam.window_lo, cam.window_hi));
  out_rgba[out] = convert_uchar4_sat_rte((float4)(rgb * 255.0f, 255.0f));
  CU_STATS_FLUSH;
}
