#include "tests/reference/closeup_reference.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "kernels/shared/classify.h"       // CU_PET_MODULATION_GAIN
#include "kernels/shared/closeup_ray.h"    // slab_half_count: the slab's sample count
#include "kernels/shared/shading.h"        // the model's bounds and the iso style's constants
#include "tests/reference/overview_reference.h"  // index_chord, interpolant_max

namespace closeup::reference {

namespace {

struct Ref {
  const Volume* v;
  const ShownVolume* s;
  glm::dmat4 w2i;
  double value(glm::dvec3 world) const { return v->sample_index(glm::dvec3(w2i * glm::dvec4(world, 1.0))); }
  // World gradient (per mm) of the interpolated field: central differences
  // of +-1 voxel along each index axis, mapped to world by the transpose of
  // world_to_index (the inverse-transpose of voxel -> world), in double.
  glm::dvec3 gradient(glm::dvec3 world) const {
    const glm::dvec3 pi(w2i * glm::dvec4(world, 1.0));
    glm::dvec3 gi;
    for (int a = 0; a < 3; ++a) {
      glm::dvec3 e(0);
      e[a] = 1;
      gi[a] = 0.5 * (v->sample_index(pi + e) - v->sample_index(pi - e));
    }
    return glm::transpose(glm::dmat3(w2i)) * gi;
  }
  bool inside(glm::dvec3 world) const {
    const glm::dvec3 q(w2i * glm::dvec4(world, 1.0));
    for (int a = 0; a < 3; ++a)
      if (q[a] < -0.5 || q[a] > v->dims[a] - 0.5) return false;
    return true;
  }
};

double unit(double v, glm::dvec2 w) {
  if (w.y > w.x) return std::clamp((v - w.x) / (w.y - w.x), 0.0, 1.0);
  return v >= w.y ? 1.0 : 0.0;
}

glm::dvec3 lut(Lut l, double t) {
  t = std::clamp(t, 0.0, 1.0);
  auto c = [](double x) { return std::clamp(x, 0.0, 1.0); };
  switch (l) {
    case Lut::InvertedGray: return glm::dvec3(1 - t);
    case Lut::Hot: return {c(3 * t), c(3 * t - 1), c(3 * t - 2)};
    case Lut::Rainbow: return {c(std::min(4 * t - 2, 1.0)), c(std::min(4 * t, 4 - 4 * t)), c(std::min(2 - 4 * t, 1.0))};
    default: return glm::dvec3(t);
  }
}

glm::dvec4 tf(const ShownVolume& s, double v) {
  const int n = int(s.tf.entries.size());
  const double u = s.tf.hi > s.tf.lo ? std::clamp((v - s.tf.lo) / (s.tf.hi - s.tf.lo), 0.0, 1.0) : 0.0;
  const double x = u * (n - 1);
  const int i = std::min(int(x), n - 2);
  const double w = x - i;
  return glm::dvec4(s.tf.entries[size_t(i)]) * (1 - w) + glm::dvec4(s.tf.entries[size_t(i) + 1]) * w;
}

double step_opacity(double a, double dt) { return a >= 1 ? 1.0 : 1.0 - std::pow(1.0 - std::clamp(a, 0.0, 1.0), dt); }

// The TF with the opacity of each entry corrected for the step before
// interpolation (the kernels read step-corrected tables).
glm::dvec4 tf_step(const ShownVolume& s, double v, double dt) {
  const int n = int(s.tf.entries.size());
  const double u = s.tf.hi > s.tf.lo ? std::clamp((v - s.tf.lo) / (s.tf.hi - s.tf.lo), 0.0, 1.0) : 0.0;
  const double x = u * (n - 1);
  const int i = std::min(int(x), n - 2);
  const double w = x - i;
  glm::dvec4 a(s.tf.entries[size_t(i)]), b(s.tf.entries[size_t(i) + 1]);
  a.w = step_opacity(a.w, dt);
  b.w = step_opacity(b.w, dt);
  return a * (1 - w) + b * w;
}

// ---------------------------------------------------------------------------
// Closeup geometry, derived here from docs/design.md ("3D closeup", "2D closeup")
// without host/scene/closeup_geometry.h, so that a wrong rotation, basis or
// scale there shows up as a difference from this reference.

struct Axes {
  glm::dvec3 right, up, forward;  // 2D: forward is the slab direction (either sign)
};

glm::dvec3 rotate_about(glm::dvec3 v, glm::dvec3 unit_axis, double angle) {  // Rodrigues
  return v * std::cos(angle) + glm::cross(unit_axis, v) * std::sin(angle) +
         unit_axis * glm::dot(unit_axis, v) * (1 - std::cos(angle));
}

// q = (w, x, y, z), normalised, maps camera right (+X), up (+Y) and forward
// (-Z) to world: the columns of its rotation matrix.
Axes rotation_axes_3d(glm::dvec4 q) {
  q /= std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  const double w = q.x, x = q.y, y = q.z, z = q.w;
  const glm::dvec3 col_x(1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y));
  const glm::dvec3 col_y(2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x));
  const glm::dvec3 col_z(2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y));
  return {col_x, col_y, -col_z};
}

