// Refined and exact MIP in packets (docs/design.md "Accuracy"): the maximum of
// the trilinear interpolant along each ray, not of samples. Inside one
// trilinear cell the interpolant along a ray is a cubic in t, so its maximum
// over the ray's stretch in the cell lies at an end of the stretch or at a
// root of the cubic's derivative (packet_cell_max).
//
// Each lane walks the cells its ray crosses (a 3D DDA per lane, the lanes in
// lockstep) and solves the cells whose corner maximum could beat its running
// max: by any amount (exact), or by more than a tolerance (refined: the max
// is then below the exact one by at most that). Bricks whose max cannot are
// crossed in one step; neither skip changes a result.
//
// Cells along one axis (the clamped sampling of docs/design.md): region r = -1
// is the border half-voxel below voxel 0, r = 0 .. n-2 the cell [r, r + 1],
// r = n - 1 the border half-voxel above voxel n - 1; in a border region the
// coordinate is constant. OpenCL C only.
#ifndef CLOSEUP_MIP_REFINE_H
#define CLOSEUP_MIP_REFINE_H

#include "packet_march.h"

// Whether any lane of mask m is set: an OR fold down to one int, without
// a branch per lane.
#if PACKET == 16
#define REFINE_ANY(m) refine_any16(m)
#elif PACKET == 8
#define REFINE_ANY(m) refine_any8(m)
#elif PACKET == 4
#define REFINE_ANY(m) refine_any4(m)
#else
#define REFINE_ANY(m) (m)
#endif
#if PACKET >= 4
bool refine_any4(int4 m) {
  const int2 a = m.lo | m.hi;
  return (a.x | a.y) < 0;
}
#endif
#if PACKET >= 8
bool refine_any8(int8 m) { return refine_any4(m.lo | m.hi); }
#endif
#if PACKET == 16
bool refine_any16(int16 m) { return refine_any8(m.lo | m.hi); }
#endif

// A brick's max, in the gathers below (brk: the volume's brick grid).
#define REFINE_BRICK_MAX(i) (float)brk[i].y
#define REFINE_COARSE_MAX(i) (float)crs[i].y  // crs: its coarse level

// The largest of a cell's 8 corners.
realv corner_max(const CellCorners* k) {
  return fmax(fmax(fmax(k->v000, k->v100), fmax(k->v010, k->v110)), fmax(fmax(k->v001, k->v101), fmax(k->v011, k->v111)));
}

// One lane's cell in its ray's terms: the region per axis, the t-interval
// [lo, hi] the ray spends in it, and the local coordinate along each axis
// at t: u = ua + bu (t - lo) (bu = 0 in a border region).
typedef struct {
  intv rx, ry, rz;
  realv lo, hi;
  realv ua, va, wa, bu, bv, bw;
} PacketCell;

// The ray's direction in index space and its inverse, per lane.
typedef struct {
  realv ix, iy, iz;  // 1 / direction (inf where 0)
} PacketInverse;

intv axis_region(realv x, realv h) { return TO_INT(clamp(floor(x), (realv)-1.0f, h)); }

// Where the ray (origin o, direction d, its inverse id) leaves region r
// along one axis (last index h): inf where it never does (parallel, or the
// border region it runs out through).
realv axis_exit(realv o, realv d, realv id, intv r, realv h) {
  const realv rf = TO_REAL(r);
  const intv up = d > 0.0f;
  const intv open = select(r < 0, rf >= h, up) | (d == 0.0f);
  return select((select(rf, rf + 1.0f, up) - o) * id, (realv)INFINITY, open);
}

// Lane's local coordinate along one axis at t = lo in region r.
void axis_local(realv o, realv d, intv r, realv h, realv lo, realv* ua, realv* bu) {
  const intv inside = (r >= 0) & (TO_REAL(r) < h);
  *ua = select((realv)0.0f, o + d * lo - TO_REAL(r), inside);
  *bu = select((realv)0.0f, d, inside);
}

