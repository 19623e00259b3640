// Closeup pass: every closeup, 2D and 3D, in one dispatch over the
// CU_TILE x CU_TILE tiles they cover (DESIGN.md "One frame", step 2). Each work-item reads its
// pixel's closeup ID, fetches that closeup's parameters from the one
// parameter buffer, builds its ray (3D: through the spherical volume domain,
// analytically) or slice point (2D), and runs the closeup's style on its
// volumes, each sampled through its own affine. Styles are branches of this
// one kernel.

#include "shared/params.h"
#include "shared/ray.h"
#include "shared/closeup_ray.h"
#include "shared/sampling.h"
#include "shared/lut.h"
#include "shared/classify.h"
#include "shared/shading.h"

#include "packet_march.h"

// A ray through one volume, in that volume's index space.
typedef struct {
  float3 o, d;
} IndexRay;

IndexRay index_ray(const CuVolume* v, float3 o, float3 d) {
  IndexRay r;
  r.o = affine_point(v->world_to_index[0], v->world_to_index[1], v->world_to_index[2], o);
  r.d = affine_vector(v->world_to_index[0], v->world_to_index[1], v->world_to_index[2], d);
  return r;
}

float value_at(const CuVolume* v, __global const ushort* voxels, float3 p) {
  return v->value_offset +
         v->value_scale * sample_stored(voxels + v->voxel_offset, v->dims.x, v->dims.y, v->dims.z, v->brick_dims.x,
                                         v->brick_dims.y, p);
}

// The TF table at `offset` (per-mm opacity at the style's own tf_offset, or
// a step-corrected copy) at `value`.
float4 tf_lookup(__global const float4* tf, int offset, const CuStyle* s, float value) {
  const float x = tf_coord(value, s->tf_lo, s->tf_hi, CU_TF_ENTRIES);
  const int i = min((int)x, CU_TF_ENTRIES - 2);
  const float w = x - (float)i;
  return mix(tf[offset + i], tf[offset + i + 1], w);
}

// True when the TF is fully transparent over the data range [lo, hi]: the
// prefix count of non-transparent entries does not grow across it.
bool tf_transparent(__global const float* prefix, const CuStyle* s, float lo, float hi) {
  const int a = (int)tf_coord(lo, s->tf_lo, s->tf_hi, CU_TF_ENTRIES);
  const int b = min((int)tf_coord(hi, s->tf_lo, s->tf_hi, CU_TF_ENTRIES) + 1, CU_TF_ENTRIES - 1);
  // Each table has CU_TF_ENTRIES + 1 prefix counts: prefix[i] counts the
  // entries before i with non-zero opacity.
  const int base = (s->tf_offset / CU_TF_ENTRIES) * (CU_TF_ENTRIES + 1);
  return prefix[base + b + 1] - prefix[base + a] == 0.0f;
}

// Brick of index point p: its stored min/max and the ray parameter where the
// ray leaves it.
typedef struct {
  float lo, hi;     // physical values
  float t_exit;
} BrickVisit;

BrickVisit visit_brick(const CuVolume* v, __global const ushort2* bricks, IndexRay r, float t) {
  const float3 p = r.o + r.d * t;
  const int bx = (int)clamp(p.x, 0.0f, (float)(v->dims.x - 1)) >> CU_BRICK_SHIFT;
  const int by = (int)clamp(p.y, 0.0f, (float)(v->dims.y - 1)) >> CU_BRICK_SHIFT;
  const int bz = (int)clamp(p.z, 0.0f, (float)(v->dims.z - 1)) >> CU_BRICK_SHIFT;
  const ushort2 mm = bricks[v->brick_offset + (bz * v->brick_dims.y + by) * v->brick_dims.x + bx];
  BrickVisit b;
  b.lo = v->value_offset + v->value_scale * (float)mm.x;
  b.hi = v->value_offset + v->value_scale * (float)mm.y;
  float e = INFINITY;
  if (r.d.x > 0.0f) e = fmin(e, ((float)((bx + 1) * CU_BRICK) - p.x) / r.d.x);
  if (r.d.x < 0.0f) e = fmin(e, ((float)(bx * CU_BRICK) - p.x) / r.d.x);
  if (r.d.y > 0.0f) e = fmin(e, ((float)((by + 1) * CU_BRICK) - p.y) / r.d.y);
  if (r.d.y < 0.0f) e = fmin(e, ((float)(by * CU_BRICK) - p.y) / r.d.y);
  if (r.d.z > 0.0f) e = fmin(e, ((float)((bz + 1) * CU_BRICK) - p.z) / r.d.z);
  if (r.d.z < 0.0f) e = fmin(e, ((float)(bz * CU_BRICK) - p.z) / r.d.z);
  b.t_exit = t + e;
  return b;
}