// The presets' right and up, and the normal axis each is named after.
Axes preset_axes(Alignment a) {
  switch (a) {
    case Alignment::Coronal: return {{-1, 0, 0}, {0, 0, 1}, {0, 1, 0}};
    case Alignment::Sagittal: return {{0, -1, 0}, {0, 0, 1}, {1, 0, 0}};
    default: return {{-1, 0, 0}, {0, 1, 0}, {0, 0, 1}};  // axial
  }
}

Axes slice_axes_2d(Alignment a, glm::dvec3 n) {
  if (a != Alignment::Oblique) return preset_axes(a);
  n = glm::normalize(n);
  // The preset whose normal axis (axial z, coronal y, sagittal x) is nearest n.
  const glm::dvec3 m = glm::abs(n);
  const Alignment near = m.z >= m.y && m.z >= m.x ? Alignment::Axial : m.y >= m.x ? Alignment::Coronal : Alignment::Sagittal;
  Axes p = preset_axes(near);
  // That axis with the sign nearer n, turned onto n by the smallest rotation
  // (at most 90 degrees: about axis x n by the angle between them).
  const glm::dvec3 from = glm::dot(p.forward, n) >= 0 ? p.forward : -p.forward;
  const glm::dvec3 axis = glm::cross(from, n);
  const double s = glm::length(axis), c = glm::dot(from, n);
  if (s > 0) {
    const double angle = std::atan2(s, c);
    p.right = rotate_about(p.right, axis / s, angle);
    p.up = rotate_about(p.up, axis / s, angle);
  }
  p.forward = n;
  return p;
}

Axes closeup_axes_ref(const Closeup& c) {
  if (c.kind == CloseupKind::Volume3D) return rotation_axes_3d(c.rotation);
  Axes a = slice_axes_2d(c.alignment, c.normal);
  if (c.alignment != Alignment::Oblique) a.forward = glm::cross(a.right, a.up);
  return a;
}

// mm per screen pixel: 3D k = d / (2 r), 2D k = d / w.
double mm_per_px_ref(const Closeup& c) {
  return c.kind == CloseupKind::Volume3D ? c.size_mm / (2.0 * *c.radius_px) : c.size_mm / c.size_px->x;
}

// The shading and ghosting model (docs/design-notes.md "Shading and
// ghosting"), in double: the premultiplied colour of a sample of volume r at
// `world` whose straight colour is rgb and step-corrected opacity a. Lit
// by a headlight along -forward (orthographic: light = view = half vector),
// two-sided; without a normal (a gradient below the noise band, see shade)
// lit as facing, no highlight. Gradient-magnitude modulation and
// ghosting scale the extinction per mm: a -> 1 - (1 - a)^f. Ghosting (the
// context of the ghosting style): f = 1 - w (1 - (1 - |n.v|)^kappa),
// w = 1 / (1 + (d / falloff)^4), d the distance from the closeup's centre.
// The lit colour of straight colour rgb at world gradient g (sets ndv to
// the facing |n.v|). Normal weight: 0 for |g| up to CU_GRADIENT_EPS of the
// TF's range per mm (no normal: facing, no highlight), 1 from twice that,
// linear between.
glm::dvec3 shade(const ShadingParams& sh, const Ref& r, glm::dvec3 g, glm::dvec3 forward, glm::dvec3 rgb, double& ndv) {
  const double gl = glm::length(g);
  const double eps = double(CU_GRADIENT_EPS) * (double(r.s->tf.hi) - double(r.s->tf.lo));
  const double wn = std::clamp((gl - eps) / eps, 0.0, 1.0);
  const double cosine = gl > 0 ? std::min(1.0, std::fabs(glm::dot(g, forward)) / gl) : 1.0;
  ndv = 1.0 - wn * (1.0 - cosine);
  if (!sh.on) return rgb;
  const double spec = wn * sh.specular * std::pow(ndv, sh.shininess);
  return glm::clamp(rgb * (sh.ambient + sh.diffuse * ndv) + glm::dvec3(spec), 0.0, 1.0);
}

