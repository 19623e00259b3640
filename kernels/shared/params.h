// Parameter structs shared by host and kernels, written once. Members are
// 16-byte vectors first, then 4-byte scalars, padded to a multiple of 16, so
// the layout is the same under OpenCL C and C++; host/gpu/param_layout.cpp
// static_asserts sizes and offsets and a test has a kernel report them.
// Every field says one thing: a 4-vector only holds the four components of
// one quantity, never unrelated values packed into its lanes.
#ifndef CLOSEUP_PARAMS_H
#define CLOSEUP_PARAMS_H

#include "cl_compat.h"
#include "enums.h"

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
  cu_uint coarse_offset;        // first coarse cell (shared/bricks.h) in the brick pool; CU_NO_COARSE: none
  float pad1;
  // 1: the MIP cell walk (mip_refine.h) looks bricks up and crosses those that
  // cannot raise the max; 0: it walks every cell (walk_skips_bricks, host).
  int walk_skips_bricks;
} CuVolume;

// Each struct is followed by its fields in order (CU_PARAM_STRUCTS below:
// the one list the layout checks are generated from).
#define CU_VOLUME_FIELDS(F) \
  F(CuVolume, world_to_index) \
  F(CuVolume, dims) \
  F(CuVolume, brick_dims) \
  F(CuVolume, voxel_offset) \
  F(CuVolume, brick_offset) \
  F(CuVolume, value_scale) \
  F(CuVolume, value_offset) \
  F(CuVolume, min_spacing_mm) \
  F(CuVolume, coarse_offset) \
  F(CuVolume, pad1) \
  F(CuVolume, walk_skips_bricks)

// The refined MIP's tolerance (the overview): a cell is solved only where
// its corners exceed the running max by more than this fraction of the
// volume's range. MIP closeups and slab maxima are exact (their kept values
// serve any window).
#define CU_REFINE_TOLERANCE 5e-4f

// The overview camera and pass settings (docs/design.md "Overview camera").
typedef struct CuOverview {
  cu_float4 center;             // xyz: world point at the image centre (mm)
  cu_float4 right, up, forward; // xyz: unit camera axes in world space
  int width, height;            // image size (px)
  int perspective;              // 0: orthographic, 1: perspective (eye_distance_mm)
  int volume;                   // index into the CuVolume array
  float pixel_mm;               // s = fov_mm / width
  float step_mm;                // sample spacing along a ray (mm)
  float eye_distance_mm;        // perspective: eye at center - forward * this
  float window_lo;              // data units
  float window_hi;
  int lut;                      // CuLut
  float skip_floor;             // stored units: bricks whose max is below are skipped (colour-only); -inf keeps raw outputs exact
  // Stored units: a ray whose max reaches this stops (the volume's own max:
  // nothing ahead can raise it, so no output changes); +inf never stops.
  float done_at;
  // Stored units: the refined MIP solves a cell only where its corners
  // exceed the running max by more than this (0: exact; unused sampled).
  float refine_tolerance;
  int pad0, pad1, pad2;
} CuOverview;
#define CU_OVERVIEW_FIELDS(F) \
  F(CuOverview, center) \
  F(CuOverview, right) \
  F(CuOverview, up) \
  F(CuOverview, forward) \
  F(CuOverview, width) \
  F(CuOverview, height) \
  F(CuOverview, perspective) \
  F(CuOverview, volume) \
  F(CuOverview, pixel_mm) \
  F(CuOverview, step_mm) \
  F(CuOverview, eye_distance_mm) \
  F(CuOverview, window_lo) \
  F(CuOverview, window_hi) \
  F(CuOverview, lut) \
  F(CuOverview, skip_floor) \
  F(CuOverview, done_at) \
  F(CuOverview, refine_tolerance) \
  F(CuOverview, pad0) \
  F(CuOverview, pad1) \
  F(CuOverview, pad2)