// World gradient (per mm) of volume v's field at index point p: central
// differences of +-1 voxel along its index axes, mapped to world by the
// transpose of world_to_index (shared/shading.h says why).
float3 world_gradient(const CuVolume* v, __global const ushort* voxels, float3 p) {
  const float gx = value_at(v, voxels, p + (float3)(1, 0, 0)) - value_at(v, voxels, p - (float3)(1, 0, 0));
  const float gy = value_at(v, voxels, p + (float3)(0, 1, 0)) - value_at(v, voxels, p - (float3)(0, 1, 0));
  const float gz = value_at(v, voxels, p + (float3)(0, 0, 1)) - value_at(v, voxels, p - (float3)(0, 0, 1));
  return 0.5f * (v->world_to_index[0].xyz * gx + v->world_to_index[1].xyz * gy + v->world_to_index[2].xyz * gz);
}

// Premultiplied colour of a sample of volume v at index point p whose
// step-corrected TF colour is c: shaded by its gradient, its extinction
// modulated by the gradient's magnitude and, for ghosting's context
// (`ghost`), ghosted at squared distance d2 (mm^2) from the focus
// (shared/shading.h). A transparent or faint sample takes no gradient.
float4 shaded_sample(const CuCloseup* cu, const CuVolume* v, const CuStyle* st, __global const ushort* voxels,
                     float3 p, float4 c, bool ghost, float d2) {
  float3 rgb = c.xyz;
  float a = c.w;
  if (a > 0.0f && (ghost || style_needs_gradient(st))) {
    const float3 g = a >= CU_SHADE_MIN_OPACITY_PER_MM * cu->step_mm ? world_gradient(v, voxels, p) : (float3)(0.0f);
    const float gl = length(g);
    const float wn = normal_weight(gl, st);
    const float ndv = gradient_facing(g, gl, cu->forward.xyz, wn);
    rgb = shade_rgb(st, rgb, ndv, wn);
    float f = gradient_opacity_factor(st, gl);
    if (ghost) f *= ghost_factor(ndv, cu->ghost_kappa, d2, cu->ghost_falloff_mm);
    a = scale_extinction(a, f);
  }
  return (float4)(rgb * a, a);
}

// Premultiplied colour of one classified sample for a multi-volume style at
// sample values vals[] and index points q[] of the volumes; a volume whose
// box the sample lies outside (present[j] false) contributes nothing. d2:
// the sample's squared distance from the closeup's centre (ghosting).
float4 classify_multi(const CuCloseup* cu, int n, const CuVolume* vols, const CuStyle* st, const int* step_tf,
                      __global const ushort* voxels, __global const float4* tf, const float* vals, const float3* q,
                      const bool* present, float d2, float dt) {
  const int style = cu->style;
  if (style == CU_3D_PET_CT) {
    // CT classified by its TF per mm, its extinction scaled by the PET
    // uptake (none outside the PET's box), then integrated over the step;
    // shaded by the CT's gradient.
    int ct, pt;
    pet_ct_slots(n, st, &ct, &pt);
    if (!present[ct]) return (float4)(0.0f);
    const float4 c = tf_lookup(tf, st[ct].tf_offset, &st[ct], vals[ct]);
    const float m = pt < 0 ? 1.0f : present[pt] ? window_unit(vals[pt], st[pt].window_lo, st[pt].window_hi) : 0.0f;
    float tau = pet_modulated_extinction(c.w, m) * dt;
    float3 rgb = mix(c.xyz, lut_rgb(st[pt >= 0 ? pt : ct].fused_lut, m), m);
    if (tau > 0.0f && style_needs_gradient(&st[ct])) {
      const float3 g = tau >= CU_SHADE_MIN_OPACITY_PER_MM * dt ? world_gradient(&vols[ct], voxels, q[ct]) : (float3)(0.0f);
      const float gl = length(g);
      const float wn = normal_weight(gl, &st[ct]);
      rgb = shade_rgb(&st[ct], rgb, gradient_facing(g, gl, cu->forward.xyz, wn), wn);
      tau *= gradient_opacity_factor(&st[ct], gl);
    }
    const float a = opacity_of_depth(tau);
    return (float4)(rgb * a, a);
  }
  // Fusion and ghosting: every volume by its own TF, shaded; ghosting
  // ghosts the context (everything but PET).
  float keep = 1.0f;
  float3 sum = (float3)(0.0f);
  float asum = 0.0f;
  for (int j = 0; j < n; ++j) {
    if (!present[j]) continue;
    const bool ghost = style == CU_3D_GHOSTING && st[j].modality != CU_MOD_PT;
    const float4 s = shaded_sample(cu, &vols[j], &st[j], voxels, q[j], tf_lookup(tf, step_tf[j], &st[j], vals[j]),
                                   ghost, d2);
    keep *= 1.0f - s.w;
    sum += s.xyz;
    asum += s.w;
  }
  const float a = 1.0f - keep;
  return asum > 0.0f ? (float4)(sum * (a / asum), a) : (float4)(0.0f);
}