glm::dvec4 lit(const Closeup& c, glm::dvec3 forward, const Ref& r, glm::dvec3 world, glm::dvec3 rgb, double a,
               bool ghost, double dt) {
  const ShadingParams sh = r.s->shading.value_or(shading_defaults(r.s->modality));
  if (a > 0 && (ghost || sh.on || sh.gradient_scale > 0)) {
    // A sample fainter than CU_SHADE_MIN_OPACITY_PER_MM per mm has no normal.
    const glm::dvec3 g = a >= double(CU_SHADE_MIN_OPACITY_PER_MM) * dt ? r.gradient(world) : glm::dvec3(0);
    double ndv;
    rgb = shade(sh, r, g, forward, rgb, ndv);
    double f = sh.gradient_scale > 0 ? std::min(1.0, glm::length(g) / sh.gradient_scale) : 1.0;
    if (ghost) {
      const double kappa = c.ghosting.kappa.value_or(kGhostKappa);
      const double falloff = c.ghosting.falloff_mm.value_or(kGhostFalloffOfDiameter * c.size_mm);
      const double d = glm::length(world - c.center_mm) / falloff;
      const double w = 1.0 / (1.0 + d * d * d * d);
      f *= 1.0 - w * (1.0 - std::pow(1.0 - ndv, kappa));
    }
    a = 1.0 - std::pow(1.0 - a, f);
  }
  return glm::dvec4(rgb * a, a);
}

// Slot of the first PET volume and of the first other one.
void split_pet(const std::vector<Ref>& r, int& base, int& pt) {
  base = pt = -1;
  for (int j = 0; j < int(r.size()); ++j) {
    if (r[size_t(j)].s->modality == Modality::PT && pt < 0) pt = j;
    else if (base < 0) base = j;
  }
}

// Clips the ray o + t forward, t in [t0, t1], to the index box of volume r
// ([-0.5, n - 0.5] per axis); false when it misses.
bool clip_to_box(const Ref& r, glm::dvec3 o, glm::dvec3 forward, double& t0, double& t1) {
  return index_chord(*r.v, glm::dvec3(r.w2i * glm::dvec4(o, 1)), glm::dvec3(r.w2i * glm::dvec4(forward, 0)), t0, t1);
}

// The first crossing of the iso value between lattice samples k0..k1 along
// at(t), refined by 30 bisection steps; NaN when there is none.
template <class At>
double iso_crossing(const At& at, double iso, long k0, long k1, double dt) {
  for (long kk = k0 + 1; kk <= k1; ++kk) {
    const double va = at((kk - 1) * dt), vb = at(kk * dt);
    if ((va < iso) == (vb < iso)) continue;
    double ta = (kk - 1) * dt, tb = kk * dt, fa = va;
    for (int it = 0; it < 30; ++it) {
      const double tm = 0.5 * (ta + tb), vm = at(tm);
      if ((fa < iso) == (vm < iso)) ta = tm, fa = vm;
      else tb = tm;
    }
    return 0.5 * (ta + tb);
  }
  return std::numeric_limits<double>::quiet_NaN();
}

// The MIPs (3D closeup, slab) take the exact max of the interpolant over
// the marched stretch (overview_reference.h interpolant_max: closed form
// piece by piece); the kernels' refined max is within their tolerance of it.
// Returns the max and the t where it lies along o + t forward.
std::pair<double, double> interpolant_max_on(const Ref& r, glm::dvec3 o, glm::dvec3 forward, double t0, double t1) {
  const glm::dvec3 oi(r.w2i * glm::dvec4(o, 1.0)), di(r.w2i * glm::dvec4(forward, 0.0));
  double t = t0;
  const double m = interpolant_max(*r.v, oi, di, t0, t1, &t);
  return {m, t};
}

