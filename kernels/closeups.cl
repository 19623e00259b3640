// Closeup pass: every closeup, 2D and 3D, in one dispatch over the
// CU_TILE x CU_TILE tiles they cover (docs/design.md "One frame", step 2). Each work-item reads its
// pixel's closeup ID, fetches that closeup's parameters from the one
// parameter buffer, builds its ray (3D: through the spherical volume domain,
// analytically) or slice point (2D), and runs the closeup's style on its
// volumes, each sampled through its own affine. Every style is one march of
// kernels/packet_march.h, run at the device's packet width: PACKET rays in
// lockstep on CPUs, one ray per work-item (PACKET=1) on GPUs, so the GPU
// runs the very code the CPU tests test.

#include "shared/params.h"
#include "shared/ray.h"
#include "shared/closeup_ray.h"
#include "shared/sampling.h"
#include "shared/lut.h"
#include "shared/value_colour.h"
#include "shared/classify.h"
#include "shared/shading.h"

#include "mip_refine.h"

// The marches this build holds (CuMarch bits, shared/enums.h); the host
// builds a program whose marches cover every closeup it casts.
#ifndef CU_MARCHES
#define CU_MARCHES CU_MARCH_ALL
#endif
#define CU_HAS(march) ((CU_MARCHES & (march)) != 0)

// Which closeup covers each pixel of the listed tiles (one work-group of
// CU_TILE x CU_TILE work-items per tile): the last in the list wins (it is
// drawn on top). The same buffer answers picking.
__kernel void closeup_ids(__global const CuFrame* frame_in, __global const CuCloseup* closeups,
                          __global const int2* tiles, __global int* ids) {
  const CuFrame frame = *frame_in;
  const int2 tile = tiles[get_group_id(0)];
  const int px = tile.x * CU_TILE + (int)get_local_id(0), py = tile.y * CU_TILE + (int)get_local_id(1);
  if (px >= frame.width || py >= frame.height) return;
  int id = -1;
  for (int i = 0; i < frame.closeup_count; ++i) {
    const CuCloseup cu = closeups[i];
    const float2 off = closeup_pixel_offset(px, py, cu.screen_x, cu.screen_y);
    const bool in = cu.kind == CU_KIND_3D ? off.x * off.x + off.y * off.y <= cu.radius_px * cu.radius_px
                                          : fabs(off.x) <= 0.5f * cu.width_px && fabs(off.y) <= 0.5f * cu.height_px;
    if (in) id = i;
  }
  ids[py * frame.width + px] = id;
}

// The closeup's volume slots and their styles, fetched once.
void closeup_volumes(const CuCloseup* cu, __global const CuVolume* volumes, __global const CuStyle* styles_in,
                     CuVolume* vols, CuStyle* styles) {
  for (int j = 0; j < cu->volume_count; ++j) {
    const int vi = j == 0 ? cu->volumes.x : j == 1 ? cu->volumes.y : j == 2 ? cu->volumes.z : cu->volumes.w;
    const int si = j == 0 ? cu->styles.x : j == 1 ? cu->styles.y : j == 2 ? cu->styles.z : cu->styles.w;
    vols[j] = volumes[vi];
    styles[j] = styles_in[si];
  }
}

// Where a cast writes: image pixel (px, py) lands at out[(py - oy) *
// stride + (px - ox)] (the whole image: ox = oy = 0, stride its width; a
// closeup's own image: its box's top-left pixel and its width). A
// closeup's own image keeps the values of the styles the composite
// colours (keeps_values: its atlas image, shared/value_colour.h).
typedef struct {
  __global float4* out;
  int stride, ox, oy;
  int keeps_values;
} CastTarget;

// The packet's premultiplied colours over the closeup's background, for
// the lanes in closeup `id`.
void store_over_background(CastTarget t, int px0, int py0, int s, const int* id_a, int id, float3 background,
                           const float* r, const float* g, const float* b, const float* a) {
  for (int l = 0; l < LANES; ++l) {
    if (id_a[l] != id) continue;
    const int px = px0 + ((l % PACKET_W) << s), py = py0 + ((l / PACKET_W) << s);
    t.out[(py - t.oy) * t.stride + (px - t.ox)] =
        (float4)((float3)(r[l], g[l], b[l]) + (1.0f - a[l]) * background, 1.0f);
  }
}