float4 shade_iso(const CuCloseup* cu, const CuVolume* v, const CuStyle* st, int n, const CuVolume* vols,
                 const CuStyle* styles, __global const ushort* voxels, __global const float4* tf, float3 pw,
                 float3 pi) {
  const float3 g = world_gradient(v, voxels, pi);
  const float3 view = -cu->forward.xyz;
  const float gl = length(g);
  const float3 nrm = gl > 0.0f ? g / gl : view;
  const float ndv = fabs(dot(nrm, view));  // headlight, two-sided
  float3 base = (float3)(0.92f, 0.88f, 0.80f);
  if (n > 1) {
    // Colour the surface by the second volume (for example PET on a CT
    // surface) through its fused LUT; outside its box it tints nothing.
    const float3 q = affine_point(vols[1].world_to_index[0], vols[1].world_to_index[1], vols[1].world_to_index[2], pw);
    if (index_inside(q, vols[1].dims.x, vols[1].dims.y, vols[1].dims.z)) {
      const float u = window_unit(value_at(&vols[1], voxels, q), styles[1].window_lo, styles[1].window_hi);
      base = mix(base, lut_rgb(styles[1].fused_lut, u), u);
    }
  }
  const float3 rgb = base * (0.2f + 0.7f * ndv) + (float3)(0.25f * pow(ndv, 32.0f));
  return (float4)(clamp(rgb, 0.0f, 1.0f), 1.0f);
}

