// Packet ray marching shared by the overview and the closeup pass: one
// work-item marches PACKET rays in lockstep with vector types (PACKET = the
// CPU's float vector width, shared/packet.h: PoCL does not vectorise a
// data-dependent ray loop across work-items, so the packet is what fills the
// SIMD lanes; PACKET=1 on GPUs).
// Every ray samples the lattice t = k * dt. OpenCL C only.
#ifndef CLOSEUP_PACKET_MARCH_H
#define CLOSEUP_PACKET_MARCH_H

#include "shared/params.h"
#include "shared/ray.h"
#include "shared/sampling.h"

#include "shared/packet.h"

#ifndef PACKET
#define PACKET 1
#endif
// BRICK_SKIP=0 marches every sample (tests check that skipping changes nothing).
#ifndef BRICK_SKIP
#define BRICK_SKIP 1
#endif
// VOXEL_PAIRS=1 (with PACKET > 1) loads x-neighbours two at a time as one
// unaligned 32-bit gather: CPUs only.
#ifndef VOXEL_PAIRS
#define VOXEL_PAIRS 0
#endif

#if !CU_PACKET_VALID(PACKET)
#error "PACKET must be 1, 4, 8 or 16"
#endif
#define PACKET_W CU_PACKET_WIDTH(PACKET)
#define PACKET_H CU_PACKET_HEIGHT(PACKET)
#define LANES PACKET

#define CU_CAT_(a, b) a##b
#define CU_CAT(a, b) CU_CAT_(a, b)

#if PACKET > 1
// realv/intv are PACKET-wide vectors; the names below expand to float8,
// vload8, convert_int8, ... for PACKET=8.
typedef CU_CAT(float, PACKET) realv;
typedef CU_CAT(int, PACKET) intv;
typedef CU_CAT(uint, PACKET) uintv;
#define LOADF(p) CU_CAT(vload, PACKET)(0, p)
#define LOADI(p) CU_CAT(vload, PACKET)(0, p)
#define STOREF(v, p) CU_CAT(vstore, PACKET)(v, 0, p)
#define STOREI(v, p) CU_CAT(vstore, PACKET)(v, 0, p)
#define ALL(m) all(m)
#define ANY(m) any(m)
#define TO_INT(v) CU_CAT(convert_int, PACKET)(v)
#define TO_REAL(v) CU_CAT(convert_float, PACKET)(v)
#define TO_REAL_U(v) CU_CAT(convert_float, PACKET)(v)
// Horizontal min / max over the lanes, by halving (no scalar loop): each
// width folds its upper half onto its lower and hands on to the next.
CU_FN float hmin4(float4 v) {
  const float2 c = fmin(v.lo, v.hi);
  return fmin(c.x, c.y);
}
CU_FN int hmax4(int4 v) {
  const int2 c = max(v.lo, v.hi);
  return max(c.x, c.y);
}
#if PACKET >= 8
CU_FN float hmin8(float8 v) { return hmin4(fmin(v.lo, v.hi)); }
CU_FN int hmax8(int8 v) { return hmax4(max(v.lo, v.hi)); }
#endif
#if PACKET == 16
CU_FN float hmin16(float16 v) { return hmin8(fmin(v.lo, v.hi)); }
CU_FN int hmax16(int16 v) { return hmax8(max(v.lo, v.hi)); }
#endif
#define hmin CU_CAT(hmin, PACKET)
#define hmax_i CU_CAT(hmax, PACKET)
#else
typedef float realv;
typedef int intv;
typedef uint uintv;
#define LOADF(p) (*(p))
#define LOADI(p) (*(p))
#define STOREF(v, p) (*(p) = (v))
#define STOREI(v, p) (*(p) = (v))
#define ALL(m) (m)
#define ANY(m) (m)
#define TO_INT(v) ((int)(v))
#define TO_REAL(v) ((float)(v))
#define TO_REAL_U(v) ((float)(v))
CU_FN float hmin(float v) { return v; }
CU_FN int hmax_i(int v) { return v; }
#endif