// The packet's kept values (x, y) for the lanes in closeup `id`: as they
// are where the target keeps values, else coloured by `vc` over the
// closeup's background.
void store_values(CastTarget t, int px0, int py0, int s, const int* id_a, int id, const CuValueColour* vc,
                  float3 background, const float* x, const float* y) {
  for (int l = 0; l < LANES; ++l) {
    if (id_a[l] != id) continue;
    const int px = px0 + ((l % PACKET_W) << s), py = py0 + ((l / PACKET_W) << s);
    t.out[(py - t.oy) * t.stride + (px - t.ox)] =
        t.keeps_values ? (float4)(x[l], y[l], 0.0f, 1.0f) : (float4)(value_rgb(vc, x[l], y[l], background), 1.0f);
  }
}

// The packet's rays in each of a closeup's volumes (lane l of volume j at
// j * LANES + l, index space) and each lane's lattice range, empty for lanes
// outside closeup `id`. 3D: rays from the closeup's plane along its forward
// axis over the sphere's chord, clipped to the primary volume's box unless
// the style combines volumes (`whole_chord`: each volume is then absent
// outside its own box); 2D: the
// slice points and the slab direction (slab_march takes the slab's samples
// itself; the range only marks the closeup's lanes).
typedef struct {
  float ox[CU_MAX_CLOSEUP_VOLUMES * LANES], oy[CU_MAX_CLOSEUP_VOLUMES * LANES], oz[CU_MAX_CLOSEUP_VOLUMES * LANES];
  float dx[CU_MAX_CLOSEUP_VOLUMES * LANES], dy[CU_MAX_CLOSEUP_VOLUMES * LANES], dz[CU_MAX_CLOSEUP_VOLUMES * LANES];
  int k0[LANES], k1[LANES];
  int kmin, kmax;
  float t0[LANES], t1[LANES];  // 3D: the chord marched (NaN: none)
  float rho2[LANES];  // 3D: each lane's squared distance (mm^2) from the closeup's centre, in its plane
} PacketRays;

void packet_rays(const CuCloseup* cu, int n, const CuVolume* vols, const int* id_a, int id, int px0, int py0, int s,
                 bool whole_chord, PacketRays* pr) {
  float3 di[CU_MAX_CLOSEUP_VOLUMES];
  for (int j = 0; j < n; ++j)
    di[j] = affine_vector(vols[j].world_to_index[0], vols[j].world_to_index[1], vols[j].world_to_index[2],
                          cu->forward.xyz);
  const float k = cu->mm_per_px, R = 0.5f * cu->size_mm, dt = cu->step_mm;
  pr->kmin = CU_NO_SAMPLE;
  pr->kmax = -CU_NO_SAMPLE;
  for (int l = 0; l < LANES; ++l) {
    const float2 off = closeup_pixel_offset(px0 + ((l % PACKET_W) << s), py0 + ((l / PACKET_W) << s), cu->screen_x, cu->screen_y);
    const float3 o = closeup_plane_point(cu->center.xyz, cu->right.xyz, cu->up.xyz, off, k);
    pr->rho2[l] = (off.x * off.x + off.y * off.y) * k * k;
    for (int j = 0; j < n; ++j) {
      const float3 oi = affine_point(vols[j].world_to_index[0], vols[j].world_to_index[1], vols[j].world_to_index[2], o);
      const int i = j * LANES + l;
      pr->ox[i] = oi.x, pr->oy[i] = oi.y, pr->oz[i] = oi.z;
      pr->dx[i] = di[j].x, pr->dy[i] = di[j].y, pr->dz[i] = di[j].z;
    }
    bool hit = id_a[l] == id;
    float t0 = 0.0f, t1 = 0.0f;
    if (cu->kind == CU_KIND_3D) {
      float chord = 0.0f;
      hit = hit && closeup_sphere_chord(off, k, R, &chord);
      t0 = -chord, t1 = chord;
      if (hit && !whole_chord)
        hit = ray_index_box((float3)(pr->ox[l], pr->oy[l], pr->oz[l]), di[0], vols[0].dims.x, vols[0].dims.y,
                            vols[0].dims.z, -chord, chord, &t0, &t1);
    }
    packet_lane_range(l, hit, t0, t1, dt, pr->k0, pr->k1, &pr->kmin, &pr->kmax);
    pr->t0[l] = hit && cu->kind == CU_KIND_3D ? t0 : NAN;
    pr->t1[l] = hit && cu->kind == CU_KIND_3D ? t1 : NAN;
  }
}

