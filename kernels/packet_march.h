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
#include "shared/classify.h"
#include "shared/lut.h"
#include "shared/value_colour.h"
#include "shared/shading.h"

#include "shared/packet.h"
#include "shared/stats.h"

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

// The shared per-sample maths (kernels/shared/*_lanes.h, shared/lanes.h)
// at the packet's width, named packet_f: packet_window_unit,
// packet_lut_channels, packet_tf_coord, packet_opacity_of_depth,
// packet_pet_modulated_depth, packet_grid_index, packet_bricked_offset,
// packet_index_inside, and the shading model (packet_light_sample,
// packet_gradient_opacity_factor, packet_ghost_factor,
// packet_scale_extinction, packet_iso_shade, ...). At PACKET=1 they are the
// scalar functions over again.
#include "shared/lane_forget.h"
#define CU_LANE_REAL realv
#define CU_LANE_INT intv
#define CU_LANE_FN(name) packet_##name
#define CU_LANE_TO_REAL(i) TO_REAL(i)
#define CU_LANE_TO_INT(x) TO_INT(x)
#if PACKET > 1
#define CU_LANE_AS_INT(x) CU_CAT(as_int, PACKET)(x)
#define CU_LANE_AS_REAL(i) CU_CAT(as_float, PACKET)(i)
#else
#define CU_LANE_AS_INT(x) as_int(x)
#define CU_LANE_AS_REAL(i) as_float(i)
#endif
#include "shared/lut_lanes.h"
#include "shared/classify_lanes.h"
#include "shared/sampling_lanes.h"
#include "shared/shading_lanes.h"
#include "shared/lane_scalar.h"
#define PAIR_AT(i) (*(__global const uint*)(vox + (i)))

#if CU_STATS
// Sample counting (shared/stats.h), per lane through arrays: it runs only in
// the statistics build, so it need not be fast.
// Lanes set in mask m (in the vector form: -1 where set; scalar: non-zero).
int cu_lanes(intv m) {
  int a[LANES];
  STOREI(select((intv)0, (intv)1, m), a);
  int n = 0;
  for (int l = 0; l < LANES; ++l) n += a[l];
  return n;
}
// Samples in [k, k_next) of the ranges [k0, k1] of the lanes in m: what a
// packet skips when it jumps from k to k_next.
int cu_skipped(intv m, int k, int k_next, intv k0v, intv k1v) {
  int on[LANES], k0[LANES], k1[LANES];
  STOREI(select((intv)0, (intv)1, m), on);
  STOREI(k0v, k0);
  STOREI(k1v, k1);
  int n = 0;
  for (int l = 0; l < LANES; ++l)
    if (on[l]) n += max(0, min(k_next - 1, k1[l]) - max(k, k0[l]) + 1);
  return n;
}
// The rays of a packet with samples, and their samples.
void cu_count_rays(const int* k0a, const int* k1a, CuCounts* cu_counts) {
  for (int l = 0; l < LANES; ++l)
    if (k0a[l] <= k1a[l]) {
      CU_COUNT(CU_STAT_RAYS, 1);
      CU_COUNT(CU_STAT_TOTAL, k1a[l] - k0a[l] + 1);
    }
}
#define CU_COUNT_RAYS(k0a, k1a) cu_count_rays(k0a, k1a, cu_counts)
#define CU_COUNT_TAKEN(m) CU_COUNT(CU_STAT_TAKEN, cu_lanes(m))
#define CU_COUNT_SKIP(m, k, k_next, k0v, k1v) CU_COUNT(CU_STAT_BRICK, cu_skipped(m, k, k_next, k0v, k1v))
#else
#define CU_COUNT_RAYS(k0a, k1a) ((void)0)
#define CU_COUNT_TAKEN(m) ((void)0)
#define CU_COUNT_SKIP(m, k, k_next, k0v, k1v) ((void)0)
#endif



// The packet's next lattice index after leaving the cells of edge `cell`
// voxels it is in ((bx, by, bz): each lane's cell): the last sample before
// the nearest cell exit over the active lanes (one back to absorb rounding
// at the boundary); lanes that have not started stop it at their first
// sample.
int packet_cell_exit(realv px, realv py, realv pz, realv dir_x, realv dir_y, realv dir_z, intv bx, intv by, intv bz,
                     int cell, intv active, intv k0v, int k, float dt, int kmax) {
  const realv ex = select(select((TO_REAL(bx * cell) - px) / dir_x, (TO_REAL((bx + 1) * cell) - px) / dir_x,
                                 dir_x > 0.0f),
                          (realv)INFINITY, dir_x == 0.0f);
  const realv ey = select(select((TO_REAL(by * cell) - py) / dir_y, (TO_REAL((by + 1) * cell) - py) / dir_y,
                                 dir_y > 0.0f),
                          (realv)INFINITY, dir_y == 0.0f);
  const realv ez = select(select((TO_REAL(bz * cell) - pz) / dir_z, (TO_REAL((bz + 1) * cell) - pz) / dir_z,
                                 dir_z > 0.0f),
                          (realv)INFINITY, dir_z == 0.0f);
  const realv t = (realv)((float)k * dt);
  const realv ex_t = select(select((realv)INFINITY, TO_REAL(k0v) * dt, (intv)k < k0v), t + fmin(ex, fmin(ey, ez)), active);
  return lattice_before_exit(hmin(ex_t), dt, kmax);
}

// ... of the bricks it is in.
int packet_brick_exit(realv px, realv py, realv pz, realv dir_x, realv dir_y, realv dir_z, intv bx, intv by,
                      intv bz, intv active, intv k0v, int k, float dt, int kmax) {
  return packet_cell_exit(px, py, pz, dir_x, dir_y, dir_z, bx, by, bz, CU_BRICK, active, k0v, k, dt, kmax);
}