// How a volume is shown: first one per volume, parallel to the CuVolume
// array (its style wherever it appears), then one per closeup display
// override (CuCloseup::styles points at either). Transfer functions are 256-entry RGBA tables over
// [tf_lo, tf_hi] in data units, alpha per millimetre of ray.
typedef struct CuStyle {
  float window_lo, window_hi;   // data units
  int lut;                      // CuLut when shown alone (slice, MIP)
  int fused_lut;                // CuLut when blended over another volume
  float tf_lo, tf_hi;           // data range of the TF table
  int tf_offset;                // first of its CU_TF_ENTRIES entries in the TF pool
  int modality;                 // CuModality
  // Shaded volume rendering (shared/shading.h): Blinn-Phong with a headlight
  // from the sample's world gradient, when `shade` is 1.
  int shade;                    // 0: the TF colour as it is; 1: shaded
  float ambient, diffuse, specular, shininess;
  // Gradient-magnitude opacity modulation: extinction scaled by
  // min(1, |gradient| / gradient_scale) (data units per mm); 0: off.
  float gradient_scale;
  int pad0, pad1;
} CuStyle;
#define CU_STYLE_FIELDS(F) \
  F(CuStyle, window_lo) \
  F(CuStyle, window_hi) \
  F(CuStyle, lut) \
  F(CuStyle, fused_lut) \
  F(CuStyle, tf_lo) \
  F(CuStyle, tf_hi) \
  F(CuStyle, tf_offset) \
  F(CuStyle, modality) \
  F(CuStyle, shade) \
  F(CuStyle, ambient) \
  F(CuStyle, diffuse) \
  F(CuStyle, specular) \
  F(CuStyle, shininess) \
  F(CuStyle, gradient_scale) \
  F(CuStyle, pad0) \
  F(CuStyle, pad1)

#define CU_TF_ENTRIES 256
#define CU_MAX_CLOSEUP_VOLUMES 4

// One closeup's volume and screen domains (docs/design.md "3D closeup", "2D
// closeup"), in the one parameter buffer the closeup pass indexes by ID.
typedef struct CuCloseup {
  cu_float4 center;             // xyz: volume-domain centre c (world mm)
  cu_float4 right, up, forward; // xyz: world axes; 3D: camera (forward into the screen); 2D: plane axes, forward = normal
  cu_int4 volumes;              // per slot: index into the volume arrays, -1 = none (slot 0 is the primary)
  // Per volume slot: first entry in the TF pool of that volume's table with
  // its opacity already corrected for this closeup's step_mm (so no sample
  // pays for a pow()); -1 for an empty slot.
  cu_int4 tf_step_offsets;
  // Per volume slot: index into the CuStyle array of how this closeup shows
  // that volume: the volume's own style (the same index as `volumes`), or
  // an entry of this closeup's own display (window, LUT, TF per closeup);
  // -1 for an empty slot.
  cu_int4 styles;
  float screen_x, screen_y;     // screen-domain centre (cx, cy) (px, y down)
  float radius_px;              // 3D: circle radius r (px)
  float width_px, height_px;    // 2D: rectangle size (w, h) (px)
  float size_mm;                // d: 3D sphere diameter, 2D width of the shown section (mm)
  int kind;                     // CuKind
  int style;                    // CuStyle3D (3D) or CuStyle2D (2D)
  int volume_count;             // volume slots in use, 1..CU_MAX_CLOSEUP_VOLUMES
  float mm_per_px;              // k: 3D d / (2 r), 2D d / w
  float step_mm;                // sample spacing along rays and across slabs
  float thickness_mm;           // 2D slab thickness (0: one sample)
  float iso_value;              // 3D iso: data units of the primary volume
  float opacity_cutoff;         // early ray termination (DVR styles)
  // Ghosting (shared/shading.h ghost_factor): the context's extinction is
  // scaled by (1 - |n.v|)^ghost_kappa, faded out with the distance from the
  // closeup's centre over ghost_falloff_mm.
  float ghost_kappa;
  float ghost_falloff_mm;
  // The compositing styles' adaptive step (shared/classify.h): the TF's
  // variation over a sample's cell above which its step and its neighbours'
  // are sampled again at CU_SUB_STEPS sub-steps; 0: the fixed step.
  float refine_bound;
  float pad1, pad2, pad3;
} CuCloseup;
#define CU_CLOSEUP_FIELDS(F) \
  F(CuCloseup, center) \
  F(CuCloseup, right) \
  F(CuCloseup, up) \
  F(CuCloseup, forward) \
  F(CuCloseup, volumes) \
  F(CuCloseup, tf_step_offsets) \
  F(CuCloseup, styles) \
  F(CuCloseup, screen_x) \
  F(CuCloseup, screen_y) \
  F(CuCloseup, radius_px) \
  F(CuCloseup, width_px) \
  F(CuCloseup, height_px) \
  F(CuCloseup, size_mm) \
  F(CuCloseup, kind) \
  F(CuCloseup, style) \
  F(CuCloseup, volume_count) \
  F(CuCloseup, mm_per_px) \
  F(CuCloseup, step_mm) \
  F(CuCloseup, thickness_mm) \
  F(CuCloseup, iso_value) \
  F(CuCloseup, opacity_cutoff) \
  F(CuCloseup, ghost_kappa) \
  F(CuCloseup, ghost_falloff_mm) \
  F(CuCloseup, refine_bound) \
  F(CuCloseup, pad1) \
  F(CuCloseup, pad2) \
  F(CuCloseup, pad3)

