// Reports the device compiler's sizes and offsets of the parameter structs,
// so a test can compare them with the host's (tests/param_layout_test.cpp).
#include "shared/params.h"

#define OFF(base, field) (int)((__global const char*)&(base)->field - (__global const char*)(base))

__kernel void layout_report(__global const CuVolume* v, __global const CuOverview* ov,
                            __global const CuStyle* st, __global const CuCloseup* cu,
                            __global const CuFrame* fr, __global const CuDecoration* de,
                            __global const CuComposite* co, __global int* out) {
  int i = 0;
  out[i++] = (int)sizeof(CuVolume);
  out[i++] = OFF(v, dims);
  out[i++] = OFF(v, brick_dims);
  out[i++] = OFF(v, voxel_offset);
  out[i++] = OFF(v, value_scale);
  out[i++] = OFF(v, min_spacing_mm);
  out[i++] = (int)sizeof(CuOverview);
  out[i++] = OFF(ov, width);
  out[i++] = OFF(ov, perspective);
  out[i++] = OFF(ov, volume);
  out[i++] = OFF(ov, pixel_mm);
  out[i++] = OFF(ov, lut);
  out[i++] = OFF(ov, skip_floor);
  out[i++] = (int)sizeof(CuStyle);
  out[i++] = OFF(st, tf_offset);
  out[i++] = OFF(st, modality);
  out[i++] = (int)sizeof(CuCloseup);
  out[i++] = OFF(cu, volumes);
  out[i++] = OFF(cu, tf_step_offsets);
  out[i++] = OFF(cu, styles);
  out[i++] = OFF(cu, screen_x);
  out[i++] = OFF(cu, radius_px);
  out[i++] = OFF(cu, size_mm);
  out[i++] = OFF(cu, kind);
  out[i++] = OFF(cu, style);
  out[i++] = OFF(cu, volume_count);
  out[i++] = OFF(cu, mm_per_px);
  out[i++] = OFF(cu, ghost_kappa);
  out[i++] = (int)sizeof(CuFrame);
  out[i++] = OFF(fr, background);
  out[i++] = OFF(fr, width);
  out[i++] = OFF(fr, closeup_count);
  out[i++] = OFF(fr, tile_count);
  out[i++] = (int)sizeof(CuDecoration);
  out[i++] = OFF(de, kind);
  out[i++] = OFF(de, fan_visible);
  out[i++] = OFF(de, shadow_band_px);
  out[i++] = OFF(de, marker_px);
  out[i++] = (int)sizeof(CuComposite);
  out[i++] = OFF(co, text_rgba);
  out[i++] = OFF(co, width);
  out[i++] = OFF(co, decoration_count);
  out[i++] = -1;  // end marker
}