float4 render_3d(const CuCloseup* cu, int n, const CuVolume* vols, const CuStyle* styles,
                 __global const ushort* voxels, __global const ushort2* bricks, __global const float4* tf,
                 __global const float* tf_prefix, float2 off CU_STATS_PARAM) {
  const float k = cu->mm_per_px;
  const float3 fwd = cu->forward.xyz;
  const float3 o = closeup_plane_point(cu->center.xyz, cu->right.xyz, cu->up.xyz, off, k);
  const float rho2 = (off.x * off.x + off.y * off.y) * k * k;  // the ray's squared distance from the centre
  // The analytic sphere entry/exit: chord of the volume domain's sphere.
  float chord;  // half the chord length
  if (!closeup_sphere_chord(off, k, 0.5f * cu->size_mm, &chord)) return (float4)(0.0f);
  const float dt = cu->step_mm;
  const int style = cu->style;

  IndexRay rays[CU_MAX_CLOSEUP_VOLUMES];
  float t0 = -chord, t1 = chord;
  for (int j = 0; j < n; ++j) {
    rays[j] = index_ray(&vols[j], o, fwd);
    // Single-volume styles stop at the primary volume's box; multi-volume
    // styles march the whole chord (each volume absent outside its box).
  }
  float b0, b1;
  if (!ray_index_box(rays[0].o, rays[0].d, vols[0].dims.x, vols[0].dims.y, vols[0].dims.z, t0, t1, &b0, &b1) &&
      (style == CU_3D_MIP || style == CU_3D_DVR || style == CU_3D_ISO || n == 1))
    return (float4)(0.0f);
  if (style == CU_3D_MIP || style == CU_3D_DVR || style == CU_3D_ISO || n == 1) {
    t0 = b0;
    t1 = b1;
  }
  const int k0 = lattice_first(t0, dt), k1 = lattice_last(t1, dt);
  CU_COUNT(CU_STAT_RAYS, k0 <= k1);
  CU_COUNT(CU_STAT_TOTAL, max(0, k1 - k0 + 1));
  const CuVolume* v = &vols[0];
  const CuStyle* st = &styles[0];
  const float cutoff = cu->opacity_cutoff;
  const int step_tf[CU_MAX_CLOSEUP_VOLUMES] = {cu->tf_step_offsets.x, cu->tf_step_offsets.y, cu->tf_step_offsets.z,
                                               cu->tf_step_offsets.w};

  if (style == CU_3D_MIP) {
    float best = -INFINITY;
    int k_same = k0 - 1;
    for (int kk = k0; kk <= k1;) {
      const float t = (float)kk * dt;
#if BRICK_SKIP
      if (kk > k_same) {
        CU_COUNT(CU_STAT_LOOKUPS, 1);
        const BrickVisit b = visit_brick(v, bricks, rays[0], t);
        const int kn = lattice_before_exit(b.t_exit, dt, k1);
        if (b.hi <= best) {
          CU_COUNT(CU_STAT_BRICK, min(max(kk + 1, kn) - 1, k1) - kk + 1);
          kk = max(kk + 1, kn);
          continue;
        }
        k_same = kn;
      }
#endif
      CU_COUNT(CU_STAT_TAKEN, 1);
      best = fmax(best, value_at(v, voxels, rays[0].o + rays[0].d * t));
      ++kk;
    }
    if (best == -INFINITY) return (float4)(0.0f);
    const float3 rgb = lut_rgb(st->lut, window_unit(best, st->window_lo, st->window_hi));
    return (float4)(rgb, 1.0f);
  }

  if (style == CU_3D_ISO) {
    const float iso = cu->iso_value;
    float prev = 0.0f, t_prev = 0.0f;
    bool have_prev = false;
    int k_same = k0 - 1;
    for (int kk = k0; kk <= k1;) {
      const float t = (float)kk * dt;
#if BRICK_SKIP
      if (kk > k_same) {
        const BrickVisit b = visit_brick(v, bricks, rays[0], t);
        const int kn = lattice_before_exit(b.t_exit, dt, k1);
        // A brick entirely below (or above) the iso value holds no crossing;
        // the crossing test below still compares across skipped bricks.
        if ((b.hi < iso || b.lo > iso) && have_prev && ((prev < iso) == (b.hi < iso))) {
          CU_COUNT(CU_STAT_BRICK, min(max(kk + 1, kn) - 1, k1) - kk + 1);
          kk = max(kk + 1, kn);
          continue;
        }
        k_same = kn;
      }
#endif
      const float val = value_at(v, voxels, rays[0].o + rays[0].d * t);
      CU_COUNT(CU_STAT_TAKEN, 1);
      if (have_prev && (prev < iso) != (val < iso)) {
        // Refine the crossing by bisection between the two samples.
        float ta = t_prev, tb = t, va = prev;
        for (int it = 0; it < 8; ++it) {
          const float tm = 0.5f * (ta + tb);
          const float vm = value_at(v, voxels, rays[0].o + rays[0].d * tm);
          if ((va < iso) == (vm < iso)) {
            ta = tm;
            va = vm;
          } else {
            tb = tm;
          }
        }
        const float th = 0.5f * (ta + tb);
        return shade_iso(cu, v, st, n, vols, styles, voxels, tf, o + fwd * th, rays[0].o + rays[0].d * th);
      }
      prev = val;
      t_prev = t;
      have_prev = true;
      ++kk;
    }
    return (float4)(0.0f);
  }

  // Emission-absorption styles, front to back with early termination.
  float4 acc = (float4)(0.0f);
  int k_same = k0 - 1;
  for (int kk = k0; kk <= k1;) {
    const float t = (float)kk * dt;
#if BRICK_SKIP
    if (kk > k_same) {
      // Skip where every volume's TF is transparent over its brick; for
      // PET-modulated CT, where the CT is transparent or the PET lies at or
      // below its window (modulation 0).
      bool transparent = true;
      float t_exit = INFINITY;
      if (style == CU_3D_PET_CT && n > 1) {
        int ct, pt;
        pet_ct_slots(n, styles, &ct, &pt);
        const BrickVisit bc = visit_brick(&vols[ct], bricks, rays[ct], t);
        t_exit = bc.t_exit;
        transparent = tf_transparent(tf_prefix, &styles[ct], bc.lo, bc.hi);
        if (pt >= 0) {
          const BrickVisit bp = visit_brick(&vols[pt], bricks, rays[pt], t);
          t_exit = fmin(t_exit, bp.t_exit);
          transparent = transparent || bp.hi <= styles[pt].window_lo;
        }
      } else {
        const int used = style == CU_3D_DVR ? 1 : n;
        for (int j = 0; j < used; ++j) {
          const BrickVisit b = visit_brick(&vols[j], bricks, rays[j], t);
          t_exit = fmin(t_exit, b.t_exit);
          transparent = transparent && tf_transparent(tf_prefix, &styles[j], b.lo, b.hi);
        }
      }
      const int kn = lattice_before_exit(t_exit, dt, k1);
      if (transparent) {
        CU_COUNT(CU_STAT_BRICK, min(max(kk + 1, kn) - 1, k1) - kk + 1);
        kk = max(kk + 1, kn);
        continue;
      }
      k_same = kn;
    }
#endif
    float4 s;
    CU_COUNT(CU_STAT_TAKEN, 1);
    if (style == CU_3D_DVR || n == 1) {
      const float3 q = rays[0].o + rays[0].d * t;
      s = shaded_sample(cu, v, st, voxels, q, tf_lookup(tf, step_tf[0], st, value_at(v, voxels, q)), false, 0.0f);
    } else {
      float vals[CU_MAX_CLOSEUP_VOLUMES];
      float3 q[CU_MAX_CLOSEUP_VOLUMES];
      bool present[CU_MAX_CLOSEUP_VOLUMES];
      for (int j = 0; j < n; ++j) {
        q[j] = rays[j].o + rays[j].d * t;
        present[j] = index_inside(q[j], vols[j].dims.x, vols[j].dims.y, vols[j].dims.z);
        vals[j] = value_at(&vols[j], voxels, q[j]);
      }
      s = classify_multi(cu, n, vols, styles, step_tf, voxels, tf, vals, q, present, rho2 + t * t, dt);
    }
    acc += (1.0f - acc.w) * s;
    if (acc.w >= cutoff) break;
    ++kk;
  }
  return acc;
}