// PACKET scalar loads F(index) into one vector of type T.
#if PACKET == 16
#define GATHER(T, F, I)                                                                                      \
  (T)(F((I).s0), F((I).s1), F((I).s2), F((I).s3), F((I).s4), F((I).s5), F((I).s6), F((I).s7), F((I).s8),    \
      F((I).s9), F((I).sa), F((I).sb), F((I).sc), F((I).sd), F((I).se), F((I).sf))
#elif PACKET == 8
#define GATHER(T, F, I) \
  (T)(F((I).s0), F((I).s1), F((I).s2), F((I).s3), F((I).s4), F((I).s5), F((I).s6), F((I).s7))
#elif PACKET == 4
#define GATHER(T, F, I) (T)(F((I).s0), F((I).s1), F((I).s2), F((I).s3))
#else
#define GATHER(T, F, I) F(I)
#endif
#define GATHERF(F, I) GATHER(realv, F, I)
#define PAIR_AT(i) (*(__global const uint*)(vox + (i)))



// The packet's next lattice index after leaving the bricks it is in: the
// last sample before the nearest brick exit over the active lanes (one back
// to absorb rounding at the boundary); lanes that have not started stop it
// at their first sample.
int packet_brick_exit(realv px, realv py, realv pz, realv dir_x, realv dir_y, realv dir_z, intv bx, intv by,
                      intv bz, intv active, intv k0v, int k, float dt, int kmax) {
  const realv ex = select(select((TO_REAL(bx * CU_BRICK) - px) / dir_x, (TO_REAL((bx + 1) * CU_BRICK) - px) / dir_x,
                                 dir_x > 0.0f),
                          (realv)INFINITY, dir_x == 0.0f);
  const realv ey = select(select((TO_REAL(by * CU_BRICK) - py) / dir_y, (TO_REAL((by + 1) * CU_BRICK) - py) / dir_y,
                                 dir_y > 0.0f),
                          (realv)INFINITY, dir_y == 0.0f);
  const realv ez = select(select((TO_REAL(bz * CU_BRICK) - pz) / dir_z, (TO_REAL((bz + 1) * CU_BRICK) - pz) / dir_z,
                                 dir_z > 0.0f),
                          (realv)INFINITY, dir_z == 0.0f);
  const realv t = (realv)((float)k * dt);
  const realv ex_t = select(select((realv)INFINITY, TO_REAL(k0v) * dt, (intv)k < k0v), t + fmin(ex, fmin(ey, ez)), active);
  return lattice_before_exit(hmin(ex_t), dt, kmax);
}

// Lane l's lattice range over its chord [t0, t1] (empty unless `hit`), and
// the packet's span [kmin, kmax] widened over the lanes that have samples.
void packet_lane_range(int l, bool hit, float t0, float t1, float dt, int* k0a, int* k1a, int* kmin, int* kmax) {
  int k0 = 1, k1 = 0;  // empty
  if (hit) {
    k0 = lattice_first(t0, dt);
    k1 = lattice_last(t1, dt);
  }
  k0a[l] = k0;
  k1a[l] = k1;
  if (k0 <= k1) {
    *kmin = min(*kmin, k0);
    *kmax = max(*kmax, k1);
  }
}