// The lanes of closeup `id` in the packet at (px0, py0), marched in lockstep
// (packet_march.h) whatever the style; lanes of other closeups or of none
// march nothing and write nothing.
void shade_packet(const CuFrame* frame, const CuCloseup* cu, int id, const int* id_a, int px0, int py0,
                  __global const CuVolume* volumes, __global const CuStyle* styles_in, __global const ushort* voxels,
                  __global const ushort2* bricks, __global const float4* tf, __global const float* tf_prefix,
                  CastTarget out CU_STATS_PARAM) {
  const int n = cu->volume_count, style = cu->style;
  const float dt = cu->step_mm;
  CuVolume vols[CU_MAX_CLOSEUP_VOLUMES];
  CuStyle sts[CU_MAX_CLOSEUP_VOLUMES];
  closeup_volumes(cu, volumes, styles_in, vols, sts);
  PacketRays pr;
  float r[LANES], g[LANES], b[LANES], a[LANES];
  const CuValueColour vc = value_colour_of(cu->kind, style, n, sts);
  float x[LANES], y[LANES];  // the values of the styles vc colours
  if (cu->kind != CU_KIND_3D) {
#if CU_HAS(CU_MARCH_2D)
    const int half_n = slab_half_count(cu->thickness_mm, dt);
    packet_rays(cu, n, vols, id_a, id, px0, py0, frame->preview_shift, true, &pr);
#if CU_STATS
    cu_counts->lanes = 0;
    for (int l = 0; l < LANES; ++l) cu_counts->lanes |= (uint)(pr.k0[l] <= pr.k1[l]) << l;
#endif
    slab_march(style, n, vols, sts, &vc, voxels, bricks, pr.ox, pr.oy, pr.oz, pr.dx, pr.dy, pr.dz, half_n, dt, x, y
               CU_STATS_ARG);
    store_values(out, px0, py0, frame->preview_shift, id_a, id, &vc, frame->background.xyz, x, y);
#endif
    return;
  }
  // Fusion, PET-modulated CT and ghosting march all their volumes; with one
  // volume each is plain DVR, and MIP, DVR and iso march the primary volume.
  const bool multi = n > 1 && (style == CU_3D_FUSION || style == CU_3D_PET_CT || style == CU_3D_GHOSTING);
  packet_rays(cu, n, vols, id_a, id, px0, py0, frame->preview_shift, multi, &pr);
  if (false) {
#if CU_HAS(CU_MARCH_MULTI)
  } else if (multi) {
    const int step_tf[CU_MAX_CLOSEUP_VOLUMES] = {cu->tf_step_offsets.x, cu->tf_step_offsets.y, cu->tf_step_offsets.z,
                                                 cu->tf_step_offsets.w};
    multi_march(style, n, vols, sts, step_tf, voxels, bricks, tf, tf_prefix, pr.ox, pr.oy, pr.oz, pr.dx, pr.dy, pr.dz,
                pr.k0, pr.k1, pr.t0, pr.t1, pr.kmin, pr.kmax, dt, cu->opacity_cutoff, cu, pr.rho2, r, g, b,
                a CU_STATS_ARG);
#endif
#if CU_HAS(CU_MARCH_MIP)
  } else if (style == CU_3D_MIP) {
    // The exact max of the interpolant (mip_march_cells), whatever the
    // window: the closeup keeps it and the composite colours it, so a
    // change of window or LUT casts nothing.
    float vmax[LANES], tbest[LANES];
    mip_march_cells(&vols[0], voxels, bricks, pr.ox, pr.oy, pr.oz, pr.dx, pr.dy, pr.dz, pr.t0, pr.t1, -INFINITY,
                    INFINITY, 0.0f, vmax, tbest CU_STATS_ARG);
    for (int l = 0; l < LANES; ++l) {
      // A lane whose ray met the volume shows its max (-inf: below every
      // window, if every cell was skipped), one that missed it nothing.
      const bool some = pr.k0[l] <= pr.k1[l];
      x[l] = !some ? NAN : !isnan(tbest[l]) ? vols[0].value_offset + vols[0].value_scale * vmax[l] : -INFINITY;
      y[l] = NAN;
    }
    store_values(out, px0, py0, frame->preview_shift, id_a, id, &vc, frame->background.xyz, x, y);
    return;
#endif
#if CU_HAS(CU_MARCH_ISO)
  } else if (style == CU_3D_ISO) {
    iso_march(n, vols, sts, cu->iso_value, cu->forward.xyz, voxels, bricks, pr.ox, pr.oy, pr.oz, pr.dx, pr.dy, pr.dz,
              pr.k0, pr.k1, pr.kmin, pr.kmax, dt, r, g, b, a CU_STATS_ARG);
#endif
#if CU_HAS(CU_MARCH_DVR)
  } else {
    dvr_march(&vols[0], &sts[0], cu->tf_step_offsets.x, voxels, bricks, tf, tf_prefix, pr.ox, pr.oy, pr.oz, pr.dx,
              pr.dy, pr.dz, pr.k0, pr.k1, pr.t0, pr.t1, pr.kmin, pr.kmax, dt, cu->opacity_cutoff, cu->refine_bound,
              cu->forward.xyz, r, g, b, a CU_STATS_ARG);
#endif
  }
  store_over_background(out, px0, py0, frame->preview_shift, id_a, id, frame->background.xyz, r, g, b, a);
}