// Cell (rx, ry, rz) of each lane from t = lo, where the lane entered it, to
// where it leaves it or t1: *ex, *ey, *ez, where it leaves along each axis.
PacketCell packet_cell(const PacketVolume* v, const PacketInverse* inv, intv rx, intv ry, intv rz, realv lo,
                       realv t1, realv* ex, realv* ey, realv* ez) {
  PacketCell c;
  c.rx = rx, c.ry = ry, c.rz = rz;
  *ex = axis_exit(v->ox, v->dx, inv->ix, rx, v->hx);
  *ey = axis_exit(v->oy, v->dy, inv->iy, ry, v->hy);
  *ez = axis_exit(v->oz, v->dz, inv->iz, rz, v->hz);
  c.lo = lo;
  c.hi = fmin(fmin(fmin(t1, *ex), *ey), *ez);
  axis_local(v->ox, v->dx, rx, v->hx, lo, &c.ua, &c.bu);
  axis_local(v->oy, v->dy, ry, v->hy, lo, &c.va, &c.bv);
  axis_local(v->oz, v->dz, rz, v->hz, lo, &c.wa, &c.bw);
  return c;
}

// Raises *best to f (and *tbest to t) in the lanes of mask where f is larger.
void packet_raise(intv mask, realv f, realv t, realv* best, realv* tbest) {
  const intv better = mask & (f > *best);
  *best = select(*best, f, better);
  *tbest = select(*tbest, t, better);
}

// The maximum of cell c's interpolant (corners k, their max cmax) along
// each lane's ray over [c.lo, c.hi]: raises *best (and *tbest, the t of
// the max) in the lanes of `mask` where it is larger. Along the ray the
// interpolant is the cubic f(s) = f0 + c1 s + c2 s^2 + c3 s^3, s = t - lo,
// built axis by axis: the x-edges are linear in s, their y-mixes quadratic,
// the z-mix cubic. Its max lies at an end or at a root of f' inside. A
// value never exceeds the corners (rounding clamped).
void packet_cell_max(const PacketCell* c, const CellCorners* k, realv cmax, intv mask, realv* best, realv* tbest) {
  const realv u0 = c->ua, v0 = c->va, w0 = c->wa, du = c->bu, dv = c->bv, dw = c->bw;
  // x-edges: e_yz(s) = a_yz + b_yz s.
  const realv x00 = k->v100 - k->v000, x10 = k->v110 - k->v010, x01 = k->v101 - k->v001, x11 = k->v111 - k->v011;
  const realv a00 = k->v000 + x00 * u0, a10 = k->v010 + x10 * u0, a01 = k->v001 + x01 * u0, a11 = k->v011 + x11 * u0;
  const realv b00 = x00 * du, b10 = x10 * du, b01 = x01 * du, b11 = x11 * du;
  // y-mixes: g_z(s) = g_z0 + g_z1 s + g_z2 s^2.
  const realv p0 = a10 - a00, q0y = b10 - b00, p1 = a11 - a01, q1y = b11 - b01;
  const realv g00 = a00 + p0 * v0, g01 = b00 + p0 * dv + q0y * v0, g02 = q0y * dv;
  const realv g10 = a01 + p1 * v0, g11 = b01 + p1 * dv + q1y * v0, g12 = q1y * dv;
  // z-mix: the cubic.
  const realv r0 = g10 - g00, r1 = g11 - g01, r2 = g12 - g02;
  const realv f0 = g00 + r0 * w0;
  const realv c1 = g01 + r0 * dw + r1 * w0;
  const realv c2 = g02 + r1 * dw + r2 * w0;
  const realv c3 = r2 * dw;
  // The ends first (f(0) = f0); a tie keeps the first.
  const realv L = c->hi - c->lo;
  packet_raise(mask, fmin(cmax, f0), c->lo, best, tbest);
  packet_raise(mask, fmin(cmax, f0 + L * (c1 + L * (c2 + L * c3))), c->hi, best, tbest);
  // In Bernstein form on [0, L] the cubic lies below the largest of its four
  // coefficients: f0, f0 + c1 L / 3, f0 + (2 c1 L + c2 L^2) / 3, f(L). Only
  // where an inner one beats the running max (which now holds the ends) can
  // a max inside the cell raise it.
  const realv l1 = c1 * L, l2 = c2 * L * L;
  const realv bern1 = f0 + l1 * (1.0f / 3.0f), bern2 = bern1 + (l1 + l2) * (1.0f / 3.0f);
  const intv inner = mask & (fmax(bern1, bern2) > *best);
  if (!REFINE_ANY(inner)) return;
  // The roots of f' = q0 + q1 s + q2 s^2.
  const realv q0 = c1, q1 = 2.0f * c2, q2 = 3.0f * c3;
  const intv quad = fabs(q2) > 1e-12f * (fabs(q1) + fabs(q0) + 1e-30f);
  const realv disc = q1 * q1 - 4.0f * q2 * q0;
  // Numerically stable pair of roots; the linear root where f' is linear.
  const realv qq = -0.5f * (q1 + copysign(sqrt(fmax(disc, (realv)0.0f)), q1));
  const realv s0r = select(-q0, qq, quad) / select(q1, q2, quad);
  const realv s1r = select(s0r, q0 / qq, quad & (qq != 0.0f));
  const intv real_roots = select(q1 != 0.0f, disc >= 0.0f, quad);
  const realv s0 = select((realv)0.0f, s0r, real_roots & (s0r > 0.0f) & (s0r < L));
  const realv s1 = select((realv)0.0f, s1r, real_roots & (s1r > 0.0f) & (s1r < L));
  packet_raise(inner, fmin(cmax, f0 + s0 * (c1 + s0 * (c2 + s0 * c3))), c->lo + s0, best, tbest);
  packet_raise(inner, fmin(cmax, f0 + s1 * (c1 + s1 * (c2 + s1 * c3))), c->lo + s1, best, tbest);
}

