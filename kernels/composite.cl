// Composite pass (docs/design.md "One frame", step 3): overview, shadows, fans,
// closeup content, borders, anchor markers and text, in that order, each
// shape evaluated analytically per pixel from the parameter buffer with a
// one-pixel anti-aliased edge. Writes an RGBA8 image2d_t: the exported
// image and the viewer's texture are these very pixels.

#include "shared/params.h"
#include "shared/decorations.h"
#include "shared/lut.h"
#include "shared/value_colour.h"

float sd_outline(float4 o, int circle, float px, float py) {
  return circle ? sd_circle(px, py, o.x, o.y, o.z) : sd_box(px, py, o.x, o.y, o.z, o.w);
}

// A closeup cast as a preview (placement CU_PLACEMENT_PREVIEW) holds its
// colours at every second pixel on each axis: pixel (x, y) interpolates
// bilinearly between the four cast pixels around it that show the same
// closeup (weights renormalised over those).
float3 preview_colour(__global const float4* closeups, __global const int* ids, int W, int H, int x, int y, int id) {
  const int x0 = x & ~1, y0 = y & ~1;
  const float fx = 0.5f * (float)(x - x0), fy = 0.5f * (float)(y - y0);
  float3 sum = (float3)(0.0f);
  float wsum = 0.0f;
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) {
      const int sx = x0 + 2 * i, sy = y0 + 2 * j;
      if (sx >= W || sy >= H || ids[sy * W + sx] != id) continue;
      const float w = (i ? fx : 1.0f - fx) * (j ? fy : 1.0f - fy);
      if (w <= 0.0f) continue;
      sum += w * closeups[sy * W + sx].xyz;
      wsum += w;
    }
  if (wsum > 0.0f) return sum / wsum;
  // No cast neighbour of this closeup (a sliver at its edge): the nearest
  // cast pixel of it within the block's neighbourhood.
  for (int dy = -2; dy <= 2; dy += 2)
    for (int dx = -2; dx <= 2; dx += 2) {
      const int sx = x0 + dx, sy = y0 + dy;
      if (sx >= 0 && sy >= 0 && sx < W && sy < H && ids[sy * W + sx] == id) return closeups[sy * W + sx].xyz;
    }
  return closeups[y * W + x].xyz;
}