float4 render_2d(const CuCloseup* cu, int n, const CuVolume* vols, const CuStyle* styles,
                 __global const ushort* voxels, float2 off CU_STATS_PARAM) {
  const float3 p = closeup_plane_point(cu->center.xyz, cu->right.xyz, cu->up.xyz, off, cu->mm_per_px);
  const float3 nrm = cu->forward.xyz;
  const int style = cu->style;
  // Slab samples at offsets j * step, |j * step| <= thickness / 2.
  const int half_n = cu->thickness_mm > 0.0f ? (int)floor(0.5f * cu->thickness_mm / cu->step_mm + 1e-4f) : 0;
  float agg[CU_MAX_CLOSEUP_VOLUMES];
  bool inside[CU_MAX_CLOSEUP_VOLUMES];
  CU_COUNT(CU_STAT_PIXELS_2D, 1);
  CU_COUNT(CU_STAT_TOTAL_2D, n * (2 * half_n + 1));
  for (int j = 0; j < n; ++j) {
    const bool use_max = style == CU_2D_MIP || (style == CU_2D_FUSED && styles[j].modality == CU_MOD_PT);
    float m = use_max ? -INFINITY : 0.0f;
    int count = 0;
    for (int s = -half_n; s <= half_n; ++s) {
      const float3 q = p + nrm * ((float)s * cu->step_mm);
      const float3 qi = affine_point(vols[j].world_to_index[0], vols[j].world_to_index[1], vols[j].world_to_index[2], q);
      // Outside the volume's box a slice shows nothing of it.
      if (!index_inside(qi, vols[j].dims.x, vols[j].dims.y, vols[j].dims.z)) continue;
      CU_COUNT(CU_STAT_TAKEN_2D, 1);
      const float val = value_at(&vols[j], voxels, qi);
      m = use_max ? fmax(m, val) : m + val;
      ++count;
    }
    inside[j] = count > 0;
    agg[j] = use_max ? m : (count > 0 ? m / (float)count : 0.0f);
  }
  if (style != CU_2D_FUSED || n == 1) {
    if (!inside[0]) return (float4)(0.0f);
    const int lut = style == CU_2D_FUSED ? styles[0].fused_lut : styles[0].lut;
    return (float4)(lut_rgb(lut, window_unit(agg[0], styles[0].window_lo, styles[0].window_hi)), 1.0f);
  }
  // Fused: the anatomy in grey, PET through its fused LUT on top with an
  // opacity that grows with the uptake.
  int base = -1, pt = -1;
  for (int j = 0; j < n; ++j) {
    if (styles[j].modality == CU_MOD_PT && pt < 0) pt = j;
    else if (base < 0) base = j;
  }
  float3 rgb = (float3)(0.0f);
  float alpha = 0.0f;
  if (base >= 0 && inside[base]) {
    const float u = window_unit(agg[base], styles[base].window_lo, styles[base].window_hi);
    rgb = (float3)(u);
    alpha = 1.0f;
  }
  if (pt >= 0 && inside[pt]) {
    const float u = window_unit(agg[pt], styles[pt].window_lo, styles[pt].window_hi);
    rgb = mix(rgb, lut_rgb(styles[pt].fused_lut, u), u);
    alpha = fmax(alpha, u);
  }
  if (alpha <= 0.0f) return (float4)(0.0f);
  return (float4)(rgb, 1.0f);
}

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

// One pixel of closeup `id`, over the closeup's own background: a closeup
// is an opaque window.
float4 closeup_pixel(const CuFrame* frame, __global const CuCloseup* closeups, int id, int px, int py,
                     __global const CuVolume* volumes, __global const CuStyle* styles_in,
                     __global const ushort* voxels, __global const ushort2* bricks, __global const float4* tf,
                     __global const float* tf_prefix CU_STATS_PARAM) {
  const CuCloseup cu = closeups[id];
  const int n = cu.volume_count;
  CuVolume vols[CU_MAX_CLOSEUP_VOLUMES];
  CuStyle styles[CU_MAX_CLOSEUP_VOLUMES];
  closeup_volumes(&cu, volumes, styles_in, vols, styles);
  const float2 off = closeup_pixel_offset(px, py, cu.screen_x, cu.screen_y);
  const float4 c = cu.kind == CU_KIND_3D ? render_3d(&cu, n, vols, styles, voxels, bricks, tf, tf_prefix, off CU_STATS_ARG)
                                         : render_2d(&cu, n, vols, styles, voxels, off CU_STATS_ARG);
  return (float4)(c.xyz + (1.0f - c.w) * frame->background.xyz, 1.0f);
}