// The closeup background: a closeup is an opaque window over this colour
// (rgb in [0, 1]).
#define CU_CLOSEUP_BACKGROUND_R 0.06f
#define CU_CLOSEUP_BACKGROUND_G 0.06f
#define CU_CLOSEUP_BACKGROUND_B 0.07f

// The composite's placement of a closeup cast as a preview (every second
// pixel, interpolated) rather than found in the atlas (offset >= 0) or
// cast in full (-1).
#define CU_PLACEMENT_PREVIEW (-2)

// Frame-wide values of the closeup pass.
typedef struct CuFrame {
  cu_float4 background;         // rgb: closeup background (CU_CLOSEUP_BACKGROUND_*), a: unused
  int width, height;            // image size (px)
  int closeup_count;            // entries in the CuCloseup buffer
  int tile_count;               // CU_TILE^2-pixel tiles in the tile list (work-groups)
  int preview_shift;            // colours of every 2^shift-th pixel per axis (a preview), tiles in that grid
  int pad_[3];
} CuFrame;
#define CU_FRAME_FIELDS(F) \
  F(CuFrame, background) \
  F(CuFrame, width) \
  F(CuFrame, height) \
  F(CuFrame, closeup_count) \
  F(CuFrame, tile_count) \
  F(CuFrame, preview_shift) \
  F(CuFrame, pad_)

// What the composite pass draws for one closeup besides its content:
// outline, border, shadow, fan and anchor marker, all in pixels (y down).
typedef struct CuDecoration {
  cu_float4 outline;            // xy: centre; z: radius (circle) or half width; w: half height (rect) or 0
  cu_float4 shadow;             // xy: centre; z: radius / half width; w: half height
  cu_float4 fan_a, fan_b;       // fan_a.xy: anchor (apex), fan_a.zw: p0; fan_b.xy: p1, zw: 0
  cu_float4 border_rgba;        // border colour
  int kind;                     // CuKind: CU_KIND_2D is a rectangle, CU_KIND_3D a circle
  int fan_visible;              // 0 when the anchor lies inside the closeup (no fan)
  float shadow_band_px;         // alpha 1 -> 0 across this band inside the shadow's border
  float shadow_alpha;           // peak shadow opacity
  float border_px;              // border width
  float marker_px;              // anchor marker radius
  float fade;                   // opacity of its content, border and fan: < 1 when its anchor turned behind the body
  int pad1;
} CuDecoration;
#define CU_DECORATION_FIELDS(F) \
  F(CuDecoration, outline) \
  F(CuDecoration, shadow) \
  F(CuDecoration, fan_a) \
  F(CuDecoration, fan_b) \
  F(CuDecoration, border_rgba) \
  F(CuDecoration, kind) \
  F(CuDecoration, fan_visible) \
  F(CuDecoration, shadow_band_px) \
  F(CuDecoration, shadow_alpha) \
  F(CuDecoration, border_px) \
  F(CuDecoration, marker_px) \
  F(CuDecoration, fade) \
  F(CuDecoration, pad1)

