// Overview pass: MIP of one volume with volume-coordinate output
// (docs/design.md "One frame", step 1). One work-item casts a packet of
// PACKET_W x PACKET_H rays in lockstep with vector types: PoCL does not
// vectorise a data-dependent ray loop across work-items, so on CPUs the
// packet is what fills the SIMD lanes. PACKET=1 (GPUs) is one ray per item.
//
// Every ray samples the lattice t = k * dt. Bricks whose max (with apron)
// cannot raise the running max are skipped for the whole packet, so skipping
// never changes a result; for colour-only frames the threshold is raised to
// the window's low end (skip_floor), which changes only values below it.
// A ray whose max reaches the volume's own max stops there (done_at).
//
// MIP_MODE (docs/design.md "Accuracy"): 0 sampled, the max of the samples;
// 1 the max of the trilinear interpolant, from the cells each ray crosses
// (mip_refine.h): exact, or within refine_tolerance of it (refined).
// Rays whose chord holds no lattice sample count as misses in every mode.

#include "shared/params.h"
#include "shared/ray.h"
#include "shared/sampling.h"
#include "shared/lut.h"

#include "mip_refine.h"

#ifndef MIP_MODE
#define MIP_MODE 1
#endif


__kernel void overview(__global const CuOverview* cam_in, __global const CuVolume* volumes,
                       __global const ushort* voxels, __global const ushort2* bricks,
                       __global float* out_value, __global float4* out_position,
                       __global uchar4* out_rgba CU_STATS_KERNEL_PARAM) {
  const CuOverview cam = *cam_in;
  const CuVolume vol = volumes[cam.volume];
  const int W = cam.width, H = cam.height;
  const int px0 = (int)get_global_id(0) * PACKET_W, py0 = (int)get_global_id(1) * PACKET_H;
  if (px0 >= W || py0 >= H) return;
  CU_STATS_BEGIN

  const float3 c = cu_xyz(cam.center), right = cu_xyz(cam.right), up = cu_xyz(cam.up),
               fwd = cu_xyz(cam.forward);
  const float3 eye = c - fwd * cam.eye_distance_mm;
  const float dt = cam.step_mm;
  const int nx = vol.dims.x, ny = vol.dims.y, nz = vol.dims.z;

  // Per-lane ray set-up (scalar; cheap next to the march).
  float ox[LANES], oy[LANES], oz[LANES], dx[LANES], dy[LANES], dz[LANES];
  int k0a[LANES], k1a[LANES];
  float t0a[LANES], t1a[LANES];  // the chord through the box (NaN: none)
  int kmin = CU_NO_SAMPLE, kmax = -CU_NO_SAMPLE;
  for (int l = 0; l < LANES; ++l) {
    const int px = px0 + l % PACKET_W, py = py0 + l / PACKET_W;
    const float3 p = image_plane_point(c, right, up, W, H, cam.pixel_mm, min(px, W - 1), min(py, H - 1));
    float3 o = p, d = fwd;
    float tmin = -INFINITY;
    if (cam.perspective) {
      o = eye;
      d = normalize(p - eye);
      tmin = 0.0f;
    }
    const float3 oi = affine_point(vol.world_to_index[0], vol.world_to_index[1], vol.world_to_index[2], o);
    const float3 di = affine_vector(vol.world_to_index[0], vol.world_to_index[1], vol.world_to_index[2], d);
    ox[l] = oi.x; oy[l] = oi.y; oz[l] = oi.z;
    dx[l] = di.x; dy[l] = di.y; dz[l] = di.z;
    float t0 = 0.0f, t1 = 0.0f;
    const bool hit = px < W && py < H && ray_index_box(oi, di, nx, ny, nz, tmin, INFINITY, &t0, &t1);
    packet_lane_range(l, hit, t0, t1, dt, k0a, k1a, &kmin, &kmax);
    t0a[l] = hit ? t0 : NAN;
    t1a[l] = hit ? t1 : NAN;
  }

  // Per lane: the max (stored units) and the t of the max (NaN: none).
  float vmax_a[LANES], tbest_a[LANES];
  // A lane stops once its max reaches done_at (the volume's max): a later
  // sample can only tie it, and a tie keeps the first (the same outputs).
#if MIP_MODE == 0
  int kbest_a[LANES];
  mip_march_until(&vol, voxels, bricks, ox, oy, oz, dx, dy, dz, k0a, k1a, kmin, kmax, dt, cam.skip_floor, cam.done_at,
                  vmax_a, kbest_a CU_STATS_ARG);
  for (int l = 0; l < LANES; ++l) tbest_a[l] = kbest_a[l] == CU_NO_SAMPLE ? NAN : (float)kbest_a[l] * dt;
#else
  mip_march_cells(&vol, voxels, bricks, ox, oy, oz, dx, dy, dz, t0a, t1a, cam.skip_floor, cam.done_at,
                  cam.refine_tolerance, vmax_a, tbest_a CU_STATS_ARG);
#endif
  for (int l = 0; l < LANES; ++l) {
    const int px = px0 + l % PACKET_W, py = py0 + l / PACKET_W;
    if (px >= W || py >= H) continue;
    const int o = py * W + px;
    if (k0a[l] > k1a[l]) {
      out_value[o] = NAN;
      out_position[o] = (float4)(NAN, NAN, NAN, NAN);
      out_rgba[o] = (uchar4)(0, 0, 0, 0);
      continue;
    }
    // The ray met the box: its max (colour-only frames may have skipped
    // everything below the floor: value = floor).
    const bool found = !isnan(tbest_a[l]);
    const float stored = found ? vmax_a[l] : cam.skip_floor;
    const float value = vol.value_offset + vol.value_scale * stored;
    const float3 p = image_plane_point(c, right, up, W, H, cam.pixel_mm, px, py);
    float3 o3 = p, d3 = fwd;
    if (cam.perspective) {
      o3 = eye;
      d3 = normalize(p - eye);
    }
    const float3 pos = o3 + d3 * tbest_a[l];
    out_value[o] = found ? value : NAN;
    out_position[o] = found ? (float4)(pos, dot(pos - c, fwd)) : (float4)(NAN, NAN, NAN, NAN);
    const float3 rgb = lut_rgb(cam.lut, window_unit(value, cam.window_lo, cam.window_hi));
    out_rgba[o] = convert_uchar4_sat_rte((float4)(rgb * 255.0f, 255.0f));
  }
  CU_STATS_FLUSH;
}
