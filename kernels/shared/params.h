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


// How a volume is shown wherever it appears; one per volume, parallel to
// the CuVolume array. Transfer functions are 256-entry RGBA tables over
// [tf_lo, tf_hi] in data units, alpha per millimetre of ray.
typedef struct CuStyle {
  float window_lo, window_hi;   // data units
  int lut;                      // CuLut when shown alone (slice, MIP)
  int fused_lut;                // CuLut when blended over another volume
  float tf_lo, tf_hi;           // data range of the TF table
  int tf_offset;                // first of its CU_TF_ENTRIES entries in the TF pool
  int modality;                 // CuModality
} CuStyle;

#define CU_TF_ENTRIES 256
enum CuModality { CU_MOD_CT = 0, CU_MOD_PT = 1, CU_MOD_MR = 2, CU_MOD_OTHER = 3 };
enum CuKind { CU_KIND_2D = 0, CU_KIND_3D = 1 };
enum CuStyle3D { CU_3D_MIP = 0, CU_3D_DVR = 1, CU_3D_ISO = 2, CU_3D_FUSION = 3, CU_3D_PET_CT = 4, CU_3D_GHOSTING = 5 };
enum CuStyle2D { CU_2D_SLICE = 0, CU_2D_MIP = 1, CU_2D_MEAN = 2, CU_2D_FUSED = 3 };
#define CU_MAX_CLOSEUP_VOLUMES 4

// One closeup's volume and screen domains (DESIGN.md "3D closeup", "2D
// closeup"), in the one parameter buffer the closeup pass indexes by ID.
typedef struct CuCloseup {
  cu_float4 center;             // xyz: volume-domain centre (world mm); w: size_mm (3D diameter, 2D width)
  cu_float4 right, up, forward; // xyz: world axes; 3D: camera (forward into the screen); 2D: plane axes, forward = normal
  cu_float4 screen;             // xy: screen centre (px); z: 3D radius / 2D width (px); w: 2D height (px)
  cu_int4 volumes;              // indices into the volume arrays, -1 = none (the first is the primary)
  cu_int4 kind;                 // x: CuKind, y: CuStyle3D / CuStyle2D, z: volume count, w: 0
  // Per volume slot: first entry in the TF pool of that volume's table with
  // its opacity already corrected for this closeup's step_mm (so no sample
  // pays for a pow()); -1 for an empty slot.
  cu_int4 tf_step_offsets;
  float mm_per_px;              // k: 3D d / (2 r), 2D d / w
  float step_mm;                // sample spacing along rays and across slabs
  float thickness_mm;           // 2D slab thickness (0: one sample)
  float iso_value;              // 3D iso: data units of the primary volume
  float opacity_cutoff;         // early ray termination (DVR styles)
  float ghost_context;          // ghosting: opacity scale of the context (CT)
  float pad0, pad1;
} CuCloseup;

// Frame-wide values of the closeup pass.
typedef struct CuFrame {
  cu_int4 image;                // width, height (px), closeup count, tile count
  cu_float4 background;         // rgb: closeup background, a: unused
} CuFrame;

// What the composite pass draws for one closeup besides its content:
// outline, border, shadow, fan and anchor marker, all in pixels (y down).
typedef struct CuDecoration {
  cu_float4 outline;            // xy: centre; z: radius (circle) or half width; w: half height (rect) or 0
  cu_float4 shadow;             // xy: centre; z: radius / half width; w: half height
  cu_float4 fan_a, fan_b;       // fan_a.xy: anchor (apex), fan_a.zw: p0; fan_b.xy: p1; fan_b.z: visible (0/1)
  cu_float4 border_rgba;        // border colour
  cu_int4 shape;                // x: CuKind (0 rect, 1 circle); y: 0; z, w: 0
  float shadow_band_px;         // alpha 1 -> 0 across this band inside the shadow's border
  float shadow_alpha;           // peak shadow opacity
  float border_px;              // border width
  float marker_px;              // anchor marker radius
} CuDecoration;

typedef struct CuComposite {
  cu_int4 image;                // width, height, decoration count, 0
  cu_float4 background;         // rgb where the overview misses (the LUT's own background)
  cu_float4 fan_rgba;           // fan colour and opacity
  cu_float4 text_rgba;          // text colour
} CuComposite;

#endif