// Loads cell c's corners and solves it where its corners could raise the
// max by more than `tolerance` and above `floor` (lanes in mask with a
// non-empty interval).
void packet_refine_cell(const PacketVolume* v, const PacketCell* c, intv mask, float floor, float tolerance,
                        realv* best, realv* tbest CU_STATS_PARAM) {
  mask &= c->lo <= c->hi;
  if (!REFINE_ANY(mask)) return;
  const CellCorners k = packet_corners_at(v->vox, v->bnx, v->bny, clamp(c->rx, (intv)0, TO_INT(v->hx)),
                                          clamp(c->ry, (intv)0, TO_INT(v->hy)), clamp(c->rz, (intv)0, TO_INT(v->hz)));
  const realv cmax = corner_max(&k);
  const intv gate = mask & (cmax > fmax(*best + tolerance, (realv)floor));
  CU_COUNT_TAKEN(gate);
  if (REFINE_ANY(gate)) packet_cell_max(c, &k, cmax, gate, best, tbest);
}

// Steps each lane in `mask` from its cell into the next along its ray:
// across the face it leaves first (exit times ex, ey, ez).
void packet_next_cell(const PacketVolume* v, intv mask, realv ex, realv ey, realv ez, intv* rx, intv* ry, intv* rz) {
  const intv on_x = mask & (ex <= ey) & (ex <= ez);
  const intv on_y = mask & (!on_x) & (ey <= ez);
  const intv on_z = mask & (!on_x) & (!on_y);
  *rx += select((intv)0, select((intv)-1, (intv)1, v->dx > 0.0f), on_x);
  *ry += select((intv)0, select((intv)-1, (intv)1, v->dy > 0.0f), on_y);
  *rz += select((intv)0, select((intv)-1, (intv)1, v->dz > 0.0f), on_z);
}

// The index of the box of 2^shift cells per axis around each lane's cell
// (a brick, or a coarse cell of bricks) in its grid of gnx x gny x ... boxes.
intv packet_box_index(const PacketVolume* v, intv rx, intv ry, intv rz, int shift, int gnx, int gny) {
  const intv bx = clamp(rx, (intv)0, TO_INT(v->hx)) >> shift, by = clamp(ry, (intv)0, TO_INT(v->hy)) >> shift,
             bz = clamp(rz, (intv)0, TO_INT(v->hz)) >> shift;
  return bx + gnx * (by + gny * bz);
}