// Lane l's lattice range over its chord [t0, t1] (empty unless `hit`), and
// the packet's span [kmin, kmax] widened over the lanes that have samples.
void packet_lane_range(int l, bool hit, float t0, float t1, float dt, int* k0a, int* k1a, int* kmin, int* kmax) {
  // An empty range lies before every lattice index, so the lane neither
  // holds the packet at its start (packet_brick_exit) nor delays its end.
  int k0 = -CU_NO_SAMPLE, k1 = -CU_NO_SAMPLE - 1;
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

// The eight corners (stored units) of each lane's trilinear cell.
typedef struct {
  realv v000, v100, v010, v110, v001, v101, v011, v111;  // vXYZ: corner (ix + X, iy + Y, iz + Z)
} CellCorners;

// The cells at integer corners (ix, iy, iz), from the bricked layout
// (shared/sampling.h): the corners sit at fixed offsets in one
// CU_BRICK_STORED^3 brick.
CellCorners packet_corners_at(__global const ushort* vox, int bnx, int bny, intv ix, intv iy, intv iz) {
  const intv b0 = packet_bricked_offset(ix, iy, iz, bnx, bny);
  const int dy1 = CU_BRICK_STORED, dz1 = CU_BRICK_STORED * CU_BRICK_STORED;
  CellCorners c;
#if VOXEL_PAIRS && PACKET > 1
  // CPU path: each 32-bit load fetches a voxel and its x-neighbour, and
  // PACKET of them form one vector gather. Unaligned 32-bit loads are fine
  // on CPUs but not portable OpenCL, hence the define. The pool has a spare
  // element at its end, so b + 1 is always readable.
  const uintv q00 = GATHER(uintv, PAIR_AT, b0), q10 = GATHER(uintv, PAIR_AT, b0 + dy1),
              q01 = GATHER(uintv, PAIR_AT, b0 + dz1), q11 = GATHER(uintv, PAIR_AT, b0 + dz1 + dy1);
  c.v000 = TO_REAL_U(q00 & 0xffffu), c.v100 = TO_REAL_U(q00 >> 16);
  c.v010 = TO_REAL_U(q10 & 0xffffu), c.v110 = TO_REAL_U(q10 >> 16);
  c.v001 = TO_REAL_U(q01 & 0xffffu), c.v101 = TO_REAL_U(q01 >> 16);
  c.v011 = TO_REAL_U(q11 & 0xffffu), c.v111 = TO_REAL_U(q11 >> 16);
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
  c.v000 = LOADF(c000), c.v100 = LOADF(c100), c.v010 = LOADF(c010), c.v110 = LOADF(c110);
  c.v001 = LOADF(c001), c.v101 = LOADF(c101), c.v011 = LOADF(c011), c.v111 = LOADF(c111);
#endif
  return c;
}

// The trilinear interpolation in cell c at weights (wx, wy, wz).
realv packet_corners_value(const CellCorners* c, realv wx, realv wy, realv wz) {
  const realv e00 = mix(c->v000, c->v100, wx), e10 = mix(c->v010, c->v110, wx);
  const realv e01 = mix(c->v001, c->v101, wx), e11 = mix(c->v011, c->v111, wx);
  return mix(mix(e00, e10, wy), mix(e01, e11, wy), wz);
}

// Trilinear sample (stored units) of the cells at integer corners
// (ix, iy, iz) with weights (wx, wy, wz).
realv packet_trilinear(__global const ushort* vox, int bnx, int bny, intv ix, intv iy, intv iz, realv wx, realv wy,
                       realv wz) {
  const CellCorners c = packet_corners_at(vox, bnx, bny, ix, iy, iz);
  return packet_corners_value(&c, wx, wy, wz);
}

// One volume of a packet march: its voxels and bricks, and the packet's rays
// in its own index space (origins per lane, the direction is the closeup's).
typedef struct {
  __global const ushort* vox;
  __global const ushort2* brk;
  int bnx, bny;
  int nx, ny, nz;  // voxels per axis
  float value_offset, value_scale;
  realv ox, oy, oz, dx, dy, dz;
  realv hx, hy, hz;  // the last index per axis: samples clamp to the edge voxels
  __global const ushort2* coarse;  // the coarse cells' min/max (shared/bricks.h); has_coarse: present
  int has_coarse, cnx, cny;
} PacketVolume;

PacketVolume packet_volume(const CuVolume* vol, __global const ushort* voxels, __global const ushort2* bricks,
                           const float* ox, const float* oy, const float* oz, const float* dx, const float* dy,
                           const float* dz) {
  PacketVolume v;
  v.vox = voxels + vol->voxel_offset;
  v.brk = bricks + vol->brick_offset;
  v.bnx = vol->brick_dims.x;
  v.bny = vol->brick_dims.y;
  v.nx = vol->dims.x, v.ny = vol->dims.y, v.nz = vol->dims.z;
  v.value_offset = vol->value_offset;
  v.value_scale = vol->value_scale;
  v.ox = LOADF(ox), v.oy = LOADF(oy), v.oz = LOADF(oz);
  v.dx = LOADF(dx), v.dy = LOADF(dy), v.dz = LOADF(dz);
  v.hx = (realv)(float)(vol->dims.x - 1), v.hy = (realv)(float)(vol->dims.y - 1), v.hz = (realv)(float)(vol->dims.z - 1);
  v.has_coarse = vol->coarse_offset != CU_NO_COARSE;
  v.coarse = bricks + (v.has_coarse ? vol->coarse_offset : 0u);
  v.cnx = (v.bnx + (1 << CU_COARSE_SHIFT) - 1) >> CU_COARSE_SHIFT;
  v.cny = (v.bny + (1 << CU_COARSE_SHIFT) - 1) >> CU_COARSE_SHIFT;
  return v;
}

// A packet sample in one volume: the index point p, its cell (clamped to the
// volume: samples clamp to the edge voxels) and the weights in it.
typedef struct {
  realv px, py, pz;
  intv ix, iy, iz;
  realv wx, wy, wz;
} PacketSample;

// The packet's sample at index points (x, y, z), one per lane.
PacketSample packet_point_sample(const PacketVolume* v, realv x, realv y, realv z) {
  PacketSample s;
  s.px = x, s.py = y, s.pz = z;
  const realv qx = clamp(x, (realv)0.0f, v->hx), qy = clamp(y, (realv)0.0f, v->hy), qz = clamp(z, (realv)0.0f, v->hz);
  const realv fx = floor(qx), fy = floor(qy), fz = floor(qz);
  s.ix = TO_INT(fx), s.iy = TO_INT(fy), s.iz = TO_INT(fz);
  s.wx = qx - fx, s.wy = qy - fy, s.wz = qz - fz;
  return s;
}

// ... and at ray parameter t along each lane's ray.
PacketSample packet_sample(const PacketVolume* v, realv t) {
  return packet_point_sample(v, v->ox + v->dx * t, v->oy + v->dy * t, v->oz + v->dz * t);
}

// The sample's cell.
CellCorners packet_sample_corners(const PacketVolume* v, const PacketSample* s) {
  return packet_corners_at(v->vox, v->bnx, v->bny, s->ix, s->iy, s->iz);
}

// Physical value of the sample in its cell c.
realv packet_corners_physical(const PacketVolume* v, const PacketSample* s, const CellCorners* c) {
  return v->value_offset + v->value_scale * packet_corners_value(c, s->wx, s->wy, s->wz);
}

// Physical value of the sample.
realv packet_value(const PacketVolume* v, const PacketSample* s) {
  const CellCorners c = packet_sample_corners(v, s);
  return packet_corners_physical(v, s, &c);
}

// Lanes whose sample lies in the volume's index box (index_inside in
// shared/sampling_lanes.h): elsewhere the volume is absent.
intv packet_present(const PacketVolume* v, const PacketSample* s) {
  return packet_index_inside(s->px, s->py, s->pz, v->nx, v->ny, v->nz);
}

// The sample's brick: its physical min and max, and the packet's next
// lattice index after leaving it (packet_brick_exit).
int packet_brick(const PacketVolume* v, const PacketSample* s, intv active, intv k0v, int k, float dt, int kmax,
                 realv* lo, realv* hi) {
  const intv bx = s->ix >> CU_BRICK_SHIFT, by = s->iy >> CU_BRICK_SHIFT, bz = s->iz >> CU_BRICK_SHIFT;
  const intv bi = packet_grid_index(bx, by, bz, v->bnx, v->bny);
  __global const ushort2* brk = v->brk;
#define BRICK_LO(i) (float)brk[i].x
#define BRICK_HI(i) (float)brk[i].y
  *lo = v->value_offset + v->value_scale * GATHERF(BRICK_LO, bi);
  *hi = v->value_offset + v->value_scale * GATHERF(BRICK_HI, bi);
  return packet_brick_exit(s->px, s->py, s->pz, v->dx, v->dy, v->dz, bx, by, bz, active, k0v, k, dt, kmax);
}

// True per lane where the style's TF is fully transparent over [lo, hi]
// (the prefix count of non-transparent entries does not grow across the
// entries whose interpolation reaches it). Each table has CU_TF_ENTRIES + 1
// prefix counts: prefix[i] counts the entries before i with non-zero
// opacity.
intv packet_tf_transparent(__global const float* tf_prefix, const CuStyle* st, realv lo, realv hi) {
  __global const float* pre = tf_prefix + (st->tf_offset / CU_TF_ENTRIES) * (CU_TF_ENTRIES + 1);
  const intv ea = TO_INT(packet_tf_coord(lo, st->tf_lo, st->tf_hi));
  const intv eb = min(TO_INT(packet_tf_coord(hi, st->tf_lo, st->tf_hi)) + 1, (intv)(CU_TF_ENTRIES - 1));
#define PREFIX(i) pre[i]
  return GATHERF(PREFIX, eb + 1) - GATHERF(PREFIX, ea) == 0.0f;
}

// The physical range [lo, hi] of each lane's cell c: its corners' min and
// max, which bound the trilinear interpolant anywhere in the cell.
void packet_cell_range(const PacketVolume* v, const CellCorners* c, realv* lo, realv* hi) {
  const realv mn = fmin(fmin(fmin(c->v000, c->v100), fmin(c->v010, c->v110)),
                        fmin(fmin(c->v001, c->v101), fmin(c->v011, c->v111)));
  const realv mx = fmax(fmax(fmax(c->v000, c->v100), fmax(c->v010, c->v110)),
                        fmax(fmax(c->v001, c->v101), fmax(c->v011, c->v111)));
  const realv a = v->value_offset + v->value_scale * mn, b = v->value_offset + v->value_scale * mx;
  *lo = fmin(a, b);
  *hi = fmax(a, b);
}

// The adaptive step's measure (shared/classify.h) per lane: how much the
// premultiplied colour or opacity of the step table at `offset` can change
// over the values [lo, hi] (its variation prefix, one table after the
// style tables' prefix counts: host/gpu/closeup_pass.cpp).
realv packet_tf_variation(__global const float* tf_prefix, int offset, const CuStyle* st, realv lo, realv hi) {
  __global const float* var = tf_prefix + (offset / CU_TF_ENTRIES) * (CU_TF_ENTRIES + 1);
  const intv ea = TO_INT(packet_tf_coord(lo, st->tf_lo, st->tf_hi));
  const intv eb = min(TO_INT(packet_tf_coord(hi, st->tf_lo, st->tf_hi)) + 1, (intv)CU_TF_ENTRIES);
#define VARIATION(i) var[i]
  return GATHERF(VARIATION, eb) - GATHERF(VARIATION, ea);
}

// The TF table at `offset` (opacity per mm, or a copy corrected for the
// closeup's step) at each lane's value: straight rgb and opacity.
void packet_tf(__global const float4* tf, int offset, const CuStyle* st, realv value, realv* r, realv* g, realv* b,
               realv* a) {
  __global const float* tfe = (__global const float*)(tf + offset);
  const realv x = packet_tf_coord(value, st->tf_lo, st->tf_hi);
  const intv e0 = min(TO_INT(x), (intv)(CU_TF_ENTRIES - 2));
  const realv w = x - TO_REAL(e0);
  const intv e4 = e0 * 4;
#define TF_R(i) tfe[i]
#define TF_G(i) tfe[(i) + 1]
#define TF_B(i) tfe[(i) + 2]
#define TF_A(i) tfe[(i) + 3]
  *r = mix(GATHERF(TF_R, e4), GATHERF(TF_R, e4 + 4), w);
  *g = mix(GATHERF(TF_G, e4), GATHERF(TF_G, e4 + 4), w);
  *b = mix(GATHERF(TF_B, e4), GATHERF(TF_B, e4 + 4), w);
  *a = mix(GATHERF(TF_A, e4), GATHERF(TF_A, e4 + 4), w);
}

// Lanes still compositing at lattice index k: inside their range and below
// the opacity cutoff (early ray termination per lane).
intv packet_alive(intv k0v, intv k1v, int k, realv aa, float cutoff) {
  return (k0v <= (intv)k) & ((intv)k <= k1v) & (aa < cutoff);
}

// MIP of LANES rays through one volume. Per lane: index-space origin
// (ox, oy, oz) and direction (dx, dy, dz), lattice range [k0a, k1a] (empty
// when k0a > k1a); kmin/kmax span the non-empty ranges. Returns per lane the
// max in stored units (-inf when no sample) and its lattice index
// (CU_NO_SAMPLE when none). Bricks whose max (with apron) cannot raise the
// running max, or lies at or below skip_floor, are skipped for the whole
// packet, so skipping never changes a result above the floor. With
// BRICK_SKIP, a lane also stops once its max reaches done_at (a colour
// window's top: nothing ahead can change its colour; the volume's own max:
// nothing ahead can raise it), and the packet once every lane has.
void mip_march_until(const CuVolume* volp, __global const ushort* voxels, __global const ushort2* bricks,
                     const float* ox, const float* oy, const float* oz, const float* dx, const float* dy,
                     const float* dz, const int* k0a, const int* k1a, int kmin, int kmax, float dt, float skip_floor,
                     float done_at, float* vmax_out, int* kbest_out CU_STATS_PARAM) {
  const PacketVolume v = packet_volume(volp, voxels, bricks, ox, oy, oz, dx, dy, dz);
  const intv k0v = LOADI(k0a), k1v = LOADI(k1a);
  CU_COUNT_RAYS(k0a, k1a);

  realv vmax = (realv)(-INFINITY);
  intv kbest = (intv)(CU_NO_SAMPLE);
  // Samples up to k_same lie in bricks already found not skippable: the
  // brick test runs once per brick crossing of the packet, not per sample;
  // likewise the coarse cells up to k_coarse.
  int k_same = kmin - 1, k_coarse = kmin - 1;
  for (int k = kmin; k <= kmax;) {
#if BRICK_SKIP
    const intv active = (k0v <= (intv)k) & ((intv)k <= k1v) & (vmax < done_at);
    if (!ANY(active) && k >= hmax_i(k0v)) break;  // every lane done
#else
    const intv active = (k0v <= (intv)k) & ((intv)k <= k1v);
#endif
    const PacketSample s = packet_sample(&v, (realv)((float)k * dt));
#if BRICK_SKIP
    if (k > k_same) {
      // Brick test for the whole packet, in stored units.
      const intv bx = s.ix >> CU_BRICK_SHIFT, by = s.iy >> CU_BRICK_SHIFT, bz = s.iz >> CU_BRICK_SHIFT;
      __global const ushort2* brk = v.brk;
#define BRICK_MAX(i) (float)brk[i].y
      const realv threshold = fmax(vmax, (realv)skip_floor);
      CU_COUNT(CU_STAT_LOOKUPS, 1);
      if (v.has_coarse && k > k_coarse) {
        // The coarse cell first, once per coarse cell crossing: where it
        // cannot raise the max, the packet leaves all its bricks in one step.
        const intv cx = bx >> CU_COARSE_SHIFT, cy = by >> CU_COARSE_SHIFT, cz = bz >> CU_COARSE_SHIFT;
        __global const ushort2* crs = v.coarse;
#define COARSE_MAX(i) (float)crs[i].y
        const realv coarse_max = GATHERF(COARSE_MAX, packet_grid_index(cx, cy, cz, v.cnx, v.cny));
        const int kc = packet_cell_exit(s.px, s.py, s.pz, v.dx, v.dy, v.dz, cx, cy, cz, CU_BRICK << CU_COARSE_SHIFT,
                                        active, k0v, k, dt, kmax);
        if (ALL((coarse_max <= threshold) | (!active))) {
          CU_COUNT_SKIP(active, k, max(k + 1, kc), k0v, k1v);
          k = max(k + 1, kc);
          continue;
        }
        k_coarse = kc;
      }
      const realv brick_max = GATHERF(BRICK_MAX, packet_grid_index(bx, by, bz, v.bnx, v.bny));
      const intv skip = (brick_max <= threshold) | (!active);
      const int kn = packet_brick_exit(s.px, s.py, s.pz, v.dx, v.dy, v.dz, bx, by, bz, active, k0v, k, dt, kmax);
      if (ALL(skip)) {
        CU_COUNT_SKIP(active, k, max(k + 1, kn), k0v, k1v);
        k = max(k + 1, kn);  // at least one step: no stall
        continue;
      }
      k_same = kn;
    }
#endif

    const realv val = packet_trilinear(v.vox, v.bnx, v.bny, s.ix, s.iy, s.iz, s.wx, s.wy, s.wz);
    CU_COUNT_TAKEN(active);

    const intv better = active & (val > vmax);
    vmax = select(vmax, val, better);
    kbest = select(kbest, (intv)k, better);
    ++k;
  }

  STOREF(vmax, vmax_out);
  STOREI(kbest, kbest_out);
}

// The 24 voxels beyond a cell that its central differences need (stored
// units), per lane: x[0..3] the column ix - 1 at rows (iy, iy + 1) x slices
// (iz, iz + 1), x[4..7] the column ix + 2; y the rows iy - 1 and iy + 2 at
// columns (ix, ix + 1) x slices; z the slices iz - 1 and iz + 2 at columns
// x rows. Clamped to the volume, as the field is.
typedef struct {
  float x[8][LANES], y[8][LANES], z[8][LANES];
} GradientStencil;

// Loads the stencil of each lane's cell, one lane at a time: PoCL makes
// tighter code of scalar loads into per-lane arrays than of vector gathers
// (measured: bench/README.md "Shading against unshaded"), and the y and z
// neighbours come two at a time (x-neighbours, one 32-bit load where
// VOXEL_PAIRS allows).
void gradient_stencil_load(const PacketVolume* v, const PacketSample* s, GradientStencil* g) {
  const int dy1 = CU_BRICK_STORED, dz1 = CU_BRICK_STORED * CU_BRICK_STORED;
  const intv xm = max(s->ix - 1, (intv)0), xp = min(s->ix + 2, (intv)(v->nx - 1));
  const intv ym = max(s->iy - 1, (intv)0), yp = min(s->iy + 2, (intv)(v->ny - 1));
  const intv zm = max(s->iz - 1, (intv)0), zp = min(s->iz + 2, (intv)(v->nz - 1));
  int oxm[LANES], oxp[LANES], oym[LANES], oyp[LANES], ozm[LANES], ozp[LANES];
  STOREI(packet_bricked_offset(xm, s->iy, s->iz, v->bnx, v->bny), oxm);
  STOREI(packet_bricked_offset(xp, s->iy, s->iz, v->bnx, v->bny), oxp);
  STOREI(packet_bricked_offset(s->ix, ym, s->iz, v->bnx, v->bny), oym);
  STOREI(packet_bricked_offset(s->ix, yp, s->iz, v->bnx, v->bny), oyp);
  STOREI(packet_bricked_offset(s->ix, s->iy, zm, v->bnx, v->bny), ozm);
  STOREI(packet_bricked_offset(s->ix, s->iy, zp, v->bnx, v->bny), ozp);
  __global const ushort* vox = v->vox;
#if VOXEL_PAIRS && PACKET > 1
#define STENCIL_PAIR(q, d, l, i)                          \
  {                                                       \
    const uint pair = *(__global const uint*)(vox + (i)); \
    q[d][l] = (float)(pair & 0xffffu);                    \
    q[(d) + 1][l] = (float)(pair >> 16);                  \
  }
#else
#define STENCIL_PAIR(q, d, l, i)         \
  {                                      \
    q[d][l] = (float)vox[i];             \
    q[(d) + 1][l] = (float)vox[(i) + 1]; \
  }
#endif
  for (int l = 0; l < LANES; ++l) {
    g->x[0][l] = (float)vox[oxm[l]], g->x[1][l] = (float)vox[oxm[l] + dy1];
    g->x[2][l] = (float)vox[oxm[l] + dz1], g->x[3][l] = (float)vox[oxm[l] + dy1 + dz1];
    g->x[4][l] = (float)vox[oxp[l]], g->x[5][l] = (float)vox[oxp[l] + dy1];
    g->x[6][l] = (float)vox[oxp[l] + dz1], g->x[7][l] = (float)vox[oxp[l] + dy1 + dz1];
    STENCIL_PAIR(g->y, 0, l, oym[l])
    STENCIL_PAIR(g->y, 2, l, oym[l] + dz1)
    STENCIL_PAIR(g->y, 4, l, oyp[l])
    STENCIL_PAIR(g->y, 6, l, oyp[l] + dz1)
    STENCIL_PAIR(g->z, 0, l, ozm[l])
    STENCIL_PAIR(g->z, 2, l, ozm[l] + dy1)
    STENCIL_PAIR(g->z, 4, l, ozp[l])
    STENCIL_PAIR(g->z, 6, l, ozp[l] + dy1)
  }
}

// World gradient (per mm) of the field at each lane's sample s in its cell
// c: central differences of +-1 voxel along the index axes, mapped by the
// transpose of world_to_index (shared/shading.h). A difference along an
// axis needs the cell's two faces across it, which the sample already
// holds, and the voxels one beyond each (clamped to the volume, as the
// field is), so the three take 24 more voxels (GradientStencil), not six
// trilinear samples' 48: f(p + e) - f(p - e) per corner of the face, then
// interpolated over the face.
void packet_gradient(const PacketVolume* v, const CuVolume* vol, const PacketSample* s, const CellCorners* c,
                     realv* gx, realv* gy, realv* gz) {
  GradientStencil stencil;
  GradientStencil* g = &stencil;
  gradient_stencil_load(v, s, g);
  const realv wx = s->wx, wy = s->wy, wz = s->wz;
  // x: columns ix - 1 (m) and ix + 2 (p) at rows (iy, iy + 1) and slices (iz, iz + 1).
  realv m00 = LOADF(g->x[0]), m10 = LOADF(g->x[1]), m01 = LOADF(g->x[2]), m11 = LOADF(g->x[3]);
  realv p00 = LOADF(g->x[4]), p10 = LOADF(g->x[5]), p01 = LOADF(g->x[6]), p11 = LOADF(g->x[7]);
  const realv ix = mix(mix(mix(c->v100, p00, wx) - mix(m00, c->v000, wx), mix(c->v110, p10, wx) - mix(m10, c->v010, wx), wy),
                       mix(mix(c->v101, p01, wx) - mix(m01, c->v001, wx), mix(c->v111, p11, wx) - mix(m11, c->v011, wx), wy),
                       wz);
  // y: rows iy - 1 and iy + 2 at columns (ix, ix + 1) and slices (iz, iz + 1).
  m00 = LOADF(g->y[0]), m10 = LOADF(g->y[1]), m01 = LOADF(g->y[2]), m11 = LOADF(g->y[3]);
  p00 = LOADF(g->y[4]), p10 = LOADF(g->y[5]), p01 = LOADF(g->y[6]), p11 = LOADF(g->y[7]);
  const realv iy = mix(mix(mix(c->v010, p00, wy) - mix(m00, c->v000, wy), mix(c->v110, p10, wy) - mix(m10, c->v100, wy), wx),
                       mix(mix(c->v011, p01, wy) - mix(m01, c->v001, wy), mix(c->v111, p11, wy) - mix(m11, c->v101, wy), wx),
                       wz);
  // z: slices iz - 1 and iz + 2 at columns (ix, ix + 1) and rows (iy, iy + 1).
  m00 = LOADF(g->z[0]), m10 = LOADF(g->z[1]), m01 = LOADF(g->z[2]), m11 = LOADF(g->z[3]);
  p00 = LOADF(g->z[4]), p10 = LOADF(g->z[5]), p01 = LOADF(g->z[6]), p11 = LOADF(g->z[7]);
  const realv iz = mix(mix(mix(c->v001, p00, wz) - mix(m00, c->v000, wz), mix(c->v101, p10, wz) - mix(m10, c->v100, wz), wx),
                       mix(mix(c->v011, p01, wz) - mix(m01, c->v010, wz), mix(c->v111, p11, wz) - mix(m11, c->v110, wz), wx),
                       wy);
  const float4 w0 = vol->world_to_index[0], w1 = vol->world_to_index[1], w2 = vol->world_to_index[2];
  const float k = 0.5f * v->value_scale;  // stored units to physical, and the central difference's 1 / 2
  *gx = k * (w0.x * ix + w1.x * iy + w2.x * iz);
  *gy = k * (w0.y * ix + w1.y * iy + w2.y * iz);
  *gz = k * (w0.z * ix + w1.z * iy + w2.z * iz);
}

// The step-corrected straight colour (r, g, b, a) of a sample of volume v
// at s (in its cell c) becomes its premultiplied colour, shaded by the gradient, its extinction modulated by the gradient's
// magnitude and, for ghosting's context (`ghost`), ghosted at squared
// distance d2 from the closeup's centre (shared/shading.h). The gradient is
// taken only for lanes at least CU_SHADE_MIN_OPACITY_PER_MM dt opaque (the
// others have none), and only when a lane in `live` is.
void packet_shade(const PacketVolume* v, const CuVolume* vol, const CuStyle* st, const PacketSample* s,
                  const CellCorners* c, float3 forward, intv live, bool ghost, float kappa, float falloff_mm,
                  realv d2, float dt, realv* r, realv* g,
                  realv* b, realv* a) {
  if ((ghost || style_needs_gradient(st)) && ANY(live & (*a > 0.0f))) {
    realv gx = (realv)0.0f, gy = (realv)0.0f, gz = (realv)0.0f;
    const intv bright = *a >= CU_SHADE_MIN_OPACITY_PER_MM * dt;  // lanes that take a gradient
    if (ANY(live & bright)) {
      packet_gradient(v, vol, s, c, &gx, &gy, &gz);
      gx = select((realv)0.0f, gx, bright);
      gy = select((realv)0.0f, gy, bright);
      gz = select((realv)0.0f, gz, bright);
    }
    const realv gl = sqrt(gx * gx + gy * gy + gz * gz);
    const realv ndv = packet_light_sample(st, gx, gy, gz, gl, forward, r, g, b);
    if (ghost || st->gradient_scale > 0.0f) {  // otherwise the factor is 1
      realv f = packet_gradient_opacity_factor(st, gl);
      if (ghost) f *= packet_ghost_factor(ndv, kappa, d2, falloff_mm);
      *a = packet_scale_extinction(*a, f);
    }
  }
  *r *= *a;
  *g *= *a;
  *b *= *a;
}

// Lanes m add the premultiplied sample (r, g, b, a) behind what they hold
// (ar, ag, ab, aa), front to back, up to the opacity `cutoff`: the ray ends
// where its accumulated opacity reaches the cutoff, so a sample that would
// cross it counts only for the part of its step before that point (the
// step's extinction taken as constant, that part adds its straight colour
// times the opacity left to the cutoff) and aa becomes exactly the cutoff
// (packet_end_ray then makes the ray opaque). Early termination then costs
// the same at every step, not up to a whole step's opacity behind the
// cutoff.
void packet_composite(intv m, realv r, realv g, realv b, realv a, float cutoff, realv* ar, realv* ag, realv* ab,
                      realv* aa) {
  const realv keep = select((realv)0.0f, 1.0f - *aa, m);
  const realv room = fmax(cutoff - *aa, (realv)0.0f), add = keep * a;
  const intv crossing = add > room;
  const realv f = select(keep, room / a, crossing);
  *ar += f * r;
  *ag += f * g;
  *ab += f * b;
  *aa = select(*aa + add, (realv)cutoff, crossing);
}

// A ray that reached the cutoff ends opaque: what lies behind the cutoff is
// taken to look like what it accumulated, its colour divided by the cutoff
// (an opaque sample shows exactly its colour, as without termination).
void packet_end_ray(float cutoff, realv* ar, realv* ag, realv* ab, realv* aa) {
  const intv ended = *aa >= cutoff;
  const realv k = select((realv)1.0f, (realv)(1.0f / cutoff), ended);
  *ar *= k;
  *ag *= k;
  *ab *= k;
  *aa = select(*aa, (realv)1.0f, ended);
}

// A lattice sample waiting for the adaptive step's test of the next one
// (shared/classify.h): premultiplied (r, g, b, a) of lattice index k - 1 for
// the lanes `on`; `varies`: its own cell varies fast; `fine`: its step is
// refined.
typedef struct {
  realv r, g, b, a;
  intv on, varies, fine;
} PendingSample;

void pending_clear(PendingSample* q) {
  q->r = q->g = q->b = q->a = (realv)0.0f;
  q->on = q->varies = q->fine = (intv)0;
}

// The lanes whose lattice sample's cell varies fast (shared/classify.h):
// m, where the variation exceeds `bound` (none when bound is 0).
intv packet_varies(intv m, realv variation, float bound) {
  return bound > 0.0f ? m & (variation > bound) : (intv)0;
}

// The lattice sample (r, g, b, a) of the lanes `on` becomes the pending
// sample q, once q's step has been told whether this sample's cell
// `varies` (q->fine |= varies) and settled: its step is refined where its
// own cell or the previous sample's varies.
void pending_take(PendingSample* q, intv on, intv varies, realv r, realv g, realv b, realv a) {
  q->fine = varies | q->varies;
  q->r = r, q->g = g, q->b = b, q->a = a, q->on = on, q->varies = varies;
}

// Each lane's chord: its lattice range [k0, k1] and the ends [t0, t1] of
// the stretch it integrates. With exact_ends (the adaptive step,
// shared/classify.h) the first and last samples stand for their steps
// clipped to the chord, [t0, (k0 + 1/2) dt] and [(k1 - 1/2) dt, t1], in
// place of whole steps, so the chord's ends (the sphere's surface, the
// volume's box) cost no error of up to half a step of what lies there.
typedef struct {
  intv k0, k1;
  realv t0, t1;
  bool exact_ends;
} PacketChords;

PacketChords packet_chords(const int* k0a, const int* k1a, const float* t0a, const float* t1a, bool exact_ends) {
  PacketChords ch;
  ch.k0 = LOADI(k0a), ch.k1 = LOADI(k1a);
  ch.t0 = LOADF(t0a), ch.t1 = LOADF(t1a);
  ch.exact_ends = exact_ends;
  return ch;
}

// Lattice sample k's step per lane: the stretch [a, b] it stands for and
// its length in steps (1 inside the chord).
realv packet_step_stretch(const PacketChords* ch, int k, float dt, realv* a, realv* b) {
  const realv kf = (realv)((float)k);
  *a = (kf - 0.5f) * dt;
  *b = (kf + 0.5f) * dt;
  if (!ch->exact_ends) return (realv)1.0f;
  const intv first = (intv)k == ch->k0, last = (intv)k == ch->k1;
  *a = select(*a, ch->t0, first);
  *b = select(*b, ch->t1, last);
  return select((realv)1.0f, (*b - *a) / dt, first | last);
}

// Sub-step j's midpoint in the stretch [a, b].
realv packet_sub_step_at(realv a, realv b, int j) {
  return a + (b - a) * ((float)(2 * j + 1) / (2.0f * CU_SUB_STEPS));
}

// The opacity a of a whole step of a TF table corrected for dt, over a
// step of `share` steps, or over one of its CU_SUB_STEPS sub-steps (`sub`).
realv packet_share_opacity(realv a, realv share, bool sub) {
  const realv as = packet_scale_extinction(a, share);
  return sub ? packet_sub_step_opacity(as) : as;
}

// One volume of DVR and what classifies it: its TF table at `offset`
// (opacity for a step of dt), the variation prefixes, the adaptive step's
// bound (0: the fixed step), the opacity at which a ray ends.
typedef struct {
  const PacketVolume* v;
  const CuVolume* volp;
  const CuStyle* st;
  __global const float4* tf;
  __global const float* tf_prefix;
  int offset;
  float bound, cutoff;
  float3 forward;
} DvrRays;

// One DVR sample at s, classified and shaded: premultiplied (r, g, b, a)
// over a step of `share` steps of dt, or over a sub-step of it (`sub`);
// for a lattice sample (!sub, with a bound) also the TF's variation over
// its cell.
void dvr_sample(const DvrRays* d, const PacketSample* s, float dt, realv share, bool sub, intv live,
                realv* variation, realv* r, realv* g, realv* b, realv* a) {
  const CellCorners c = packet_sample_corners(d->v, s);
  packet_tf(d->tf, d->offset, d->st, packet_corners_physical(d->v, s, &c), r, g, b, a);
  if (!sub && d->bound > 0.0f) {
    realv lo, hi;
    packet_cell_range(d->v, &c, &lo, &hi);
    *variation = packet_tf_variation(d->tf_prefix, d->offset, d->st, lo, hi);
  }
  *a = packet_share_opacity(*a, share, sub);
  packet_shade(d->v, d->volp, d->st, s, &c, d->forward, live, false, 0.0f, 1.0f, (realv)0.0f,
               sub ? dt / CU_SUB_STEPS : dt, r, g, b, a);
}

// DVR's pending sample q of lattice index kq joins the accumulation (ar,
// ag, ab, aa): as it is where q->fine is clear, else its step again at the
// midpoints of its CU_SUB_STEPS sub-steps (shared/classify.h). Only lanes
// that were alive at kq take it, up to the cutoff (packet_composite). The
// counters count lattice samples only.
void dvr_settle(const DvrRays* d, const PacketChords* ch, int kq, float dt, const PendingSample* q, realv* ar,
                realv* ag, realv* ab, realv* aa) {
  const intv fine = q->on & q->fine;
  if (ANY(fine)) {
    realv a0, b0;
    const realv share = packet_step_stretch(ch, kq, dt, &a0, &b0);
    for (int j = 0; j < CU_SUB_STEPS; ++j) {
      const PacketSample sj = packet_sample(d->v, packet_sub_step_at(a0, b0, j));
      realv r, g, b, a, unused;
      dvr_sample(d, &sj, dt, share, true, fine, &unused, &r, &g, &b, &a);
      packet_composite(fine, r, g, b, a, d->cutoff, ar, ag, ab, aa);
    }
  }
  packet_composite(q->on & (!fine), q->r, q->g, q->b, q->a, d->cutoff, ar, ag, ab, aa);
}

// Front-to-back emission-absorption of LANES rays through one volume
// classified by its TF (a table whose opacity is corrected for dt), with early
// termination at `cutoff` per lane and the packet ending when every lane has
// terminated. Bricks whose value range the TF maps to full transparency are
// skipped for the packet. Same inputs as mip_march_until, and the closeup's
// forward axis for shading (packet_shade), each lane's chord [t0a, t1a]
// and the adaptive step's bound (shared/classify.h; 0: the fixed step, whole
// steps at the chord's ends too); returns premultiplied rgba per lane.
void dvr_march(const CuVolume* volp, const CuStyle* stp, int step_tf_offset, __global const ushort* voxels,
               __global const ushort2* bricks, __global const float4* tf, __global const float* tf_prefix,
               const float* ox, const float* oy, const float* oz, const float* dx, const float* dy, const float* dz,
               const int* k0a, const int* k1a, const float* t0a, const float* t1a, int kmin, int kmax, float dt,
               float cutoff, float refine_bound, float3 forward, float* r_out, float* g_out, float* b_out,
               float* a_out CU_STATS_PARAM) {
  const CuStyle st = *stp;
  const PacketVolume v = packet_volume(volp, voxels, bricks, ox, oy, oz, dx, dy, dz);
  const DvrRays d = {&v, volp, &st, tf, tf_prefix, step_tf_offset, refine_bound, cutoff, forward};
  const PacketChords ch = packet_chords(k0a, k1a, t0a, t1a, refine_bound > 0.0f);
  const intv k0v = ch.k0, k1v = ch.k1;
  CU_COUNT_RAYS(k0a, k1a);

  realv ar = (realv)0.0f, ag = (realv)0.0f, ab = (realv)0.0f, aa = (realv)0.0f;
  PendingSample q;  // the previous lattice sample (index kq), composited once the next one has been tested
  pending_clear(&q);
  int k_same = kmin - 1, kq = kmin - 1;
  for (int k = kmin; k <= kmax;) {
    // Early termination where what is composited (all but the pending
    // sample) reaches the cutoff: exactly the cutoff at every width.
    const intv alive = packet_alive(k0v, k1v, k, aa, cutoff);
    if (!ANY(alive) && k >= hmax_i(k0v)) break;  // every lane done
    const PacketSample s = packet_sample(&v, (realv)((float)k * dt));
#if BRICK_SKIP
    if (k > k_same) {
      realv lo, hi;
      const int kn = packet_brick(&v, &s, alive, k0v, k, dt, kmax, &lo, &hi);
      if (ALL(packet_tf_transparent(tf_prefix, &st, lo, hi) | (!alive))) {
        // What is skipped is transparent: its cells vary by nothing.
        dvr_settle(&d, &ch, kq, dt, &q, &ar, &ag, &ab, &aa);
        pending_clear(&q);
        CU_COUNT_SKIP(alive, k, max(k + 1, kn), k0v, k1v);
        k = max(k + 1, kn);
        continue;
      }
      k_same = kn;
    }
#endif
    realv cr, cg, cb, a, variation = (realv)0.0f, ta, tb;
    dvr_sample(&d, &s, dt, packet_step_stretch(&ch, k, dt, &ta, &tb), false, alive, &variation, &cr, &cg, &cb, &a);
    CU_COUNT_TAKEN(alive);
    // A fast cell refines the steps of its sample and of both neighbours.
    const intv varies = packet_varies(alive, variation, refine_bound);
    q.fine |= varies;
    dvr_settle(&d, &ch, kq, dt, &q, &ar, &ag, &ab, &aa);
    pending_take(&q, alive, varies, cr, cg, cb, a);
    kq = k++;
  }
  dvr_settle(&d, &ch, kq, dt, &q, &ar, &ag, &ab, &aa);
  packet_end_ray(cutoff, &ar, &ag, &ab, &aa);
  STOREF(ar, r_out);
  STOREF(ag, g_out);
  STOREF(ab, b_out);
  STOREF(aa, a_out);
}

// The volume slots of PET-modulated CT: the first PET (pt, -1 when none)
// and the first other volume as the CT (ct, slot 0 when every one is PET).
void pet_ct_slots(int n, const CuStyle* st, int* ct, int* pt) {
  *ct = -1;
  *pt = -1;
  for (int j = 0; j < n; ++j) {
    if (st[j].modality == CU_MOD_PT && *pt < 0) *pt = j;
    else if (*ct < 0) *ct = j;
  }
  if (*ct < 0) *ct = 0;
}

// The rays of a multimodal closeup (multi_march) and what classifies them.
typedef struct {
  int style, n, ct, pt;  // pt, ct: PET-modulated CT's slots (pet_ct_slots)
  const CuVolume* vols;
  const CuStyle* sts;
  const int* step_tf;
  __global const float4* tf;
  __global const float* tf_prefix;
  const CuCloseup* cu;
  PacketVolume v[CU_MAX_CLOSEUP_VOLUMES];
  PacketChords ch;
  realv rho2;  // each lane's squared distance from the closeup's centre across the ray (mm^2)
} MultiRays;

// PET-modulated CT's sample at s (per volume slot) over a step of dt mm
// (shared/classify.h): premultiplied (r, g, b, a). The CT classified by its
// TF per mm, its extinction scaled by the PET's windowed uptake (none
// outside the PET's box) and integrated over the step; tinted by the PET's
// fused LUT; shaded by the CT's gradient, its extinction modulated by the
// gradient's magnitude. With `variation` (a lattice sample): a bound on
// how much the step's optical depth changes over the sample's cells
// (pet_ct_variation).
void pet_ct_sample(const MultiRays* m, const PacketSample* s, float dt, realv share, intv live, realv* variation,
                   realv* sr, realv* sg, realv* sb, realv* sa) {
  const int ct = m->ct, pt = m->pt;
  const CuStyle* sts = m->sts;
  realv cr, cg, cb, ca;
  const CellCorners c = packet_sample_corners(&m->v[ct], &s[ct]);
  packet_tf(m->tf, sts[ct].tf_offset, &sts[ct], packet_corners_physical(&m->v[ct], &s[ct], &c), &cr, &cg, &cb, &ca);
  realv u = (realv)1.0f, u_lo = (realv)1.0f, u_hi = (realv)1.0f;
  if (pt >= 0) {
    const CellCorners cp = packet_sample_corners(&m->v[pt], &s[pt]);
    const intv in = packet_present(&m->v[pt], &s[pt]);
    u = select((realv)0.0f,
               packet_window_unit(packet_corners_physical(&m->v[pt], &s[pt], &cp), sts[pt].window_lo, sts[pt].window_hi),
               in);
    if (variation) {
      realv lo, hi;
      packet_cell_range(&m->v[pt], &cp, &lo, &hi);
      u_lo = select((realv)0.0f, packet_window_unit(lo, sts[pt].window_lo, sts[pt].window_hi), in);
      u_hi = select((realv)0.0f, packet_window_unit(hi, sts[pt].window_lo, sts[pt].window_hi), in);
    }
  }
  if (variation) {
    realv lo, hi;
    packet_cell_range(&m->v[ct], &c, &lo, &hi);
    *variation = packet_pet_ct_variation(packet_tf_variation(m->tf_prefix, m->step_tf[ct], &sts[ct], lo, hi), ca, u_lo,
                                         u_hi, dt);
  }
  realv tau = packet_pet_modulated_depth(ca, u, dt) * share;
  realv lr, lg, lb;
  packet_lut_channels(sts[pt >= 0 ? pt : ct].fused_lut, u, &lr, &lg, &lb);
  *sr = mix(cr, lr, u);
  *sg = mix(cg, lg, u);
  *sb = mix(cb, lb, u);
  if (style_needs_gradient(&sts[ct]) && ANY(live & (tau > 0.0f))) {
    realv gx = (realv)0.0f, gy = (realv)0.0f, gz = (realv)0.0f;
    const intv bright = tau >= CU_SHADE_MIN_OPACITY_PER_MM * dt;  // lanes that take a gradient
    if (ANY(live & bright)) {
      packet_gradient(&m->v[ct], &m->vols[ct], &s[ct], &c, &gx, &gy, &gz);
      gx = select((realv)0.0f, gx, bright);
      gy = select((realv)0.0f, gy, bright);
      gz = select((realv)0.0f, gz, bright);
    }
    const realv gl = sqrt(gx * gx + gy * gy + gz * gz);
    packet_light_sample(&sts[ct], gx, gy, gz, gl, m->cu->forward.xyz, sr, sg, sb);
    tau *= packet_gradient_opacity_factor(&sts[ct], gl);
  }
  *sa = select((realv)0.0f, packet_opacity_of_depth(tau), packet_present(&m->v[ct], &s[ct]));
  *sr *= *sa;
  *sg *= *sa;
  *sb *= *sa;
}

// A multimodal sample at s (per volume slot), ray parameter t: premultiplied
// (r, g, b, a) over a step of `share` steps of dt, or over a sub-step of it
// (`sub`). PET-modulated CT as pet_ct_sample; the others take every
// volume by its own step-corrected TF, shaded, ghosting ghosting the
// context (everything but PET), and mix them by opacity.
void multi_sample(const MultiRays* m, const PacketSample* s, realv t, float dt, realv share, bool sub, intv live,
                  realv* variation, realv* sr, realv* sg, realv* sb, realv* sa) {
  const float dts = sub ? dt / CU_SUB_STEPS : dt;
  const bool measure = !sub && m->cu->refine_bound > 0.0f;
  if (m->style == CU_3D_PET_CT) {
    pet_ct_sample(m, s, dts, share, live, measure ? variation : 0, sr, sg, sb, sa);
    return;
  }
  if (measure) *variation = (realv)0.0f;
  const CuCloseup* cu = m->cu;
  realv keep = (realv)1.0f, sum_r = (realv)0.0f, sum_g = (realv)0.0f, sum_b = (realv)0.0f, asum = (realv)0.0f;
  const realv d2 = m->rho2 + t * t;
  for (int j = 0; j < m->n; ++j) {
    const CuStyle* st = &m->sts[j];
    realv cr, cg, cb, a;
    const CellCorners c = packet_sample_corners(&m->v[j], &s[j]);
    packet_tf(m->tf, m->step_tf[j], st, packet_corners_physical(&m->v[j], &s[j], &c), &cr, &cg, &cb, &a);
    a = packet_share_opacity(a, share, sub);
    const intv present = packet_present(&m->v[j], &s[j]);
    a = select((realv)0.0f, a, present);
    if (measure) {
      realv lo, hi;
      packet_cell_range(&m->v[j], &c, &lo, &hi);
      *variation = fmax(*variation, select((realv)0.0f, packet_tf_variation(m->tf_prefix, m->step_tf[j], st, lo, hi),
                                           present));
    }
    const bool ghost = m->style == CU_3D_GHOSTING && st->modality != CU_MOD_PT;
    packet_shade(&m->v[j], &m->vols[j], st, &s[j], &c, cu->forward.xyz, live, ghost, cu->ghost_kappa,
                 cu->ghost_falloff_mm, d2, dts, &cr, &cg, &cb, &a);  // premultiplied from here
    keep *= 1.0f - a;
    sum_r += cr;
    sum_g += cg;
    sum_b += cb;
    asum += a;
  }
  const intv some = asum > 0.0f;
  *sa = select((realv)0.0f, 1.0f - keep, some);
  const realv norm = select((realv)0.0f, *sa / asum, some);
  *sr = sum_r * norm;
  *sg = sum_g * norm;
  *sb = sum_b * norm;
}

// The multimodal pending sample q of lattice index kq joins the
// accumulation, as dvr_settle.
void multi_settle(const MultiRays* m, int kq, float dt, const PendingSample* q, realv* ar, realv* ag, realv* ab,
                  realv* aa) {
  const intv fine = q->on & q->fine;
  if (ANY(fine)) {
    realv a0, b0;
    const realv share = packet_step_stretch(&m->ch, kq, dt, &a0, &b0);
    for (int i = 0; i < CU_SUB_STEPS; ++i) {
      const realv ti = packet_sub_step_at(a0, b0, i);
      PacketSample si[CU_MAX_CLOSEUP_VOLUMES];
      for (int j = 0; j < m->n; ++j) si[j] = packet_sample(&m->v[j], ti);
      realv r, g, b, a, unused;
      multi_sample(m, si, ti, dt, share, true, fine, &unused, &r, &g, &b, &a);
      packet_composite(fine, r, g, b, a, m->cu->opacity_cutoff, ar, ag, ab, aa);
    }
  }
  packet_composite(q->on & (!fine), q->r, q->g, q->b, q->a, m->cu->opacity_cutoff, ar, ag, ab, aa);
}

// Front-to-back emission-absorption of LANES rays through all n volumes of a
// multimodal closeup in lockstep (fusion, ghosting, PET-modulated CT). Per
// volume j, ox[j * LANES + l] ... is lane l's ray in j's index space; the
// lattice range spans the sphere chord and each volume is absent (adds
// nothing) where a sample lies outside its box.
// A brick crossing is skipped for the packet only where every volume allows
// it for every live lane; the packet resumes at the
// nearest brick exit over the volumes. The step adapts, and the chord's
// ends [t0a, t1a] count, as in dvr_march (CuCloseup::refine_bound). Returns premultiplied rgba per lane.
void multi_march(int style, int n, const CuVolume* vols, const CuStyle* sts, const int* step_tf,
                 __global const ushort* voxels, __global const ushort2* bricks, __global const float4* tf,
                 __global const float* tf_prefix, const float* ox, const float* oy, const float* oz, const float* dx,
                 const float* dy, const float* dz, const int* k0a, const int* k1a, const float* t0a,
                 const float* t1a, int kmin, int kmax, float dt, float cutoff, const CuCloseup* cu, const float* rho2,
                 float* r_out, float* g_out, float* b_out, float* a_out CU_STATS_PARAM) {
  MultiRays mr;
  mr.style = style, mr.n = n, mr.vols = vols, mr.sts = sts, mr.step_tf = step_tf, mr.tf = tf, mr.cu = cu;
  mr.tf_prefix = tf_prefix;
  for (int j = 0; j < n; ++j)
    mr.v[j] = packet_volume(&vols[j], voxels, bricks, ox + j * LANES, oy + j * LANES, oz + j * LANES, dx + j * LANES,
                            dy + j * LANES, dz + j * LANES);
  mr.rho2 = LOADF(rho2);
  mr.ch = packet_chords(k0a, k1a, t0a, t1a, cu->refine_bound > 0.0f);
  const PacketVolume* v = mr.v;
  const intv k0v = mr.ch.k0, k1v = mr.ch.k1;
  CU_COUNT_RAYS(k0a, k1a);
  const bool pet_ct = style == CU_3D_PET_CT;
  int ct, pt;
  pet_ct_slots(n, sts, &ct, &pt);
  mr.ct = ct, mr.pt = pt;
  const float bound = cu->refine_bound;

  realv ar = (realv)0.0f, ag = (realv)0.0f, ab = (realv)0.0f, aa = (realv)0.0f;
  PendingSample q;  // the previous lattice sample (index kq), as in dvr_march
  pending_clear(&q);
  int k_same = kmin - 1, kq = kmin - 1;
  for (int k = kmin; k <= kmax;) {
    // Early termination where what is composited (all but the pending
    // sample) reaches the cutoff: exactly the cutoff at every width.
    const intv alive = packet_alive(k0v, k1v, k, aa, cutoff);
    if (!ANY(alive) && k >= hmax_i(k0v)) break;  // every lane done
    const realv t = (realv)((float)k * dt);
    PacketSample s[CU_MAX_CLOSEUP_VOLUMES];
    for (int j = 0; j < n; ++j) s[j] = packet_sample(&v[j], t);
#if BRICK_SKIP
    if (k > k_same) {
      realv lo, hi;
      int kn;
      intv transparent;
      if (pet_ct) {
        // Transparent where the CT is, or where the PET lies at or below its
        // window (modulation 0).
        kn = packet_brick(&v[ct], &s[ct], alive, k0v, k, dt, kmax, &lo, &hi);
        transparent = packet_tf_transparent(tf_prefix, &sts[ct], lo, hi);
        if (pt >= 0) {
          kn = min(kn, packet_brick(&v[pt], &s[pt], alive, k0v, k, dt, kmax, &lo, &hi));
          transparent |= hi <= sts[pt].window_lo;
        }
      } else {
        // Transparent where every volume's TF is.
        transparent = (intv)(-1);
        kn = kmax + 1;
        for (int j = 0; j < n; ++j) {
          kn = min(kn, packet_brick(&v[j], &s[j], alive, k0v, k, dt, kmax, &lo, &hi));
          transparent &= packet_tf_transparent(tf_prefix, &sts[j], lo, hi);
        }
      }
      if (ALL(transparent | (!alive))) {
        // What is skipped is transparent: its cells vary by nothing.
        multi_settle(&mr, kq, dt, &q, &ar, &ag, &ab, &aa);
        pending_clear(&q);
        CU_COUNT_SKIP(alive, k, max(k + 1, kn), k0v, k1v);
        k = max(k + 1, kn);
        continue;
      }
      k_same = kn;
    }
#endif
    realv sr, sg, sb, sa, variation = (realv)0.0f;  // the sample's premultiplied colour
    CU_COUNT_TAKEN(alive);
    realv ta, tb;
    multi_sample(&mr, s, t, dt, packet_step_stretch(&mr.ch, k, dt, &ta, &tb), false, alive, &variation, &sr, &sg, &sb,
                 &sa);
    // A fast cell refines the steps of its sample and of both neighbours.
    const intv varies = packet_varies(alive, variation, bound);
    q.fine |= varies;
    multi_settle(&mr, kq, dt, &q, &ar, &ag, &ab, &aa);
    pending_take(&q, alive, varies, sr, sg, sb, sa);
    kq = k++;
  }
  multi_settle(&mr, kq, dt, &q, &ar, &ag, &ab, &aa);
  packet_end_ray(cutoff, &ar, &ag, &ab, &aa);
  STOREF(ar, r_out);
  STOREF(ag, g_out);
  STOREF(ab, b_out);
  STOREF(aa, a_out);
}

// The first crossing of the iso value along LANES rays through volume v
// (rays and lattice ranges as mip_march_until): a lockstep march to each
// lane's first change of side of the iso value between samples (a lane
// stops sampling once it has its crossing; the packet ends when every lane
// has one or has left its range), skipping a brick crossing when, for
// every live lane, the brick cannot hold the iso value and lies on the side
// of the lane's last sample. Then, in lockstep over the lanes with a
// crossing, 8 bisection steps between the two samples. Returns the lanes
// with a crossing, and in th its ray parameter.
intv iso_crossing(const PacketVolume* v, float iso, const int* k0a, const int* k1a, int kmin, int kmax, float dt,
                  realv* th CU_STATS_PARAM) {
  const intv k0v = LOADI(k0a), k1v = LOADI(k1a);
  CU_COUNT_RAYS(k0a, k1a);
  realv prev = (realv)0.0f, t_prev = (realv)0.0f, ta = (realv)0.0f, tb = (realv)0.0f, va = (realv)0.0f;
  intv have_prev = (intv)0, found = (intv)0;
  int k_same = kmin - 1;
  for (int k = kmin; k <= kmax;) {
    const intv live = (k0v <= (intv)k) & ((intv)k <= k1v) & (!found);
    if (!ANY(live) && k >= hmax_i(k0v)) break;  // every lane done
    const realv t = (realv)((float)k * dt);
    const PacketSample s = packet_sample(v, t);
#if BRICK_SKIP
    if (k > k_same) {
      realv lo, hi;
      const int kn = packet_brick(v, &s, live, k0v, k, dt, kmax, &lo, &hi);
      // The crossing test still compares across a skipped brick: a lane's
      // last sample must lie on the brick's side already.
      const intv no_crossing = ((hi < iso) | (lo > iso)) & have_prev & ((prev < iso) == (hi < iso));
      if (ALL(no_crossing | (!live))) {
        CU_COUNT_SKIP(live, k, max(k + 1, kn), k0v, k1v);
        k = max(k + 1, kn);
        continue;
      }
      k_same = kn;
    }
#endif
    const realv val = packet_value(v, &s);
    CU_COUNT_TAKEN(live);
    const intv cross = live & have_prev & ((prev < iso) != (val < iso));
    ta = select(ta, t_prev, cross);
    tb = select(tb, t, cross);
    va = select(va, prev, cross);
    found |= cross;
    prev = select(prev, val, live);
    t_prev = select(t_prev, t, live);
    have_prev |= live;
    ++k;
  }
  if (ANY(found)) {
    for (int it = 0; it < 8; ++it) {
      const realv tm = 0.5f * (ta + tb);
      const PacketSample sm = packet_sample(v, tm);
      const realv vm = packet_value(v, &sm);
      const intv same = (va < iso) == (vm < iso);
      ta = select(ta, tm, same);
      va = select(va, vm, same);
      tb = select(tm, tb, same);
    }
  }
  *th = 0.5f * (ta + tb);
  return found;
}

// Iso-surface of LANES rays through the primary volume: each lane's first
// crossing (iso_crossing), shaded as shared/shading.h says with the normal
// from the central differences there (packet_gradient), the base colour
// tinted by the second volume's fused LUT (where the surface lies in its
// box) when the closeup shows more than one. Rays as multi_march (n
// volumes); returns premultiplied rgba per lane (opaque on the surface, 0
// elsewhere).
void iso_march(int n, const CuVolume* vols, const CuStyle* sts, float iso, float3 forward,
               __global const ushort* voxels, __global const ushort2* bricks, const float* ox, const float* oy,
               const float* oz, const float* dx, const float* dy, const float* dz, const int* k0a, const int* k1a,
               int kmin, int kmax, float dt, float* r_out, float* g_out, float* b_out,
               float* a_out CU_STATS_PARAM) {
  const PacketVolume v = packet_volume(&vols[0], voxels, bricks, ox, oy, oz, dx, dy, dz);
  realv th;
  const intv found = iso_crossing(&v, iso, k0a, k1a, kmin, kmax, dt, &th CU_STATS_ARG);
  realv cr = (realv)0.0f, cg = (realv)0.0f, cb = (realv)0.0f;
  if (ANY(found)) {
    const PacketSample sh = packet_sample(&v, th);
    const CellCorners ch = packet_sample_corners(&v, &sh);
    realv gx, gy, gz;
    packet_gradient(&v, &vols[0], &sh, &ch, &gx, &gy, &gz);
    const realv gl = sqrt(gx * gx + gy * gy + gz * gz);
    const realv ndv = packet_gradient_facing(gx, gy, gz, gl, forward, (realv)1.0f);  // two-sided headlight
    cr = (realv)CU_ISO_BASE_R, cg = (realv)CU_ISO_BASE_G, cb = (realv)CU_ISO_BASE_B;
    if (n > 1) {
      const PacketVolume v1 = packet_volume(&vols[1], voxels, bricks, ox + LANES, oy + LANES, oz + LANES, dx + LANES,
                                            dy + LANES, dz + LANES);
      const PacketSample s1 = packet_sample(&v1, th);
      const realv u = select((realv)0.0f, packet_window_unit(packet_value(&v1, &s1), sts[1].window_lo, sts[1].window_hi),
                             packet_present(&v1, &s1));
      realv lr, lg, lb;
      packet_lut_channels(sts[1].fused_lut, u, &lr, &lg, &lb);
      cr = mix(cr, lr, u);
      cg = mix(cg, lg, u);
      cb = mix(cb, lb, u);
    }
    packet_iso_shade(ndv, &cr, &cg, &cb);
    const realv on = select((realv)0.0f, (realv)1.0f, found);
    cr *= on;
    cg *= on;
    cb *= on;
  }
  STOREF(cr, r_out);
  STOREF(cg, g_out);
  STOREF(cb, b_out);
  STOREF(select((realv)0.0f, (realv)1.0f, found), a_out);
}

// Where LANES rays through volume v, classified by its TF table at
// `offset` (step-corrected, unshaded), reach half the opacity that each
// accumulates front to back (up to `cutoff`): the lattice index of each
// lane's first sample at which it does, CU_NO_SAMPLE where the ray
// accumulates nothing. Rays and lattice ranges as mip_march_until. Two
// lockstep passes: the whole ray's opacity, then where half of it is
// reached. Picking's depth in the emission-absorption styles.
void half_opacity_march(const PacketVolume* v, const CuStyle* st, __global const float4* tf, int offset,
                        const int* k0a, const int* k1a, int kmin, int kmax, float dt, float cutoff, int* k_out) {
  const intv k0v = LOADI(k0a), k1v = LOADI(k1a);
  realv total = (realv)0.0f;
  for (int k = kmin; k <= kmax; ++k) {
    const intv live = (k0v <= (intv)k) & ((intv)k <= k1v) & (total < cutoff);
    if (!ANY(live) && k >= hmax_i(k0v)) break;
    const PacketSample s = packet_sample(v, (realv)((float)k * dt));
    realv r, g, b, a;
    packet_tf(tf, offset, st, packet_value(v, &s), &r, &g, &b, &a);
    total += select((realv)0.0f, (1.0f - total) * a, live);
  }
  realv acc = (realv)0.0f;
  intv found = (intv)0, kh = (intv)CU_NO_SAMPLE;
  for (int k = kmin; k <= kmax; ++k) {
    const intv live = (k0v <= (intv)k) & ((intv)k <= k1v) & (total > 0.0f) & (!found);
    if (!ANY(live) && k >= hmax_i(k0v)) break;
    const PacketSample s = packet_sample(v, (realv)((float)k * dt));
    realv r, g, b, a;
    packet_tf(tf, offset, st, packet_value(v, &s), &r, &g, &b, &a);
    acc += select((realv)0.0f, (1.0f - acc) * a, live);
    const intv hit = live & (acc >= 0.5f * total);
    kh = select(kh, (intv)k, hit);
    found |= hit;
  }
  STOREI(kh, k_out);
}

void mip_march_cells(const CuVolume* volp, __global const ushort* voxels, __global const ushort2* bricks,
                     const float* ox, const float* oy, const float* oz, const float* dx, const float* dy,
                     const float* dz, const float* t0a, const float* t1a, float skip_floor, float done_at,
                     float tolerance, float* vmax_out, float* tbest_out CU_STATS_PARAM);  // mip_refine.h

// The exact max of a slab through one volume, per lane: the interpolant
// over [-reach, reach] along (dx, dy, dz) from (ox, oy, oz), within the box;
// *inside where that stretch meets the box. Exact, so that the value kept
// does not depend on the window it is shown through.
void slab_max_cells(const CuVolume* vol, __global const ushort* voxels,
                    __global const ushort2* bricks, const float* ox, const float* oy, const float* oz, const float* dx,
                    const float* dy, const float* dz, float reach, realv* value, intv* inside) {
  float t0[LANES], t1[LANES], vm[LANES], tb[LANES];
  int in[LANES];
  for (int l = 0; l < LANES; ++l) {
    float a, b;
    const bool hit = ray_index_box((float3)(ox[l], oy[l], oz[l]), (float3)(dx[l], dy[l], dz[l]), vol->dims.x,
                                   vol->dims.y, vol->dims.z, -reach, reach, &a, &b);
    t0[l] = hit ? a : NAN;
    t1[l] = hit ? b : NAN;
    in[l] = hit ? (PACKET > 1 ? -1 : 1) : 0;
  }
#if CU_STATS
  CuCounts walk;  // the walk's cells are not slab samples: not counted
  for (int i = 0; i < CU_STAT_COUNT; ++i) walk.v[i] = 0;
  walk.lanes = 0;
  mip_march_cells(vol, voxels, bricks, ox, oy, oz, dx, dy, dz, t0, t1, -INFINITY, INFINITY, 0.0f, vm, tb, &walk);
#else
  mip_march_cells(vol, voxels, bricks, ox, oy, oz, dx, dy, dz, t0, t1, -INFINITY, INFINITY, 0.0f, vm, tb);
#endif
  *inside = LOADI(in);
  *value = vol->value_offset + vol->value_scale * LOADF(vm);
}

// The 2D styles on a packet: slice, slab MIP, slab mean and fused. Per
// volume j, (ox, oy, oz)[j * LANES + l] is lane l's slice point in j's index
// space and (dx, dy, dz) the slab direction; the slab's samples lie at t =
// s step, |s| <= half_n, and a sample outside the volume's box counts for
// nothing. A slab's max (MIP, fused PET) is the exact max of the
// interpolant over [-half_n step, half_n step] within the box. Every lane
// is marched (the caller stores its closeup's). Returns per lane the values
// the closeup shows (shared/value_colour.h, from the slots `vc` names): x the
// shown volume's (fused: the anatomy's), y the fused PET's, NaN where the
// slab misses that volume's box; no window or LUT is applied.
void slab_march(int style, int n, const CuVolume* vols, const CuStyle* sts, const CuValueColour* vc,
                __global const ushort* voxels,
                __global const ushort2* bricks, const float* ox, const float* oy, const float* oz, const float* dx,
                const float* dy, const float* dz, int half_n, float step, float* x_out, float* y_out CU_STATS_PARAM) {
#if CU_STATS
  // The closeup's own lanes (cu_counts->lanes, set by the caller).
  intv mine;
  {
    int m[LANES];
    for (int l = 0; l < LANES; ++l) m[l] = (cu_counts->lanes >> l) & 1u ? (PACKET > 1 ? -1 : 1) : 0;
    mine = LOADI(m);
  }
  const int lanes = cu_lanes(mine);
  CU_COUNT(CU_STAT_PIXELS_2D, lanes);
  CU_COUNT(CU_STAT_TOTAL_2D, lanes * n * (2 * half_n + 1));
#endif
  realv agg[CU_MAX_CLOSEUP_VOLUMES];
  intv inside[CU_MAX_CLOSEUP_VOLUMES];
  for (int j = 0; j < n; ++j) {
    const PacketVolume v = packet_volume(&vols[j], voxels, bricks, ox + j * LANES, oy + j * LANES, oz + j * LANES,
                                         dx + j * LANES, dy + j * LANES, dz + j * LANES);
    const bool use_max = style == CU_2D_MIP || (style == CU_2D_FUSED && sts[j].modality == CU_MOD_PT);
    if (use_max && half_n > 0) {
#if CU_STATS
      // Counted as the sampled slab would be: its samples inside the box.
      for (int k = -half_n; k <= half_n; ++k) {
        const PacketSample s = packet_sample(&v, (realv)((float)k * step));
        CU_COUNT(CU_STAT_TAKEN_2D, cu_lanes(packet_present(&v, &s) & mine));
      }
#endif
      slab_max_cells(&vols[j], voxels, bricks, ox + j * LANES, oy + j * LANES, oz + j * LANES,
                     dx + j * LANES, dy + j * LANES, dz + j * LANES, (float)half_n * step, &agg[j],
                     &inside[j]);
      continue;
    }
    realv m = (realv)(use_max ? -INFINITY : 0.0f);
    realv count = (realv)0.0f;
    for (int k = -half_n; k <= half_n; ++k) {
      const PacketSample s = packet_sample(&v, (realv)((float)k * step));
      const intv present = packet_present(&v, &s);
      if (!ANY(present)) continue;
      CU_COUNT(CU_STAT_TAKEN_2D, cu_lanes(present & mine));
      const realv val = packet_value(&v, &s);
      m = select(m, use_max ? fmax(m, val) : m + val, present);
      count += select((realv)0.0f, (realv)1.0f, present);
    }
    inside[j] = count > 0.0f;
    agg[j] = use_max ? m : select((realv)0.0f, m / count, inside[j]);
  }
  const realv none = (realv)NAN;
  realv x = none, y = none;
  for (int j = 0; j < n; ++j) {
    if (j == vc->x_slot) x = select(none, agg[j], inside[j]);
    if (j == vc->y_slot) y = select(none, agg[j], inside[j]);
  }
  STOREF(x, x_out);
  STOREF(y, y_out);
}

#endif
