// Trilinear sampling in index space, clamped to the edge voxels (DESIGN.md),
// of 16-bit stored values. Returns stored units; the caller maps to physical
// values (the mapping is affine, so it commutes with interpolation).
#ifndef CLOSEUP_SAMPLING_H
#define CLOSEUP_SAMPLING_H

#include "cl_compat.h"

CU_FN float sample_stored(CU_GLOBAL const ushort* vox, int nx, int ny, int nz, float3 p) {
  const float px = clamp(p.x, 0.0f, (float)(nx - 1));
  const float py = clamp(p.y, 0.0f, (float)(ny - 1));
  const float pz = clamp(p.z, 0.0f, (float)(nz - 1));
  const float fx = floor(px), fy = floor(py), fz = floor(pz);
  const int ix = (int)fx, iy = (int)fy, iz = (int)fz;
  const int dx = ix < nx - 1 ? 1 : 0;
  const int dy = iy < ny - 1 ? nx : 0;
  const int dz = iz < nz - 1 ? nx * ny : 0;
  const float wx = px - fx, wy = py - fy, wz = pz - fz;
  const int b = (iz * ny + iy) * nx + ix;
  const float c00 = mix((float)vox[b], (float)vox[b + dx], wx);
  const float c10 = mix((float)vox[b + dy], (float)vox[b + dy + dx], wx);
  const float c01 = mix((float)vox[b + dz], (float)vox[b + dz + dx], wx);
  const float c11 = mix((float)vox[b + dz + dy], (float)vox[b + dz + dy + dx], wx);
  return mix(mix(c00, c10, wy), mix(c01, c11, wy), wz);
}

#endif