glm::dvec4 render3d(const Closeup& c, const std::vector<Ref>& r, double dt, double dx, double dy) {
  const Axes ax = closeup_axes_ref(c);
  const double k = mm_per_px_ref(c);
  const glm::dvec3 o = c.center_mm + ax.right * (dx * k) + ax.up * (dy * k);
  const double R = 0.5 * c.size_mm, rho2 = (dx * dx + dy * dy) * k * k;
  if (rho2 > R * R) return glm::dvec4(0);
  const double half = std::sqrt(R * R - rho2);
  double t0 = -half, t1 = half;
  const bool single = c.style3d == Style3D::Mip || c.style3d == Style3D::Dvr || c.style3d == Style3D::Iso || r.size() == 1;
  if (single && !clip_to_box(r[0], o, ax.forward, t0, t1)) return glm::dvec4(0);  // the primary volume's box
  const long k0 = long(std::ceil(t0 / dt)), k1 = long(std::floor(t1 / dt));
  auto at = [&](size_t j, double t) { return r[j].value(o + ax.forward * t); };

  if (c.style3d == Style3D::Mip) {
    if (k0 > k1) return glm::dvec4(0);  // no lattice sample: a miss, as the kernels count it
    const double best = interpolant_max_on(r[0], o, ax.forward, t0, t1).first;
    return glm::dvec4(lut(r[0].s->lut, unit(best, r[0].s->window)), 1);
  }
  if (c.style3d == Style3D::Iso) {
    const double iso = c.iso_value.value_or(0.5 * (r[0].s->window.x + r[0].s->window.y));
    const double th = iso_crossing([&](double t) { return at(0, t); }, iso, k0, k1, dt);
    if (std::isnan(th)) return glm::dvec4(0);
    const glm::dvec3 pw = o + ax.forward * th;
    const glm::dvec3 pi(r[0].w2i * glm::dvec4(pw, 1));
    glm::dvec3 gi;
    for (int a = 0; a < 3; ++a) {
      glm::dvec3 e(0);
      e[a] = 1;
      gi[a] = r[0].v->sample_index(pi + e) - r[0].v->sample_index(pi - e);
    }
    // world gradient = (world_to_index 3x3)^T * index gradient
    const glm::dvec3 g = glm::transpose(glm::dmat3(r[0].w2i)) * gi;
    const glm::dvec3 view = -ax.forward;
    const glm::dvec3 n = glm::length(g) > 0 ? glm::normalize(g) : view;
    const double ndv = std::fabs(glm::dot(n, view));
    glm::dvec3 base(CU_ISO_BASE_R, CU_ISO_BASE_G, CU_ISO_BASE_B);
    if (r.size() > 1 && r[1].inside(pw)) {  // the second volume tints only inside its box
      const double u = unit(r[1].value(pw), r[1].s->window);
      base = base * (1 - u) + lut(r[1].s->fused_lut, u) * u;
    }
    const double spec = double(CU_ISO_SPECULAR) * std::pow(ndv, double(CU_ISO_SHININESS));
    return glm::dvec4(
        glm::clamp(base * (double(CU_ISO_AMBIENT) + double(CU_ISO_DIFFUSE) * ndv) + glm::dvec3(spec), 0.0, 1.0), 1);
  }
  glm::dvec4 acc(0);
  for (long kk = k0; kk <= k1; ++kk) {
    const double t = kk * dt;
    glm::dvec4 s(0);
    const glm::dvec3 q = o + ax.forward * t;
    if (c.style3d == Style3D::Dvr || r.size() == 1) {
      const glm::dvec4 e = tf_step(*r[0].s, at(0, t), dt);
      s = lit(c, ax.forward, r[0], q, glm::dvec3(e), e.w, false, dt);
    } else if (c.style3d == Style3D::PetModulatedCt) {
      // Optical-depth form: the CT's TF opacity per mm times the gain and
      // the squared uptake is the extinction per mm; outside the CT's box
      // nothing, outside the PET's box no uptake.
      int base, pt;
      split_pet(r, base, pt);
      if (base < 0) base = 0;
      const Ref& ct = r[size_t(base)];
      if (ct.inside(q)) {
        const glm::dvec4 e = tf(*ct.s, at(size_t(base), t));
        const double m = pt < 0 ? 1.0 : r[size_t(pt)].inside(q) ? unit(at(size_t(pt), t), r[size_t(pt)].s->window) : 0.0;
        double tau = std::max(e.w, 0.0) * CU_PET_MODULATION_GAIN * m * m * dt;
        glm::dvec3 rgb = glm::dvec3(e) * (1 - m) + lut(r[size_t(pt >= 0 ? pt : base)].s->fused_lut, m) * m;
        // Shaded by the CT's gradient; its magnitude modulates the extinction.
        const ShadingParams sh = ct.s->shading.value_or(shading_defaults(ct.s->modality));
        if (tau > 0 && (sh.on || sh.gradient_scale > 0)) {
          const glm::dvec3 g = tau >= double(CU_SHADE_MIN_OPACITY_PER_MM) * dt ? ct.gradient(q) : glm::dvec3(0);
          double ndv;
          rgb = shade(sh, ct, g, ax.forward, rgb, ndv);
          if (sh.gradient_scale > 0) tau *= std::min(1.0, glm::length(g) / sh.gradient_scale);
        }
        const double a = -std::expm1(-tau);
        s = glm::dvec4(rgb * a, a);
      }
    } else {
      double keep = 1, asum = 0;
      glm::dvec3 sum(0);
      for (size_t j = 0; j < r.size(); ++j) {
        if (!r[j].inside(q)) continue;  // absent outside its box
        const glm::dvec4 e = tf_step(*r[j].s, at(j, t), dt);
        const bool ghost = c.style3d == Style3D::Ghosting && r[j].s->modality != Modality::PT;
        const glm::dvec4 l = lit(c, ax.forward, r[j], q, glm::dvec3(e), e.w, ghost, dt);
        keep *= 1 - l.w;
        sum += glm::dvec3(l);
        asum += l.w;
      }
      const double a = 1 - keep;
      s = asum > 0 ? glm::dvec4(sum * (a / asum), a) : glm::dvec4(0);
    }
    // The ray ends where its opacity reaches the cut-off: a sample that
    // would cross it counts for the part of its step before that point
    // (constant extinction over the step: its straight colour times the
    // opacity left), so the cut-off does not depend on the step. The ray
    // then ends opaque, what lies behind taken to look like what it
    // accumulated (its colour over the cut-off).
    const double cut = double(kOpacityCutoff);
    if (acc.w + (1 - acc.w) * s.w >= cut) {
      acc += glm::dvec4(glm::dvec3(s) * ((cut - acc.w) / s.w), 0);
      return glm::dvec4(glm::dvec3(acc) / cut, 1);
    }
    acc += (1 - acc.w) * s;
  }
  return acc;
}