// The box of 2^shift cells per axis around each lane's cell (a brick, or a
// coarse cell of bricks; the first and last along an axis take the border
// regions too): where the lane's ray leaves it, and the region it enters
// along that exit axis (*ax; -1: it never does).
realv packet_box_leave(const PacketVolume* v, const PacketInverse* inv, intv rx, intv ry, intv rz, intv shift,
                       intv* ax, intv* next) {
  realv best_t = (realv)INFINITY;
  *ax = (intv)-1;
  *next = (intv)0;
  for (int a = 0; a < 3; ++a) {
    const intv r = a == 0 ? rx : a == 1 ? ry : rz;
    const realv h = a == 0 ? v->hx : a == 1 ? v->hy : v->hz;
    const realv o = a == 0 ? v->ox : a == 1 ? v->oy : v->oz;
    const realv d = a == 0 ? v->dx : a == 1 ? v->dy : v->dz;
    const realv id = a == 0 ? inv->ix : a == 1 ? inv->iy : inv->iz;
    const intv b = clamp(r, (intv)0, TO_INT(h)) >> shift;
    const intv lo = b << shift, hi = (b + 1) << shift;
    const realv xl = select(TO_REAL(lo), (realv)(-INFINITY), b == 0);
    const realv xh = select(TO_REAL(hi), (realv)INFINITY, TO_REAL(hi) >= h);
    const realv te = select(select((xl - o) * id, (xh - o) * id, d > 0.0f), (realv)INFINITY, d == 0.0f);
    const intv take = te < best_t;
    best_t = select(best_t, te, take);
    *ax = select(*ax, (intv)a, take);
    *next = select(*next, select(lo - 1, hi, d > 0.0f), take);
  }
  return best_t;
}