// A work-item shades a packet of PACKET_W x PACKET_H pixels (a tile is
// (CU_TILE / PACKET_W) x (CU_TILE / PACKET_H) work-items; one pixel at
// PACKET=1), every style as PACKET rays in lockstep (shade_packet). A tile
// (tiles[g]: x, y, z, w) is one of two kinds:
// - x < 0: tile (y, z) of the image (of the grid reduced 2^preview_shift
//   times per axis in a preview), each pixel showing the closeup its ID
//   says, into `out` (the whole image). A packet that straddles closeups
//   is marched once per closeup it covers, the other lanes masked; lanes
//   off every closeup (id -1: outside the circle or the frame) write 0.
// - x = id >= 0: tile (y, z) of closeup id's bounding box, every pixel of
//   it inside the closeup's screen domain whatever lies over it (the test
//   of closeup_ids, so the pixels the composite reads where the closeup
//   is on top are exactly those cast), into the closeup's own image in
//   the atlas (targets[id]: its first float4, the box's top-left image
//   pixel, width | height << 16). Full quality only.
__kernel void closeups(__global const CuFrame* frame_in, __global const CuCloseup* closeups,
                       __global const int* ids, __global const int4* tiles, __global const int4* targets,
                       __global const CuVolume* volumes, __global const CuStyle* styles_in,
                       __global const ushort* voxels, __global const ushort2* bricks, __global const float4* tf,
                       __global const float* tf_prefix, __global float4* out,
                       __global float4* atlas CU_STATS_KERNEL_PARAM) {
  CU_STATS_BEGIN
  CuFrame frame = *frame_in;
  const int4 tile = tiles[get_group_id(0)];
  const int W = frame.width, H = frame.height;
  int id_a[LANES];
  int px0, py0;
  CastTarget target;
  if (tile.x >= 0) {
    const int id = tile.x;
    const int4 t = targets[id];
    const int w = t.w & 0xFFFF, h = t.w >> 16;
    const int lx0 = tile.y * CU_TILE + (int)get_local_id(0) * PACKET_W;
    const int ly0 = tile.z * CU_TILE + (int)get_local_id(1) * PACKET_H;
    const CuCloseup cu = closeups[id];
    for (int l = 0; l < LANES; ++l) {
      const int lx = lx0 + l % PACKET_W, ly = ly0 + l / PACKET_W;
      const float2 off = closeup_pixel_offset(t.y + lx, t.z + ly, cu.screen_x, cu.screen_y);
      const bool in = lx < w && ly < h &&
                      (cu.kind == CU_KIND_3D ? off.x * off.x + off.y * off.y <= cu.radius_px * cu.radius_px
                                             : fabs(off.x) <= 0.5f * cu.width_px && fabs(off.y) <= 0.5f * cu.height_px);
      id_a[l] = in ? id : -1;
    }
    frame.preview_shift = 0;
    px0 = t.y + lx0;
    py0 = t.z + ly0;
    target = (CastTarget){atlas + t.x, w, t.y, t.z, 1};
  } else {
    // A preview (preview_shift s > 0) casts every 2^s-th pixel on each
    // axis: its tiles are tiles of that reduced grid, each lane the
    // top-left pixel of a 2^s x 2^s block (the composite interpolates the
    // rest).
    const int s = frame.preview_shift;
    px0 = (tile.y * CU_TILE + (int)get_local_id(0) * PACKET_W) << s;
    py0 = (tile.z * CU_TILE + (int)get_local_id(1) * PACKET_H) << s;
    for (int l = 0; l < LANES; ++l) {
      const int px = px0 + ((l % PACKET_W) << s), py = py0 + ((l / PACKET_W) << s);
      id_a[l] = px < W && py < H ? ids[py * W + px] : -1;
      // Every pixel of a listed tile is written: off the closeups, 0 (the
      // tile may have shown a closeup that moved away).
      if (id_a[l] < 0 && px < W && py < H) out[py * W + px] = (float4)(0.0f);
    }
    target = (CastTarget){out, W, 0, 0, 0};
  }
  // Each closeup the packet covers, in lane order of first appearance.
  for (int l = 0; l < LANES; ++l) {
    const int id = id_a[l];
    bool first = id >= 0;
    for (int e = 0; e < l; ++e) first = first && id_a[e] != id;
    if (!first) continue;
    CuCloseup cu = closeups[id];
    // A preview marches the plain lattice: the adaptive step's refinement
    // is for the image at rest, which replaces it.
    if (frame.preview_shift > 0) cu.refine_bound = 0.0f;
    shade_packet(&frame, &cu, id, id_a, px0, py0, volumes, styles_in, voxels, bricks, tf, tf_prefix, target CU_STATS_ARG);
  }
  CU_STATS_FLUSH;
}