glm::dvec4 render2d(const Closeup& c, const std::vector<Ref>& r, double step, double dx, double dy) {
  const Axes ax = closeup_axes_ref(c);
  const double k = mm_per_px_ref(c);
  const glm::dvec3 p = c.center_mm + ax.right * (dx * k) + ax.up * (dy * k);
  const int half_n = slab_half_count(float(c.thickness_mm), float(step));
  std::vector<double> agg(r.size());
  std::vector<bool> inside(r.size());
  for (size_t j = 0; j < r.size(); ++j) {
    const bool use_max = c.style2d == Style2D::Mip || (c.style2d == Style2D::Fused && r[j].s->modality == Modality::PT);
    double m = use_max ? -1e300 : 0.0;
    int count = 0;
    for (int s = -half_n; s <= half_n; ++s) {
      const glm::dvec3 q = p + ax.forward * (s * step);
      if (!r[j].inside(q)) continue;
      const double v = r[j].value(q);
      m = use_max ? std::max(m, v) : m + v;
      ++count;
    }
    double t0 = -half_n * step, t1 = half_n * step;
    if (use_max && half_n > 0 && clip_to_box(r[j], p, ax.forward, t0, t1))
      m = std::max(m, interpolant_max_on(r[j], p, ax.forward, t0, t1).first);
    inside[j] = count > 0;
    agg[j] = use_max ? m : (count ? m / count : 0.0);
  }
  if (c.style2d != Style2D::Fused || r.size() == 1) {
    if (!inside[0]) return glm::dvec4(0);
    const Lut l = c.style2d == Style2D::Fused ? r[0].s->fused_lut : r[0].s->lut;
    return glm::dvec4(lut(l, unit(agg[0], r[0].s->window)), 1);
  }
  int base, pt;
  split_pet(r, base, pt);
  glm::dvec3 rgb(0);
  double alpha = 0;
  if (base >= 0 && inside[size_t(base)]) {
    rgb = glm::dvec3(unit(agg[size_t(base)], r[size_t(base)].s->window));
    alpha = 1;
  }
  if (pt >= 0 && inside[size_t(pt)]) {
    const double u = unit(agg[size_t(pt)], r[size_t(pt)].s->window);
    rgb = rgb * (1 - u) + lut(r[size_t(pt)].s->fused_lut, u) * u;
    alpha = std::max(alpha, u);
  }
  if (alpha <= 0) return glm::dvec4(0);
  return glm::dvec4(rgb, 1);
}