// Picking inside a closeup (the paper's "move the volume centre
// indirectly, within a closeup"): the world position of what pixel
// (px, py) shows, on the pixel's ray through its closeup's volume domain,
// from the primary volume: 3D MIP, the max sample; iso-surface, the surface
// crossing (refined as render_3d does); DVR and the styles that blend
// several volumes, the first sample at which the primary volume's opacity,
// accumulated front to back, reaches half of what the whole ray
// accumulates; 2D, the slice point. w: the ray parameter (mm from the plane
// through the volume centre). NaN where the pixel shows nothing. One
// work-item, on demand for one pixel: the frame's passes never pay for it.
__kernel void closeup_position(__global const CuFrame* frame_in, __global const CuCloseup* closeups,
                               __global const int* ids, __global const CuVolume* volumes,
                               __global const CuStyle* styles_in, __global const ushort* voxels,
                               __global const float4* tf, int px, int py, __global float4* out) {
  const CuFrame frame = *frame_in;
  out[0] = (float4)(NAN);
  if (px < 0 || py < 0 || px >= frame.width || py >= frame.height) return;
  const int id = ids[py * frame.width + px];
  if (id < 0) return;
  const CuCloseup cu = closeups[id];
  CuVolume vols[CU_MAX_CLOSEUP_VOLUMES];
  CuStyle styles[CU_MAX_CLOSEUP_VOLUMES];
  closeup_volumes(&cu, volumes, styles_in, vols, styles);
  const float2 off = closeup_pixel_offset(px, py, cu.screen_x, cu.screen_y);
  const float3 o = closeup_plane_point(cu.center.xyz, cu.right.xyz, cu.up.xyz, off, cu.mm_per_px);
  if (cu.kind != CU_KIND_3D) {
    out[0] = (float4)(o, 0.0f);
    return;
  }
  float chord, t0, t1;
  if (!closeup_sphere_chord(off, cu.mm_per_px, 0.5f * cu.size_mm, &chord)) return;
  const IndexRay r = index_ray(&vols[0], o, cu.forward.xyz);
  if (!ray_index_box(r.o, r.d, vols[0].dims.x, vols[0].dims.y, vols[0].dims.z, -chord, chord, &t0, &t1)) return;
  const float dt = cu.step_mm;
  const int k0 = lattice_first(t0, dt), k1 = lattice_last(t1, dt);
  float t_hit = NAN;
  if (cu.style == CU_3D_MIP) {
    float best = -INFINITY;
    for (int kk = k0; kk <= k1; ++kk) {
      const float v = value_at(&vols[0], voxels, r.o + r.d * ((float)kk * dt));
      if (v > best) {
        best = v;
        t_hit = (float)kk * dt;
      }
    }
  } else if (cu.style == CU_3D_ISO) {
    const float iso = cu.iso_value;
    float prev = 0.0f;
    for (int kk = k0; kk <= k1; ++kk) {
      const float t = (float)kk * dt;
      const float v = value_at(&vols[0], voxels, r.o + r.d * t);
      if (kk > k0 && (prev < iso) != (v < iso)) {
        float ta = t - dt, tb = t, va = prev;
        for (int it = 0; it < 8; ++it) {
          const float tm = 0.5f * (ta + tb);
          const float vm = value_at(&vols[0], voxels, r.o + r.d * tm);
          if ((va < iso) == (vm < iso)) {
            ta = tm;
            va = vm;
          } else {
            tb = tm;
          }
        }
        t_hit = 0.5f * (ta + tb);
        break;
      }
      prev = v;
    }
  } else {
    // Twice along the ray: what it accumulates in all, then where half of
    // that is reached.
    float total = 0.0f;
    for (int kk = k0; kk <= k1 && total < cu.opacity_cutoff; ++kk) {
      const float a = tf_lookup(tf, cu.tf_step_offsets.x, &styles[0],
                                value_at(&vols[0], voxels, r.o + r.d * ((float)kk * dt))).w;
      total += (1.0f - total) * a;
    }
    float acc = 0.0f;
    for (int kk = k0; kk <= k1 && total > 0.0f; ++kk) {
      const float t = (float)kk * dt;
      acc += (1.0f - acc) * tf_lookup(tf, cu.tf_step_offsets.x, &styles[0], value_at(&vols[0], voxels, r.o + r.d * t)).w;
      if (acc >= 0.5f * total) {
        t_hit = t;
        break;
      }
    }
  }
  if (!isnan(t_hit)) out[0] = (float4)(o + cu.forward.xyz * t_hit, t_hit);
}

#if PACKET > 1
// The packet's premultiplied colours over the closeup's background, for
// the lanes in closeup `id`.
void store_over_background(__global float4* out, int W, int px0, int py0, const int* id_a, int id, float3 background,
                           const float* r, const float* g, const float* b, const float* a) {
  for (int l = 0; l < LANES; ++l) {
    if (id_a[l] != id) continue;
    const int px = px0 + l % PACKET_W, py = py0 + l / PACKET_W;
    out[py * W + px] = (float4)((float3)(r[l], g[l], b[l]) + (1.0f - a[l]) * background, 1.0f);
  }
}

// The packet's rays in each of a closeup's volumes (lane l of volume j at
// j * LANES + l, index space) and each lane's lattice range, empty for lanes
// outside closeup `id`. 3D: rays from the closeup's plane along its forward
// axis over the sphere's chord, clipped to the primary volume's box unless
// the style combines volumes (`whole_chord`), as render_3d does; 2D: the
// slice points and the slab direction (slab_march takes the slab's samples
// itself; the range only marks the closeup's lanes).
typedef struct {
  float ox[CU_MAX_CLOSEUP_VOLUMES * LANES], oy[CU_MAX_CLOSEUP_VOLUMES * LANES], oz[CU_MAX_CLOSEUP_VOLUMES * LANES];
  float dx[CU_MAX_CLOSEUP_VOLUMES * LANES], dy[CU_MAX_CLOSEUP_VOLUMES * LANES], dz[CU_MAX_CLOSEUP_VOLUMES * LANES];
  int k0[LANES], k1[LANES];
  int kmin, kmax;
  float rho2[LANES];  // 3D: each lane's squared distance (mm^2) from the closeup's centre, in its plane
} PacketRays;

