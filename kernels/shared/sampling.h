// Trilinear sampling in index space, clamped to the edge voxels (DESIGN.md),
// of 16-bit stored values. Returns stored units; the caller maps to physical
// values (the mapping is affine, so it commutes with interpolation).
//
// Device layout: voxels are stored brick by brick (CU_BRICK^3 bricks, shared/bricks.h, x fastest
// inside a brick, bricks x fastest), each brick with a one-voxel apron on
// its high side holding the next voxel, clamped to the volume's edge. All
// eight corners of a trilinear cell then lie in one CU_BRICK_STORED^3 block at fixed
// offsets, so an oblique ray's samples stay within a few kilobytes and no
// edge test is needed per sample.
#ifndef CLOSEUP_SAMPLING_H
#define CLOSEUP_SAMPLING_H

#include "bricks.h"
#include "cl_compat.h"

// Offset in the bricked layout of voxel (i, j, k) (0 <= i < nx, ...), given
// the bricks per axis (bnx, bny).
CU_FN int bricked_offset(int i, int j, int k, int bnx, int bny) {
  const int brick = (i >> CU_BRICK_SHIFT) + bnx * ((j >> CU_BRICK_SHIFT) + bny * (k >> CU_BRICK_SHIFT));
  const int inner = (i & (CU_BRICK - 1)) +
                    CU_BRICK_STORED * ((j & (CU_BRICK - 1)) + CU_BRICK_STORED * (k & (CU_BRICK - 1)));
  return brick * CU_BRICK_VOXELS + inner;
}

// True when index point p lies in the volume's index box [-0.5, n - 0.5]^3
// (DESIGN.md). Outside it a volume is absent: styles that combine volumes
// take nothing from it there rather than its clamped edge value, which
// would extrude a short field of view across the gap.
CU_FN int index_inside(float3 p, int nx, int ny, int nz) {
  return p.x >= -0.5f && p.y >= -0.5f && p.z >= -0.5f && p.x <= (float)nx - 0.5f && p.y <= (float)ny - 0.5f &&
         p.z <= (float)nz - 0.5f;
}

CU_FN float sample_stored(CU_GLOBAL const ushort* vox, int nx, int ny, int nz, int bnx, int bny, float3 p) {
  const float px = clamp(p.x, 0.0f, (float)(nx - 1));
  const float py = clamp(p.y, 0.0f, (float)(ny - 1));
  const float pz = clamp(p.z, 0.0f, (float)(nz - 1));
  const float fx = floor(px), fy = floor(py), fz = floor(pz);
  const int b = bricked_offset((int)fx, (int)fy, (int)fz, bnx, bny);
  const int dy = CU_BRICK_STORED, dz = CU_BRICK_STORED * CU_BRICK_STORED;
  const float wx = px - fx, wy = py - fy, wz = pz - fz;
  const float c00 = mix((float)vox[b], (float)vox[b + 1], wx);
  const float c10 = mix((float)vox[b + dy], (float)vox[b + dy + 1], wx);
  const float c01 = mix((float)vox[b + dz], (float)vox[b + dz + 1], wx);
  const float c11 = mix((float)vox[b + dz + dy], (float)vox[b + dz + dy + 1], wx);
  return mix(mix(c00, c10, wy), mix(c01, c11, wy), wz);
}

#endif