// Picking (closeup_position in kernels/closeups.cl): the ray parameter of
// what the 3D closeup's pixel ray shows in its primary volume, NaN for
// none. MIP: the first lattice sample of the max; iso: the crossing; the
// emission-absorption styles: the first sample at which the primary
// volume's step-corrected TF opacity, accumulated front to back, reaches
// half of what the whole ray accumulates (up to the cut-off).
double pick3d(const Closeup& c, const Ref& r, double dt, glm::dvec3 o, glm::dvec3 forward, double half_chord) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  double t0 = -half_chord, t1 = half_chord;
  if (!clip_to_box(r, o, forward, t0, t1)) return nan;
  const long k0 = long(std::ceil(t0 / dt)), k1 = long(std::floor(t1 / dt));
  auto at = [&](double t) { return r.value(o + forward * t); };
  if (c.style3d == Style3D::Mip) {
    if (k0 > k1) return nan;
    return interpolant_max_on(r, o, forward, t0, t1).second;
  }
  if (c.style3d == Style3D::Iso)
    return iso_crossing(at, c.iso_value.value_or(0.5 * (r.s->window.x + r.s->window.y)), k0, k1, dt);
  double total = 0;
  for (long kk = k0; kk <= k1 && total < kOpacityCutoff; ++kk) total += (1 - total) * tf_step(*r.s, at(kk * dt), dt).w;
  double acc = 0;
  for (long kk = k0; kk <= k1 && total > 0; ++kk) {
    acc += (1 - acc) * tf_step(*r.s, at(kk * dt), dt).w;
    if (acc >= 0.5 * total) return kk * dt;
  }
  return nan;
}

}  // namespace

glm::dvec4 closeup_position(const Closeup& c, const std::vector<const Volume*>& vols,
                            const std::vector<const ShownVolume*>& shown, double step, int px, int py) {
  const Ref r{vols[0], shown[0], glm::inverse(vols[0]->voxel_to_world())};
  double min_spacing = 1e300;
  for (const Volume* v : vols) min_spacing = std::min(min_spacing, v->min_spacing());
  const Axes ax = closeup_axes_ref(c);
  const double k = mm_per_px_ref(c);
  const double dx = px + 0.5 - c.center_px->x, dy = c.center_px->y - (py + 0.5);
  const glm::dvec3 o = c.center_mm + ax.right * (dx * k) + ax.up * (dy * k);
  if (c.kind != CloseupKind::Volume3D) return glm::dvec4(o, 0);
  const double R = 0.5 * c.size_mm, rho2 = (dx * dx + dy * dy) * k * k;
  const double t = rho2 > R * R ? std::numeric_limits<double>::quiet_NaN()
                                : pick3d(c, r, step * min_spacing, o, ax.forward, std::sqrt(R * R - rho2));
  return glm::dvec4(o + ax.forward * t, t);
}

int closeup_id(const std::vector<Closeup>& cs, int px, int py) {
  int id = -1;
  for (size_t i = 0; i < cs.size(); ++i) {
    const Closeup& c = cs[i];
    const double dx = px + 0.5 - c.center_px->x, dy = c.center_px->y - (py + 0.5);
    const bool in = c.kind == CloseupKind::Volume3D
                        ? dx * dx + dy * dy <= *c.radius_px * *c.radius_px
                        : std::fabs(dx) <= 0.5 * c.size_px->x && std::fabs(dy) <= 0.5 * c.size_px->y;
    if (in) id = int(i);
  }
  return id;
}

glm::dvec4 closeup_pixel(const Closeup& c, const std::vector<const Volume*>& vols,
                         const std::vector<const ShownVolume*>& shown, double step, int px, int py,
                         glm::dvec3 background) {
  std::vector<Ref> r;
  double min_spacing = 1e300;
  for (size_t j = 0; j < vols.size(); ++j) {
    r.push_back({vols[j], shown[j], glm::inverse(vols[j]->voxel_to_world())});
    min_spacing = std::min(min_spacing, vols[j]->min_spacing());
  }
  const double dt = step * min_spacing;
  const double dx = px + 0.5 - c.center_px->x, dy = c.center_px->y - (py + 0.5);
  const glm::dvec4 col = c.kind == CloseupKind::Volume3D ? render3d(c, r, dt, dx, dy) : render2d(c, r, dt, dx, dy);
  return glm::dvec4(glm::dvec3(col) + (1 - col.w) * background, 1);
}

}  // namespace closeup::reference
