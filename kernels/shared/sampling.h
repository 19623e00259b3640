// The bricked voxel layout of the device (docs/design.md); the trilinear
// sampling over it, clamped to the edge voxels, is packet_trilinear in
// kernels/packet_march.h.
//
// Device layout: voxels are stored brick by brick (CU_BRICK^3 bricks, shared/bricks.h, x fastest
// inside a brick, bricks x fastest), each brick with a one-voxel apron on
// its high side holding the next voxel, clamped to the volume's edge. All
// eight corners of a trilinear cell then lie in one CU_BRICK_STORED^3 block at fixed
// offsets, so an oblique ray's samples stay within a few kilobytes and no
// edge test is needed per sample. The brick and voxel offsets are written
// once for every lane width (sampling_lanes.h); here at the scalar width.
#ifndef CLOSEUP_SAMPLING_H
#define CLOSEUP_SAMPLING_H

#include "bricks.h"
#include "cl_compat.h"
#include "lanes.h"

#include "lane_scalar.h"
#include "sampling_lanes.h"

#endif