typedef struct CuComposite {
  cu_float4 background;         // rgb where the overview misses (the LUT's own background)
  cu_float4 fan_rgba;           // fan colour and opacity
  cu_float4 text_rgba;          // text colour
  int width, height;            // image size (px)
  int overview_shift;           // the overview buffer is 1 / 2^shift of the image's size per axis (preview)
  // The overview's window (data units) and LUT: the composite colours the
  // overview's kept max values, so a change of colour alone casts nothing.
  float window_lo, window_hi;
  int lut;                      // CuLut
  int pad_[2];
} CuComposite;
#define CU_COMPOSITE_FIELDS(F) \
  F(CuComposite, background) \
  F(CuComposite, fan_rgba) \
  F(CuComposite, text_rgba) \
  F(CuComposite, width) \
  F(CuComposite, height) \
  F(CuComposite, overview_shift) \
  F(CuComposite, window_lo) \
  F(CuComposite, window_hi) \
  F(CuComposite, lut) \
  F(CuComposite, pad_)

// How the composite colours a closeup's image. Every 2D style and the 3D
// MIP show values through a window and a LUT: their images in the atlas
// keep those values, not colours, so a change of window or LUT alone casts
// nothing (shared/value_colour.h). x is the shown volume's value (fused:
// the anatomy's), y the fused PET's; NaN where no sample lies in the box.
#define CU_COLOURS_CAST 0   // the image holds colours (the other 3D styles)
#define CU_COLOURS_VALUE 1  // rgb = LUT(window(x))
#define CU_COLOURS_FUSED 2  // x in grey, y through its LUT over it
typedef struct CuValueColour {
  int mode;                     // CU_COLOURS_*
  int x_slot, y_slot;           // the closeup's volume slots x and y come from (-1: none)
  int lut;                      // CuLut of x (value mode)
  float window_lo, window_hi;   // x's window (data units)
  int pet_lut;                  // fused: CuLut of y
  float pet_window_lo, pet_window_hi;  // fused: y's window (data units)
  int pad0, pad1, pad2;
} CuValueColour;
#define CU_VALUE_COLOUR_FIELDS(F) \
  F(CuValueColour, mode) \
  F(CuValueColour, x_slot) \
  F(CuValueColour, y_slot) \
  F(CuValueColour, lut) \
  F(CuValueColour, window_lo) \
  F(CuValueColour, window_hi) \
  F(CuValueColour, pet_lut) \
  F(CuValueColour, pet_window_lo) \
  F(CuValueColour, pet_window_hi) \
  F(CuValueColour, pad0) \
  F(CuValueColour, pad1) \
  F(CuValueColour, pad2)

// Each parameter struct with its field list: S(struct, FIELDS) where
// FIELDS(F) expands F(struct, field) for every field. Add a field to a
// struct and to its list together; the host's static asserts name a field
// that is missing from the list or padded.
#define CU_PARAM_STRUCTS(S) \
  S(CuVolume, CU_VOLUME_FIELDS) \
  S(CuOverview, CU_OVERVIEW_FIELDS) \
  S(CuStyle, CU_STYLE_FIELDS) \
  S(CuCloseup, CU_CLOSEUP_FIELDS) \
  S(CuFrame, CU_FRAME_FIELDS) \
  S(CuDecoration, CU_DECORATION_FIELDS) \
  S(CuComposite, CU_COMPOSITE_FIELDS) \
  S(CuValueColour, CU_VALUE_COLOUR_FIELDS)

#endif
