// The brick grid, written once for the host's brick min/max grid
// (host/core/volume.h), the device's bricked voxel layout
// (kernels/shared/sampling.h) and the kernels' brick skipping. 16^3 bricks
// beat 8^3 and 32^3 on PoCL (docs/design.md). Plain C: no includes.
#ifndef CLOSEUP_BRICKS_H
#define CLOSEUP_BRICKS_H

#define CU_BRICK_SHIFT 4
#define CU_BRICK (1 << CU_BRICK_SHIFT)  // brick edge (voxels)
// A stored brick has a one-voxel apron on its high side (sampling.h).
#define CU_BRICK_STORED (CU_BRICK + 1)
#define CU_BRICK_VOXELS (CU_BRICK_STORED * CU_BRICK_STORED * CU_BRICK_STORED)
// A coarse cell holds 4^3 bricks (64^3 voxels): the min and max of its
// bricks, so that a MIP ray leaves empty space in one step
// (host/gpu/device_volumes.h). Coarse dims = ceil(brick dims / 4).
#define CU_COARSE_SHIFT 2
#define CU_NO_COARSE 0xffffffffu  // CuVolume::coarse_offset of a volume without the coarse level

#endif