// Trilinear sample (stored units) of the cells at integer corners
// (ix, iy, iz) with weights (wx, wy, wz), from the bricked layout
// (shared/sampling.h): the corners sit at fixed offsets in one CU_BRICK_STORED^3 brick.
realv packet_trilinear(__global const ushort* vox, int bnx, int bny, intv ix, intv iy, intv iz, realv wx, realv wy,
                       realv wz) {
  const intv b0 = (((ix >> CU_BRICK_SHIFT) + bnx * ((iy >> CU_BRICK_SHIFT) + bny * (iz >> CU_BRICK_SHIFT))) * CU_BRICK_VOXELS) +
                  (ix & (CU_BRICK - 1)) + CU_BRICK_STORED * ((iy & (CU_BRICK - 1)) + CU_BRICK_STORED * (iz & (CU_BRICK - 1)));
  const int dy1 = CU_BRICK_STORED, dz1 = CU_BRICK_STORED * CU_BRICK_STORED;
#if VOXEL_PAIRS && PACKET > 1
  // CPU path: each 32-bit load fetches a voxel and its x-neighbour, and
  // PACKET of them form one vector gather. Unaligned 32-bit loads are fine
  // on CPUs but not portable OpenCL, hence the define. The pool has a spare
  // element at its end, so b + 1 is always readable.
  const uintv q00 = GATHER(uintv, PAIR_AT, b0), q10 = GATHER(uintv, PAIR_AT, b0 + dy1),
              q01 = GATHER(uintv, PAIR_AT, b0 + dz1), q11 = GATHER(uintv, PAIR_AT, b0 + dz1 + dy1);
  const realv v000 = TO_REAL_U(q00 & 0xffffu), v100 = TO_REAL_U(q00 >> 16);
  const realv v010 = TO_REAL_U(q10 & 0xffffu), v110 = TO_REAL_U(q10 >> 16);
  const realv v001 = TO_REAL_U(q01 & 0xffffu), v101 = TO_REAL_U(q01 >> 16);
  const realv v011 = TO_REAL_U(q11 & 0xffffu), v111 = TO_REAL_U(q11 >> 16);
#else
  int base[LANES];
  float c000[LANES], c100[LANES], c010[LANES], c110[LANES], c001[LANES], c101[LANES], c011[LANES], c111[LANES];
  STOREI(b0, base);
  for (int l = 0; l < LANES; ++l) {
    const int b = base[l];
    c000[l] = (float)vox[b];
    c100[l] = (float)vox[b + 1];
    c010[l] = (float)vox[b + dy1];
    c110[l] = (float)vox[b + dy1 + 1];
    c001[l] = (float)vox[b + dz1];
    c101[l] = (float)vox[b + dz1 + 1];
    c011[l] = (float)vox[b + dz1 + dy1];
    c111[l] = (float)vox[b + dz1 + dy1 + 1];
  }
  const realv v000 = LOADF(c000), v100 = LOADF(c100), v010 = LOADF(c010), v110 = LOADF(c110);
  const realv v001 = LOADF(c001), v101 = LOADF(c101), v011 = LOADF(c011), v111 = LOADF(c111);
#endif
  const realv e00 = mix(v000, v100, wx), e10 = mix(v010, v110, wx);
  const realv e01 = mix(v001, v101, wx), e11 = mix(v011, v111, wx);
  return mix(mix(e00, e10, wy), mix(e01, e11, wy), wz);
}