// Picking inside a closeup (the paper's "move the volume centre
// indirectly, within a closeup"): the world position of what pixel
// (px, py) shows, on the pixel's ray through its closeup's volume domain
// clipped to the primary volume's box, found in the primary volume by the
// marches that render it: 3D MIP, the exact max of the interpolant
// (mip_march_cells, without the colour-only shortcuts); iso-surface, the surface crossing
// (iso_crossing); DVR and the styles that blend several volumes, the first
// sample at which the primary volume's opacity, accumulated front to back,
// reaches half of what the whole ray accumulates (half_opacity_march); 2D,
// the slice point. w: the ray parameter (mm from the plane through the
// volume centre). NaN where the pixel shows nothing. One work-item, on
// demand for one pixel, as lane 0 of a packet whose other lanes march
// nothing: the frame's passes never pay for it.
__kernel void closeup_position(__global const CuFrame* frame_in, __global const CuCloseup* closeups,
                               __global const int* ids, __global const CuVolume* volumes,
                               __global const CuStyle* styles_in, __global const ushort* voxels,
                               __global const ushort2* bricks, __global const float4* tf, int px, int py,
                               __global float4* out) {
  CU_STATS_BEGIN  // the marches count; nothing reads the counts
  const CuFrame frame = *frame_in;
  out[0] = (float4)(NAN);
  if (px < 0 || py < 0 || px >= frame.width || py >= frame.height) return;
  const int id = ids[py * frame.width + px];
  if (id < 0) return;
  const CuCloseup cu = closeups[id];
  const float2 off = closeup_pixel_offset(px, py, cu.screen_x, cu.screen_y);
  const float3 o = closeup_plane_point(cu.center.xyz, cu.right.xyz, cu.up.xyz, off, cu.mm_per_px);
  if (cu.kind != CU_KIND_3D) {
    out[0] = (float4)(o, 0.0f);
    return;
  }
  CuVolume vols[CU_MAX_CLOSEUP_VOLUMES];
  CuStyle sts[CU_MAX_CLOSEUP_VOLUMES];
  closeup_volumes(&cu, volumes, styles_in, vols, sts);
  int id_a[LANES];
  for (int l = 0; l < LANES; ++l) id_a[l] = l == 0 ? id : -1;
  PacketRays pr;
  packet_rays(&cu, 1, vols, id_a, id, px, py, 0, false, &pr);
  const float dt = cu.step_mm;
  float t_hit = NAN;
  if (cu.style == CU_3D_MIP) {
    float vmax[LANES], tbest[LANES];
    mip_march_cells(&vols[0], voxels, bricks, pr.ox, pr.oy, pr.oz, pr.dx, pr.dy, pr.dz, pr.t0, pr.t1, -INFINITY,
                    INFINITY, 0.0f, vmax, tbest CU_STATS_ARG);
    if (pr.k0[0] <= pr.k1[0]) t_hit = tbest[0];
  } else {
    const PacketVolume v = packet_volume(&vols[0], voxels, bricks, pr.ox, pr.oy, pr.oz, pr.dx, pr.dy, pr.dz);
    if (cu.style == CU_3D_ISO) {
      realv th;
      const intv found = iso_crossing(&v, cu.iso_value, pr.k0, pr.k1, pr.kmin, pr.kmax, dt, &th CU_STATS_ARG);
      float th_a[LANES];
      int found_a[LANES];
      STOREF(th, th_a);
      STOREI(found, found_a);
      if (found_a[0]) t_hit = th_a[0];
    } else {
      int kh[LANES];
      half_opacity_march(&v, &sts[0], tf, cu.tf_step_offsets.x, pr.k0, pr.k1, pr.kmin, pr.kmax, dt, cu.opacity_cutoff,
                         kh);
      if (kh[0] != CU_NO_SAMPLE) t_hit = (float)kh[0] * dt;
    }
  }
  if (!isnan(t_hit)) out[0] = (float4)(o + cu.forward.xyz * t_hit, t_hit);
}
