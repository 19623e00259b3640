// The parameter structs are written once in kernels/shared/params.h; these
// checks pin the layout the kernels see (tests/param_layout_test.cpp has a
// kernel report its own sizeof/offsetof and compares with the host's).
#include <cstddef>

#include "kernels/shared/params.h"

static_assert(sizeof(cu_float4) == 16 && alignof(cu_float4) == 16);
static_assert(sizeof(CuVolume) == 112);
static_assert(offsetof(CuVolume, dims) == 48);
static_assert(offsetof(CuVolume, brick_dims) == 64);
static_assert(offsetof(CuVolume, voxel_offset) == 80);
static_assert(offsetof(CuVolume, value_scale) == 88);
static_assert(offsetof(CuVolume, min_spacing_mm) == 96);
static_assert(sizeof(CuOverview) == 128);
static_assert(offsetof(CuOverview, width) == 64);
static_assert(offsetof(CuOverview, perspective) == 72);
static_assert(offsetof(CuOverview, volume) == 76);
static_assert(offsetof(CuOverview, pixel_mm) == 80);
static_assert(offsetof(CuOverview, lut) == 100);
static_assert(offsetof(CuOverview, skip_floor) == 104);
static_assert(sizeof(CuStyle) == 64);
static_assert(offsetof(CuStyle, shade) == 32);
static_assert(offsetof(CuStyle, gradient_scale) == 52);
static_assert(offsetof(CuStyle, tf_offset) == 24);
static_assert(sizeof(CuCloseup) == 176);
static_assert(offsetof(CuCloseup, volumes) == 64);
static_assert(offsetof(CuCloseup, tf_step_offsets) == 80);
static_assert(offsetof(CuCloseup, styles) == 96);
static_assert(offsetof(CuCloseup, screen_x) == 112);
static_assert(offsetof(CuCloseup, radius_px) == 120);
static_assert(offsetof(CuCloseup, size_mm) == 132);
static_assert(offsetof(CuCloseup, kind) == 136);
static_assert(offsetof(CuCloseup, style) == 140);
static_assert(offsetof(CuCloseup, volume_count) == 144);
static_assert(offsetof(CuCloseup, mm_per_px) == 148);
static_assert(offsetof(CuCloseup, ghost_kappa) == 168);
static_assert(offsetof(CuCloseup, ghost_falloff_mm) == 172);
static_assert(sizeof(CuFrame) == 48);
static_assert(offsetof(CuFrame, background) == 0);
static_assert(offsetof(CuFrame, width) == 16);
static_assert(offsetof(CuFrame, closeup_count) == 24);
static_assert(offsetof(CuFrame, tile_count) == 28);
static_assert(offsetof(CuFrame, preview_shift) == 32);
static_assert(sizeof(CuDecoration) == 112);
static_assert(offsetof(CuDecoration, kind) == 80);
static_assert(offsetof(CuDecoration, fan_visible) == 84);
static_assert(offsetof(CuDecoration, shadow_band_px) == 88);
static_assert(offsetof(CuDecoration, marker_px) == 100);
static_assert(sizeof(CuComposite) == 80);
static_assert(offsetof(CuComposite, window_lo) == 64);
static_assert(offsetof(CuComposite, text_rgba) == 32);
static_assert(offsetof(CuComposite, width) == 48);
static_assert(offsetof(CuComposite, decoration_count) == 56);