// MIP of LANES rays through one volume. Per lane: index-space origin
// (ox, oy, oz) and direction (dx, dy, dz), lattice range [k0a, k1a] (empty
// when k0a > k1a); kmin/kmax span the non-empty ranges. Returns per lane the
// max in stored units (-inf when no sample) and its lattice index
// (CU_NO_SAMPLE when none). Bricks whose max (with apron) cannot raise the
// running max, or lies at or below skip_floor, are skipped for the whole
// packet, so skipping never changes a result above the floor.
void mip_march(const CuVolume* volp, __global const ushort* voxels, __global const ushort2* bricks,
               const float* ox, const float* oy, const float* oz, const float* dx, const float* dy,
               const float* dz, const int* k0a, const int* k1a, int kmin, int kmax, float dt, float skip_floor,
               float* vmax_out, int* kbest_out) {
  const CuVolume vol = *volp;
  const int nx = vol.dims.x, ny = vol.dims.y, nz = vol.dims.z;
  __global const ushort* vox = voxels + vol.voxel_offset;
  __global const ushort2* brk = bricks + vol.brick_offset;
  const int bnx = vol.brick_dims.x, bny = vol.brick_dims.y;
  const realv vox_x = LOADF(ox), vox_y = LOADF(oy), vox_z = LOADF(oz);
  const realv dir_x = LOADF(dx), dir_y = LOADF(dy), dir_z = LOADF(dz);
  const intv k0v = LOADI(k0a), k1v = LOADI(k1a);
  const realv hi_x = (realv)(float)(nx - 1), hi_y = (realv)(float)(ny - 1), hi_z = (realv)(float)(nz - 1);

  realv vmax = (realv)(-INFINITY);
  intv kbest = (intv)(CU_NO_SAMPLE);
  // Samples up to k_same lie in bricks already found not skippable: the
  // brick test runs once per brick crossing of the packet, not per sample.
  int k_same = kmin - 1;
  for (int k = kmin; k <= kmax;) {
    const intv active = (k0v <= (intv)k) & ((intv)k <= k1v);
    const realv t = (realv)((float)k * dt);
    const realv px = vox_x + dir_x * t, py = vox_y + dir_y * t, pz = vox_z + dir_z * t;
    const realv qx = clamp(px, (realv)0.0f, hi_x);
    const realv qy = clamp(py, (realv)0.0f, hi_y);
    const realv qz = clamp(pz, (realv)0.0f, hi_z);
    const realv fx = floor(qx), fy = floor(qy), fz = floor(qz);
    const intv ix = TO_INT(fx), iy = TO_INT(fy), iz = TO_INT(fz);

#if BRICK_SKIP
    if (k > k_same) {
      // Brick test for the whole packet.
      const intv bx = ix >> CU_BRICK_SHIFT, by = iy >> CU_BRICK_SHIFT, bz = iz >> CU_BRICK_SHIFT;
#define BRICK_MAX(i) (float)brk[i].y
      const realv brick_max = GATHERF(BRICK_MAX, bx + bnx * (by + bny * bz));
      const realv threshold = fmax(vmax, (realv)skip_floor);
      const intv skip = (brick_max <= threshold) | (!active);
      const int kn = packet_brick_exit(px, py, pz, dir_x, dir_y, dir_z, bx, by, bz, active, k0v, k, dt, kmax);
      if (ALL(skip)) {
        k = max(k + 1, kn);  // at least one step: no stall
        continue;
      }
      k_same = kn;
    }
#endif

    const realv v = packet_trilinear(vox, bnx, bny, ix, iy, iz, qx - fx, qy - fy, qz - fz);

    const intv better = active & (v > vmax);
    vmax = select(vmax, v, better);
    kbest = select(kbest, (intv)k, better);
    ++k;
  }

  STOREF(vmax, vmax_out);
  STOREI(kbest, kbest_out);
}