void packet_rays(const CuCloseup* cu, int n, const CuVolume* vols, const int* id_a, int id, int px0, int py0,
                 bool whole_chord, PacketRays* pr) {
  float3 di[CU_MAX_CLOSEUP_VOLUMES];
  for (int j = 0; j < n; ++j)
    di[j] = affine_vector(vols[j].world_to_index[0], vols[j].world_to_index[1], vols[j].world_to_index[2],
                          cu->forward.xyz);
  const float k = cu->mm_per_px, R = 0.5f * cu->size_mm, dt = cu->step_mm;
  pr->kmin = CU_NO_SAMPLE;
  pr->kmax = -CU_NO_SAMPLE;
  for (int l = 0; l < LANES; ++l) {
    const float2 off = closeup_pixel_offset(px0 + l % PACKET_W, py0 + l / PACKET_W, cu->screen_x, cu->screen_y);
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
  }
}

// The lanes of closeup `id` in the packet at (px0, py0), marched in lockstep
// (packet_march.h) whatever the style; lanes of other closeups or of none
// march nothing and write nothing.
void shade_packet(const CuFrame* frame, const CuCloseup* cu, int id, const int* id_a, int px0, int py0,
                  __global const CuVolume* volumes, __global const CuStyle* styles_in, __global const ushort* voxels,
                  __global const ushort2* bricks, __global const float4* tf, __global const float* tf_prefix,
                  __global float4* out CU_STATS_PARAM) {
  const int n = cu->volume_count, style = cu->style;
  const float dt = cu->step_mm;
  CuVolume vols[CU_MAX_CLOSEUP_VOLUMES];
  CuStyle sts[CU_MAX_CLOSEUP_VOLUMES];
  closeup_volumes(cu, volumes, styles_in, vols, sts);
  PacketRays pr;
  float r[LANES], g[LANES], b[LANES], a[LANES];
  if (cu->kind != CU_KIND_3D) {
    // Slab samples at offsets j * step, |j * step| <= thickness / 2 (render_2d).
    const int half_n = cu->thickness_mm > 0.0f ? (int)floor(0.5f * cu->thickness_mm / dt + 1e-4f) : 0;
    packet_rays(cu, n, vols, id_a, id, px0, py0, true, &pr);
#if CU_STATS
    cu_counts->lanes = 0;
    for (int l = 0; l < LANES; ++l) cu_counts->lanes |= (uint)(pr.k0[l] <= pr.k1[l]) << l;
#endif
    slab_march(style, n, vols, sts, voxels, bricks, pr.ox, pr.oy, pr.oz, pr.dx, pr.dy, pr.dz, half_n, dt, r, g, b,
               a CU_STATS_ARG);
    store_over_background(out, frame->width, px0, py0, id_a, id, frame->background.xyz, r, g, b, a);
    return;
  }
  // Fusion, PET-modulated CT and ghosting march all their volumes; with one
  // volume each is plain DVR, and MIP, DVR and iso march the primary volume.
  const bool multi = n > 1 && (style == CU_3D_FUSION || style == CU_3D_PET_CT || style == CU_3D_GHOSTING);
  packet_rays(cu, n, vols, id_a, id, px0, py0, multi, &pr);
  if (multi) {
    const int step_tf[CU_MAX_CLOSEUP_VOLUMES] = {cu->tf_step_offsets.x, cu->tf_step_offsets.y, cu->tf_step_offsets.z,
                                                 cu->tf_step_offsets.w};
    multi_march(style, n, vols, sts, step_tf, voxels, bricks, tf, tf_prefix, pr.ox, pr.oy, pr.oz, pr.dx, pr.dy, pr.dz,
                pr.k0, pr.k1, pr.kmin, pr.kmax, dt, cu->opacity_cutoff, cu, pr.rho2, r, g, b, a CU_STATS_ARG);
  } else if (style == CU_3D_MIP) {
    // Only the colour counts: values below the window's bottom all map to
    // its first colour and those above its top to its last, so the march
    // skips bricks below the bottom and stops a lane past the top. Both
    // bounds lie a little outside the window in stored units (the mapping
    // is increasing when value_scale > 0), so that rounding in the map back
    // to values cannot change a colour.
    const bool up = vols[0].value_scale > 0.0f;
    const float lo_s = (sts[0].window_lo - vols[0].value_offset) / vols[0].value_scale;
    const float hi_s = (sts[0].window_hi - vols[0].value_offset) / vols[0].value_scale;
    const float lo = up ? lo_s - 0.05f - 1e-5f * fabs(lo_s) : -INFINITY;
    const float hi = up ? hi_s + 0.05f + 1e-5f * fabs(hi_s) : INFINITY;
    float vmax[LANES];
    int kbest[LANES];
    mip_march_until(&vols[0], voxels, bricks, pr.ox, pr.oy, pr.oz, pr.dx, pr.dy, pr.dz, pr.k0, pr.k1, pr.kmin, pr.kmax,
                    dt, lo, hi, vmax, kbest CU_STATS_ARG);
    for (int l = 0; l < LANES; ++l) {
      // A lane whose ray met the volume shows its max, or the window's first
      // colour where every sample was skipped below the bottom.
      const float u = kbest[l] != CU_NO_SAMPLE ? window_unit(vols[0].value_offset + vols[0].value_scale * vmax[l],
                                                             sts[0].window_lo, sts[0].window_hi)
                                               : 0.0f;
      const float3 rgb = lut_rgb(sts[0].lut, u);
      const bool some = pr.k0[l] <= pr.k1[l];
      r[l] = some ? rgb.x : 0.0f, g[l] = some ? rgb.y : 0.0f, b[l] = some ? rgb.z : 0.0f, a[l] = some ? 1.0f : 0.0f;
    }
  } else if (style == CU_3D_ISO) {
    iso_march(n, vols, sts, cu->iso_value, cu->forward.xyz, voxels, bricks, pr.ox, pr.oy, pr.oz, pr.dx, pr.dy, pr.dz,
              pr.k0, pr.k1, pr.kmin, pr.kmax, dt, r, g, b, a CU_STATS_ARG);
  } else {
    dvr_march(&vols[0], &sts[0], cu->tf_step_offsets.x, voxels, bricks, tf, tf_prefix, pr.ox, pr.oy, pr.oz, pr.dx,
              pr.dy, pr.dz, pr.k0, pr.k1, pr.kmin, pr.kmax, dt, cu->opacity_cutoff, cu->forward.xyz, r, g, b, a CU_STATS_ARG);
  }
  store_over_background(out, frame->width, px0, py0, id_a, id, frame->background.xyz, r, g, b, a);
}

