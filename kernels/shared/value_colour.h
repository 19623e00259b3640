// The colour of a closeup that shows values through a window and a LUT
// (every 2D style, the 3D MIP): the closeup pass keeps the values in the
// closeup's atlas image and the composite colours them here with the
// closeup's display, so a change of window or LUT alone casts nothing. A
// cast in image space (a preview) colours its values with the same
// functions.
#ifndef CLOSEUP_VALUE_COLOUR_H
#define CLOSEUP_VALUE_COLOUR_H

#include "cl_compat.h"
#include "lut.h"
#include "params.h"

// How closeup (kind, style) on n volumes shown as `sts` (its style slots)
// is coloured: a 2D closeup's shown value (slice, slab MIP or mean) through
// its LUT (fused on one volume: its fused LUT), or fused on several, the
// first anatomy in grey under the first PET through its fused LUT; a 3D
// MIP's max through its LUT; any other 3D style: its colours as cast.
CU_FN CuValueColour value_colour_of(int kind, int style, int n, const CuStyle* sts) {
  CuValueColour vc;
  vc.mode = CU_COLOURS_CAST;
  vc.x_slot = vc.y_slot = -1;
  vc.lut = vc.pet_lut = CU_LUT_GRAY;
  vc.window_lo = vc.pet_window_lo = 0.0f;
  vc.window_hi = vc.pet_window_hi = 1.0f;
  vc.pad0 = vc.pad1 = vc.pad2 = 0;
  if (kind == CU_KIND_3D && style != CU_3D_MIP) return vc;
  vc.mode = CU_COLOURS_VALUE;
  vc.x_slot = 0;
  vc.lut = kind == CU_KIND_2D && style == CU_2D_FUSED ? sts[0].fused_lut : sts[0].lut;
  vc.window_lo = sts[0].window_lo;
  vc.window_hi = sts[0].window_hi;
  if (kind == CU_KIND_3D || style != CU_2D_FUSED || n == 1) return vc;
  vc.mode = CU_COLOURS_FUSED;
  vc.x_slot = -1;
  for (int j = 0; j < n; ++j) {
    if (sts[j].modality == CU_MOD_PT && vc.y_slot < 0) vc.y_slot = j;
    else if (vc.x_slot < 0) vc.x_slot = j;
  }
  if (vc.x_slot >= 0) {
    vc.window_lo = sts[vc.x_slot].window_lo;
    vc.window_hi = sts[vc.x_slot].window_hi;
  }
  if (vc.y_slot >= 0) {
    vc.pet_lut = sts[vc.y_slot].fused_lut;
    vc.pet_window_lo = sts[vc.y_slot].window_lo;
    vc.pet_window_hi = sts[vc.y_slot].window_hi;
  }
  return vc;
}

// The colour of kept values (x, y) (NaN: no sample there) over the
// closeup's background: opaque where a volume shows, the background
// elsewhere. Not for CU_COLOURS_CAST.
CU_FN float3 value_rgb(const CuValueColour* vc, float x, float y, float3 background) {
  if (vc->mode == CU_COLOURS_FUSED) {
    float3 rgb = cu_make_float3(0.0f, 0.0f, 0.0f);
    float a = 0.0f;
    if (!isnan(x)) {
      const float u = window_unit(x, vc->window_lo, vc->window_hi);
      rgb = cu_make_float3(u, u, u);
      a = 1.0f;
    }
    const float u = isnan(y) ? 0.0f : window_unit(y, vc->pet_window_lo, vc->pet_window_hi);
    const float3 l = lut_rgb(vc->pet_lut, u);
    rgb = cu_make_float3(mix(rgb.x, l.x, u), mix(rgb.y, l.y, u), mix(rgb.z, l.z, u));
    return fmax(a, u) > 0.0f ? rgb : background;
  }
  return isnan(x) ? background : lut_rgb(vc->lut, window_unit(x, vc->window_lo, vc->window_hi));
}

#endif