// Each decoration loop visits only the decorations that can touch the
// pixel's 16 x 16 tile (tile_first / tile_decos, in index order: the host's
// decoration_tiles), so a pixel far from every closeup evaluates none.
__kernel void composite(__global const CuComposite* comp_in, __global const CuDecoration* decos,
                        __global const int* tile_first, __global const int* tile_decos,
                        __global const uchar4* overview, __global const float* overview_values,
                        __global const int* ids,
                        __global const float4* closeups, __global const uchar2* text,
                        __global const int4* placement, __global const float4* atlas,
                        __global const CuValueColour* value_colours, __write_only image2d_t out) {
  const CuComposite comp = *comp_in;
  const int x = (int)get_global_id(0), y = (int)get_global_id(1);
  if (x >= comp.width || y >= comp.height) return;
  const int o = y * comp.width + x;
  const float px = (float)x + 0.5f, py = (float)y + 0.5f;
  const int tile = (y >> 4) * ((comp.width + 15) >> 4) + (x >> 4);
  const int first = tile_first[tile], last = tile_first[tile + 1];

  // 1. Overview, over the LUT's background where rays missed; while it
  //    rotates it is cast at a reduced resolution (overview_shift), each of
  //    its pixels covering a 2^shift-pixel square block.
  const int s = comp.overview_shift, ow = (comp.width + (1 << s) - 1) >> s;
  //    Its colour is the window and LUT applied here to the cast's max
  //    value (alpha from the cast: 0 where the ray missed; a NaN value
  //    where every sample lay below the cast's floor, the window's low
  //    end), quantised to 8 bits as the cast's own colours are.
  const int oi = (y >> s) * ow + (x >> s);
  const float oa = (float)overview[oi].w / 255.0f;
  const float ov = overview_values[oi];
  const float3 orgb = lut_rgb(comp.lut, isnan(ov) ? 0.0f : window_unit(ov, comp.window_lo, comp.window_hi));
  float3 rgb = mix(comp.background.xyz, convert_float3(convert_uchar3_sat_rte(orgb * 255.0f)) / 255.0f, oa);

  // 2. Shadows (soft: alpha falls linearly across the visible band).
  for (int k = first; k < last; ++k) {
    const int i = tile_decos[k];
    const CuDecoration d = decos[i];
    const float sd = sd_outline(d.shadow, d.kind, px, py);
    if (sd >= 0.0f) continue;
    const float a = d.shadow_alpha * clamp(-sd / fmax(d.shadow_band_px, 1e-3f), 0.0f, 1.0f);
    rgb = mix(rgb, (float3)(0.0f), a);
  }
  // 3. Fans.
  for (int k = first; k < last; ++k) {
    const int i = tile_decos[k];
    const CuDecoration d = decos[i];
    if (!d.fan_visible) continue;
    // Beyond a pixel outside its bounding box a fan covers nothing (the
    // distance to a triangle is costly; most pixels are far from every fan).
    if (px < fmin(d.fan_a.x, fmin(d.fan_a.z, d.fan_b.x)) - 1.0f || px > fmax(d.fan_a.x, fmax(d.fan_a.z, d.fan_b.x)) + 1.0f ||
        py < fmin(d.fan_a.y, fmin(d.fan_a.w, d.fan_b.y)) - 1.0f || py > fmax(d.fan_a.y, fmax(d.fan_a.w, d.fan_b.y)) + 1.0f)
      continue;
    const float sd = sd_triangle(px, py, d.fan_a.x, d.fan_a.y, d.fan_a.z, d.fan_a.w, d.fan_b.x, d.fan_b.y);
    rgb = mix(rgb, comp.fan_rgba.xyz, comp.fan_rgba.w * d.fade * coverage(sd));
  }
  // 4. Closeup content, anti-aliased against the outline of the closeup
  //    on top: its cached image placed where the closeup is now
  //    (placement: first float4 in the atlas, top-left pixel, width and
  //    height packed as w | h << 16), else what the closeup pass wrote
  //    where the ID is set (offset -1). An image that keeps values
  //    (value_colours[id], shared/value_colour.h) is coloured here with
  //    the closeup's window and LUT.
  const int id = ids[o];
  if (id >= 0) {
    const CuDecoration d = decos[id];
    const float sd = sd_outline(d.outline, d.kind, px, py);
    const int4 pl = placement[id];
    const int ax = x - pl.y, ay = y - pl.z, aw = pl.w & 0xFFFF, ah = pl.w >> 16;
    float3 c;
    if (pl.x >= 0 && ax >= 0 && ay >= 0 && ax < aw && ay < ah) {
      const float4 kept = atlas[pl.x + ay * aw + ax];
      const CuValueColour vc = value_colours[id];
      const float3 background = (float3)(CU_CLOSEUP_BACKGROUND_R, CU_CLOSEUP_BACKGROUND_G, CU_CLOSEUP_BACKGROUND_B);
      c = vc.mode == CU_COLOURS_CAST ? kept.xyz : value_rgb(&vc, kept.x, kept.y, background);
    } else {
      c = pl.x == CU_PLACEMENT_PREVIEW ? preview_colour(closeups, ids, comp.width, comp.height, x, y, id)
                                       : closeups[o].xyz;
    }
    rgb = mix(rgb, c, d.fade * coverage(sd));
  }
  // 5. Borders, and 6. anchor markers (a dot with a dark ring).
  for (int k = first; k < last; ++k) {
    const int i = tile_decos[k];
    const CuDecoration d = decos[i];
    const float sd = sd_outline(d.outline, d.kind, px, py);
    // A band of border_px centred on the outline.
    const float b = coverage(fabs(sd) - 0.5f * d.border_px);
    // Only where this closeup is on top, or outside every closeup.
    if (b > 0.0f && (id < 0 || id <= i)) rgb = mix(rgb, d.border_rgba.xyz, d.border_rgba.w * d.fade * b);
  }
  for (int k = first; k < last; ++k) {
    const int i = tile_decos[k];
    const CuDecoration d = decos[i];
    const float sd = sd_circle(px, py, d.fan_a.x, d.fan_a.y, d.marker_px);
    rgb = mix(rgb, (float3)(0.05f), coverage(sd - 1.0f));
    rgb = mix(rgb, d.border_rgba.xyz, coverage(sd));
  }
  // 7. Text: coverage rasterised on the host (OpenImageIO + FreeType), x a
  //    dark halo that keeps it readable on any background, y the glyphs.
  const uchar2 t = text[o];
  rgb = mix(rgb, (float3)(0.0f), 0.75f * (float)t.x / 255.0f);
  rgb = mix(rgb, comp.text_rgba.xyz, comp.text_rgba.w * (float)t.y / 255.0f);
  // RGBA8 (CL_UNORM_INT8): the exported image's pixels, and the viewer's GL
  // texture itself where the device shares with GL.
  write_imagef(out, (int2)(x, y), (float4)(clamp(rgb, 0.0f, 1.0f), 1.0f));
}
