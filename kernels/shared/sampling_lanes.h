// The brick grid's indices (shared/sampling.h) at one lane width
// (shared/lanes.h). No include guard: included once per width.

// Number of cell (bx, by, bz) in a grid of bnx x bny x ... cells, x
// fastest: a brick of the brick grid, a coarse cell of its coarse level.
CU_FN CU_LANE_INT CU_LANE_FN(grid_index)(CU_LANE_INT bx, CU_LANE_INT by, CU_LANE_INT bz, int bnx, int bny) {
  return bx + bnx * (by + bny * bz);
}

// Offset in the bricked layout of voxel (i, j, k) (0 <= i < nx, ...), given
// the bricks per axis (bnx, bny).
CU_FN CU_LANE_INT CU_LANE_FN(bricked_offset)(CU_LANE_INT i, CU_LANE_INT j, CU_LANE_INT k, int bnx, int bny) {
  const CU_LANE_INT brick = CU_LANE_FN(grid_index)(i >> CU_BRICK_SHIFT, j >> CU_BRICK_SHIFT, k >> CU_BRICK_SHIFT, bnx, bny);
  const CU_LANE_INT inner = (i & (CU_BRICK - 1)) +
                            CU_BRICK_STORED * ((j & (CU_BRICK - 1)) + CU_BRICK_STORED * (k & (CU_BRICK - 1)));
  return brick * CU_BRICK_VOXELS + inner;
}

// True where index point (x, y, z) lies in the volume's index box
// [-0.5, n - 0.5]^3 (docs/design.md). Outside it a volume is absent: styles that
// combine volumes take nothing from it there rather than its clamped edge
// value, which would extrude a short field of view across the gap.
CU_FN CU_LANE_INT CU_LANE_FN(index_inside)(CU_LANE_REAL x, CU_LANE_REAL y, CU_LANE_REAL z, int nx, int ny, int nz) {
  return (x >= -0.5f) & (y >= -0.5f) & (z >= -0.5f) & (x <= (float)nx - 0.5f) & (y <= (float)ny - 0.5f) &
         (z <= (float)nz - 0.5f);
}