// Front-to-back emission-absorption of LANES rays through one volume
// classified by its TF (a table whose opacity is corrected for dt), with early
// termination at `cutoff` per lane and the packet ending when every lane has
// terminated. Bricks whose value range the TF maps to full transparency are
// skipped for the packet. Same inputs as mip_march; returns premultiplied
// rgba per lane.
void dvr_march(const CuVolume* volp, const CuStyle* stp, int step_tf_offset, __global const ushort* voxels,
               __global const ushort2* bricks, __global const float4* tf, __global const float* tf_prefix,
               const float* ox, const float* oy, const float* oz, const float* dx, const float* dy, const float* dz,
               const int* k0a, const int* k1a, int kmin, int kmax, float dt, float cutoff, float* r_out,
               float* g_out, float* b_out, float* a_out) {
  const CuVolume vol = *volp;
  const CuStyle st = *stp;
  const int nx = vol.dims.x, ny = vol.dims.y, nz = vol.dims.z;
  __global const ushort* vox = voxels + vol.voxel_offset;
  __global const ushort2* brk = bricks + vol.brick_offset;
  __global const float* tfe = (__global const float*)(tf + step_tf_offset);  // step-corrected table
  __global const float* pre = tf_prefix + (st.tf_offset / CU_TF_ENTRIES) * (CU_TF_ENTRIES + 1);
  const int bnx = vol.brick_dims.x, bny = vol.brick_dims.y;
  const realv vox_x = LOADF(ox), vox_y = LOADF(oy), vox_z = LOADF(oz);
  const realv dir_x = LOADF(dx), dir_y = LOADF(dy), dir_z = LOADF(dz);
  const intv k0v = LOADI(k0a), k1v = LOADI(k1a);
  const realv hi_x = (realv)(float)(nx - 1), hi_y = (realv)(float)(ny - 1), hi_z = (realv)(float)(nz - 1);
  const float tf_scale = st.tf_hi > st.tf_lo ? (float)(CU_TF_ENTRIES - 1) / (st.tf_hi - st.tf_lo) : 0.0f;

  realv ar = (realv)0.0f, ag = (realv)0.0f, ab = (realv)0.0f, aa = (realv)0.0f;
  int k_same = kmin - 1;
  for (int k = kmin; k <= kmax;) {
    const intv alive = (k0v <= (intv)k) & ((intv)k <= k1v) & (aa < cutoff);
    if (!ANY(alive) && k >= hmax_i(k0v)) break;  // every lane done
    const realv t = (realv)((float)k * dt);
    const realv px = vox_x + dir_x * t, py = vox_y + dir_y * t, pz = vox_z + dir_z * t;
    const realv qx = clamp(px, (realv)0.0f, hi_x), qy = clamp(py, (realv)0.0f, hi_y), qz = clamp(pz, (realv)0.0f, hi_z);
    const realv fx = floor(qx), fy = floor(qy), fz = floor(qz);
    const intv ix = TO_INT(fx), iy = TO_INT(fy), iz = TO_INT(fz);
#if BRICK_SKIP
    if (k > k_same) {
      const intv bx = ix >> CU_BRICK_SHIFT, by = iy >> CU_BRICK_SHIFT, bz = iz >> CU_BRICK_SHIFT;
      const intv bi = bx + bnx * (by + bny * bz);
#define BRICK_LO(i) (float)brk[i].x
#define BRICK_HI(i) (float)brk[i].y
      const realv lo = vol.value_offset + vol.value_scale * GATHERF(BRICK_LO, bi);
      const realv hi = vol.value_offset + vol.value_scale * GATHERF(BRICK_HI, bi);
      // Entries whose interpolation reaches [lo, hi] (tf_transparent in closeups.cl).
      const intv ea = TO_INT(clamp((lo - st.tf_lo) * tf_scale, (realv)0.0f, (realv)(float)(CU_TF_ENTRIES - 1)));
      const intv eb = min(TO_INT(clamp((hi - st.tf_lo) * tf_scale, (realv)0.0f, (realv)(float)(CU_TF_ENTRIES - 1))) + 1,
                          (intv)(CU_TF_ENTRIES - 1));
#define PREFIX(i) pre[i]
      const intv skip = (GATHERF(PREFIX, eb + 1) - GATHERF(PREFIX, ea) == 0.0f) | (!alive);
      const int kn = packet_brick_exit(px, py, pz, dir_x, dir_y, dir_z, bx, by, bz, alive, k0v, k, dt, kmax);
      if (ALL(skip)) {
        k = max(k + 1, kn);
        continue;
      }
      k_same = kn;
    }
#endif
    const realv value = vol.value_offset + vol.value_scale * packet_trilinear(vox, bnx, bny, ix, iy, iz, qx - fx, qy - fy, qz - fz);
    const realv x = clamp((value - st.tf_lo) * tf_scale, (realv)0.0f, (realv)(float)(CU_TF_ENTRIES - 1));
    const intv e0 = min(TO_INT(x), (intv)(CU_TF_ENTRIES - 2));
    const realv w = x - TO_REAL(e0);
    const intv e4 = e0 * 4;
#define TF_R(i) tfe[i]
#define TF_G(i) tfe[(i) + 1]
#define TF_B(i) tfe[(i) + 2]
#define TF_A(i) tfe[(i) + 3]
    const realv cr = mix(GATHERF(TF_R, e4), GATHERF(TF_R, e4 + 4), w);
    const realv cg = mix(GATHERF(TF_G, e4), GATHERF(TF_G, e4 + 4), w);
    const realv cb = mix(GATHERF(TF_B, e4), GATHERF(TF_B, e4 + 4), w);
    const realv a = mix(GATHERF(TF_A, e4), GATHERF(TF_A, e4 + 4), w);  // already corrected for dt
    const realv keep = select((realv)0.0f, (1.0f - aa) * a, alive);
    ar += keep * cr;
    ag += keep * cg;
    ab += keep * cb;
    aa += keep;
    ++k;
  }
  STOREF(ar, r_out);
  STOREF(ag, g_out);
  STOREF(ab, b_out);
  STOREF(aa, a_out);
}

#endif