// MIP of LANES rays through one volume by their cells (3D DDA per lane, in
// lockstep): each lane walks the cells its ray crosses over [t0a, t1a]
// (empty: t0a > t1a or NaN) and takes the exact max of the interpolant in
// each cell whose corners exceed the running max by more than `tolerance`
// (stored units; 0: exact), so the result is below the exact max by at most
// that. A lane crosses a coarse cell or a brick whose max cannot do so in one
// step (their maxima are looked up once per lane as it enters them; only in
// volumes whose brick grid says it pays, CuVolume::walk_skips_bricks), and
// stops once its max reaches done_at (BRICK_SKIP). Per lane: the max in
// stored units and its t (NaN when none).
void mip_march_cells(const CuVolume* volp, __global const ushort* voxels, __global const ushort2* bricks,
                     const float* ox, const float* oy, const float* oz, const float* dx, const float* dy,
                     const float* dz, const float* t0a, const float* t1a, float skip_floor, float done_at,
                     float tolerance, float* vmax_out, float* tbest_out CU_STATS_PARAM) {
  const PacketVolume v = packet_volume(volp, voxels, bricks, ox, oy, oz, dx, dy, dz);
  PacketInverse inv;
  inv.ix = 1.0f / v.dx, inv.iy = 1.0f / v.dy, inv.iz = 1.0f / v.dz;
  const realv t1v = LOADF(t1a);
  realv t = LOADF(t0a);
  intv alive = t <= t1v;
  intv rx = axis_region(v.ox + v.dx * t, v.hx), ry = axis_region(v.oy + v.dy * t, v.hy),
       rz = axis_region(v.oz + v.dz * t, v.hz);
  realv best = (realv)(-INFINITY), tbest = (realv)NAN;
#if CU_STATS
  CU_COUNT(CU_STAT_RAYS, cu_lanes(alive));
#endif
  const int nx = volp->dims.x, ny = volp->dims.y, nz = volp->dims.z;
#if BRICK_SKIP
  const bool skips = volp->walk_skips_bricks != 0;  // the host's choice for this volume
  // The max of the brick and of the coarse cell each lane was last looked up
  // in, and where the lane leaves them (-inf: look up at the next cell).
  realv bmaxv = (realv)INFINITY, cmaxv = (realv)INFINITY;
  realv bleave = (realv)(-INFINITY), cleave = (realv)(-INFINITY);
#endif
  for (int guard = 2 * (nx + ny + nz) + 16; guard > 0; --guard) {
    // A lane's regions stay in [-1, h]: it steps out of a border region only
    // where it leaves the volume, at t1.
    alive &= t < t1v;
#if BRICK_SKIP
    alive &= best < done_at;
#endif
    if (!REFINE_ANY(alive)) break;
    intv work = alive;
#if BRICK_SKIP
    if (skips) {
      // A lane looks its coarse cell's max up again once it reaches where
      // it leaves the cell, and its brick's where it leaves the brick and the
      // coarse cell cannot be skipped (a tie at a face repeats a look-up,
      // nothing else). A brick, or its whole coarse cell, whose max cannot
      // raise the max by more than the tolerance is crossed in one step.
      const realv threshold = fmax(best + tolerance, (realv)skip_floor);
      const intv enter = alive & (t >= bleave);
      if (REFINE_ANY(enter)) {
        intv ax, next;
        const intv renew = enter & (t >= cleave);
        if (v.has_coarse && REFINE_ANY(renew)) {
          const intv ci = packet_box_index(&v, rx, ry, rz, CU_BRICK_SHIFT + CU_COARSE_SHIFT, v.cnx, v.cny);
          __global const ushort2* crs = v.coarse;
          CU_COUNT(CU_STAT_LOOKUPS, 1);
          cmaxv = select(cmaxv, GATHERF(REFINE_COARSE_MAX, ci), renew);
          cleave = select(cleave, packet_box_leave(&v, &inv, rx, ry, rz, (intv)(CU_BRICK_SHIFT + CU_COARSE_SHIFT), &ax, &next),
                          renew);
        }
        const intv look = enter & (cmaxv > threshold);
        if (REFINE_ANY(look)) {
          const intv bi = packet_box_index(&v, rx, ry, rz, CU_BRICK_SHIFT, v.bnx, v.bny);
          __global const ushort2* brk = v.brk;
          CU_COUNT(CU_STAT_LOOKUPS, 1);
          bmaxv = select(bmaxv, GATHERF(REFINE_BRICK_MAX, bi), look);
          bleave = select(bleave, packet_box_leave(&v, &inv, rx, ry, rz, (intv)CU_BRICK_SHIFT, &ax, &next), look);
        }
      }
      // (A lane that skipped its coarse cell's look-up skips the cell: its
      // brick's max is not read.)
      const intv coarse_skip = alive & (cmaxv <= threshold);
      const intv skip = coarse_skip | (alive & (bmaxv <= threshold));
      if (REFINE_ANY(skip)) {
        intv ax, next;
        const intv shift = select((intv)CU_BRICK_SHIFT, (intv)(CU_BRICK_SHIFT + CU_COARSE_SHIFT), coarse_skip);
        const realv tn = fmax(packet_box_leave(&v, &inv, rx, ry, rz, shift, &ax, &next), t);
        const intv px = axis_region(v.ox + v.dx * tn, v.hx), py = axis_region(v.oy + v.dy * tn, v.hy),
                   pz = axis_region(v.oz + v.dz * tn, v.hz);
        rx = select(rx, select(px, next, ax == 0), skip);
        ry = select(ry, select(py, next, ax == 1), skip);
        rz = select(rz, select(pz, next, ax == 2), skip);
        t = select(t, tn, skip);
        bleave = select(bleave, (realv)(-INFINITY), skip);  // a new brick
        alive &= !(skip & (ax < 0));
        work &= !skip;
#if CU_STATS
        CU_COUNT(CU_STAT_BRICK, cu_lanes(skip));
        CU_COUNT(CU_STAT_TOTAL, cu_lanes(skip));
#endif
      }
    }
#endif
    if (!REFINE_ANY(work)) continue;
    realv ex, ey, ez;
    const PacketCell c = packet_cell(&v, &inv, rx, ry, rz, t, t1v, &ex, &ey, &ez);
#if CU_STATS
    CU_COUNT(CU_STAT_TOTAL, cu_lanes(work));
#endif
    packet_refine_cell(&v, &c, work, skip_floor, tolerance, &best, &tbest CU_STATS_ARG);
    packet_next_cell(&v, work, ex, ey, ez, &rx, &ry, &rz);
    t = select(t, fmax(t, fmin(fmin(ex, ey), ez)), work);
  }
  STOREF(best, vmax_out);
  STOREF(tbest, tbest_out);
}

#endif
