// Parameter structs shared by host and kernels, written once. Members are
// 16-byte vectors first, then 4-byte scalars, padded to a multiple of 16, so
// the layout is the same under OpenCL C and C++; host/param_layout.cpp
// static_asserts sizes and offsets and a test has a kernel report them.
#ifndef CLOSEUP_PARAMS_H
#define CLOSEUP_PARAMS_H

#include "cl_compat.h"

// One volume on the device. Voxels of every volume live in one pool buffer of
// ushort (x fastest), bricks in one pool of ushort2 (min, max).
typedef struct CuVolume {
  cu_float4 world_to_index[3];  // rows of the 3x4 affine: index = M * (x, y, z, 1); mm -> index
  cu_int4 dims;                 // nx, ny, nz, 0
  cu_int4 brick_dims;           // bricks per axis, 0
  cu_uint voxel_offset;         // first voxel of this volume in the voxel pool
  cu_uint brick_offset;         // first brick of this volume in the brick pool
  float value_scale;            // physical = value_offset + value_scale * stored (scale > 0)
  float value_offset;
  float min_spacing_mm;         // smallest voxel spacing (mm)
  float pad0, pad1, pad2;
} CuVolume;

enum CuLut { CU_LUT_GRAY = 0, CU_LUT_INVERTED_GRAY = 1, CU_LUT_HOT = 2, CU_LUT_RAINBOW = 3 };

// The overview camera and pass settings (DESIGN.md "Overview camera").
typedef struct CuOverview {
  cu_float4 center;             // xyz: world point at the image centre (mm)
  cu_float4 right, up, forward; // xyz: unit camera axes in world space
  cu_int4 image;                // width, height (px), perspective (0/1), volume index
  float pixel_mm;               // s = fov_mm / width
  float step_mm;                // sample spacing along a ray (mm)
  float eye_distance_mm;        // perspective: eye at center - forward * this
  float window_lo;              // data units
  float window_hi;
  int lut;                      // CuLut
  float skip_floor;             // stored units: bricks whose max is below are skipped (colour-only); -inf keeps raw outputs exact
  int pad0;
} CuOverview;

#endif