// CPU path: a work-item shades a packet of PACKET_W x PACKET_H pixels (a
// tile is (CU_TILE / PACKET_W) x (CU_TILE / PACKET_H) work-items), every
// style as PACKET rays in lockstep (shade_packet). A packet that straddles
// closeups is marched once per closeup it covers, the other lanes masked;
// lanes off every closeup (id -1: outside the circle or the frame) write
// nothing.
__kernel void closeups(__global const CuFrame* frame_in, __global const CuCloseup* closeups,
                       __global const int* ids, __global const int2* tiles, __global const CuVolume* volumes,
                       __global const CuStyle* styles_in, __global const ushort* voxels,
                       __global const ushort2* bricks, __global const float4* tf, __global const float* tf_prefix,
                       __global float4* out CU_STATS_KERNEL_PARAM) {
  CU_STATS_BEGIN
  const CuFrame frame = *frame_in;
  const int2 tile = tiles[get_group_id(0)];
  const int px0 = tile.x * CU_TILE + (int)get_local_id(0) * PACKET_W, py0 = tile.y * CU_TILE + (int)get_local_id(1) * PACKET_H;
  const int W = frame.width, H = frame.height;
  int id_a[LANES];
  for (int l = 0; l < LANES; ++l) {
    const int px = px0 + l % PACKET_W, py = py0 + l / PACKET_W;
    id_a[l] = px < W && py < H ? ids[py * W + px] : -1;
    // Every pixel of a listed tile is written: off the closeups, 0 (the
    // tile may have shown a closeup that moved away).
    if (id_a[l] < 0 && px < W && py < H) out[py * W + px] = (float4)(0.0f);
  }
  // Each closeup the packet covers, in lane order of first appearance.
  for (int l = 0; l < LANES; ++l) {
    const int id = id_a[l];
    bool first = id >= 0;
    for (int e = 0; e < l; ++e) first = first && id_a[e] != id;
    if (!first) continue;
    const CuCloseup cu = closeups[id];
    shade_packet(&frame, &cu, id, id_a, px0, py0, volumes, styles_in, voxels, bricks, tf, tf_prefix, out CU_STATS_ARG);
  }
  CU_STATS_FLUSH;
}
#else
__kernel void closeups(__global const CuFrame* frame_in, __global const CuCloseup* closeups,
                       __global const int* ids, __global const int2* tiles, __global const CuVolume* volumes,
                       __global const CuStyle* styles_in, __global const ushort* voxels,
                       __global const ushort2* bricks, __global const float4* tf, __global const float* tf_prefix,
                       __global float4* out CU_STATS_KERNEL_PARAM) {
  CU_STATS_BEGIN
  const CuFrame frame = *frame_in;
  const int2 tile = tiles[get_group_id(0)];
  const int px = tile.x * CU_TILE + (int)get_local_id(0), py = tile.y * CU_TILE + (int)get_local_id(1);
  if (px >= frame.width || py >= frame.height) return;
  const int o = py * frame.width + px;
  const int id = ids[o];
  if (id < 0) {
    out[o] = (float4)(0.0f);  // off the closeups (a closeup may have left this tile)
    return;
  }
  out[o] = closeup_pixel(&frame, closeups, id, px, py, volumes, styles_in, voxels, bricks, tf, tf_prefix CU_STATS_ARG);
  CU_STATS_FLUSH;
}
#endif
