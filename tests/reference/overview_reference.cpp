#include "tests/reference/overview_reference.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace closeup::reference {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Trilinear interpolation of the stored values at index point q, clamped to
// the voxel centres (docs/design.md "Sampling"), in physical units.
double trilinear(const Volume& vol, glm::dvec3 q) {
  double w[3];
  int i0[3], i1[3];
  for (int a = 0; a < 3; ++a) {
    const double c = std::min(std::max(q[a], 0.0), double(vol.dims[a] - 1));
    i0[a] = std::min(int(std::floor(c)), vol.dims[a] - 1);
    i1[a] = std::min(i0[a] + 1, vol.dims[a] - 1);
    w[a] = c - i0[a];
  }
  double f = 0;
  for (int corner = 0; corner < 8; ++corner) {
    const int x = (corner & 1) ? i1[0] : i0[0], y = (corner & 2) ? i1[1] : i0[1], z = (corner & 4) ? i1[2] : i0[2];
    const double weight = ((corner & 1) ? w[0] : 1 - w[0]) * ((corner & 2) ? w[1] : 1 - w[1]) *
                          ((corner & 4) ? w[2] : 1 - w[2]);
    if (weight != 0) f += weight * double(vol.stored[(size_t(z) * vol.dims.y + y) * vol.dims.x + x]);
  }
  return vol.value_offset + vol.value_scale * f;
}

glm::dvec3 rotate_about(glm::dvec3 v, glm::dvec3 axis, double angle) {  // Rodrigues
  axis = glm::normalize(axis);
  return v * std::cos(angle) + glm::cross(axis, v) * std::sin(angle) +
         axis * glm::dot(axis, v) * (1 - std::cos(angle));
}
}  // namespace

bool index_chord(const Volume& vol, glm::dvec3 oi, glm::dvec3 di, double& t0, double& t1) {
  for (int a = 0; a < 3; ++a) {
    const double lo = -0.5, hi = vol.dims[a] - 0.5;
    if (di[a] == 0.0) {
      if (oi[a] < lo || oi[a] > hi) return false;
      continue;
    }
    double ta = (lo - oi[a]) / di[a], tb = (hi - oi[a]) / di[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 <= t1;
}

RefCamera reference_camera(const OverviewSettings& s, const Volume& ref, int width, int height) {
  // docs/design.md table: forward and up per named view.
  static const double table[6][6] = {
      {0, -1, 0, 0, 0, 1}, {0, 1, 0, 0, 0, 1}, {1, 0, 0, 0, 0, 1},
      {-1, 0, 0, 0, 0, 1}, {0, 0, -1, 0, 1, 0}, {0, 0, 1, 0, 1, 0},
  };
  const double* t = table[int(s.view)];
  glm::dvec3 f(t[0], t[1], t[2]), u(t[3], t[4], t[5]);
  const double az = s.azimuth_deg * M_PI / 180.0, el = s.elevation_deg * M_PI / 180.0;
  f = rotate_about(f, {0, 0, 1}, az);
  u = rotate_about(u, {0, 0, 1}, az);
  const glm::dvec3 r = glm::cross(f, u);
  // Positive elevation looks down: rotate forward and up about right by -el.
  const glm::dvec3 f2 = rotate_about(f, r, -el), u2 = rotate_about(u, r, -el);
  RefCamera c;
  c.forward = f2;
  c.up = u2;
  c.right = glm::cross(f2, u2);
  // World box around the 8 index corners.
  glm::dvec3 lo(1e300), hi(-1e300);
  const glm::dmat4 m = ref.voxel_to_world();
  for (int i = 0; i < 8; ++i) {
    glm::dvec3 w(m * glm::dvec4((i & 1) ? ref.dims.x - 0.5 : -0.5, (i & 2) ? ref.dims.y - 0.5 : -0.5,
                                (i & 4) ? ref.dims.z - 0.5 : -0.5, 1.0));
    lo = glm::min(lo, w);
    hi = glm::max(hi, w);
  }
  c.center = s.center_mm ? *s.center_mm : (lo + hi) * 0.5;
  const double fov = s.fov_mm ? *s.fov_mm : glm::length(hi - lo);
  c.pixel_mm = fov / width;
  c.width = width;
  c.height = height;
  c.perspective = s.perspective;
  c.eye_distance_mm = 0.5 * fov / std::tan(15.0 * M_PI / 180.0);
  return c;
}

void RefCamera::ray(int px, int py, glm::dvec3& o, glm::dvec3& d) const {
  const glm::dvec3 p = center + right * ((px + 0.5 - width / 2.0) * pixel_mm) +
                       up * ((height / 2.0 - py - 0.5) * pixel_mm);
  if (perspective) {
    o = center - forward * eye_distance_mm;
    d = glm::normalize(p - o);
  } else {
    o = p;
    d = forward;
  }
}

namespace {
// Pixel (px, py)'s ray: world (o, d), index space (oi, di), and its chord
// [t0, t1] through the box; false when it misses.
struct PixelRay {
  glm::dvec3 o, d, oi, di;
  double t0, t1;
};
bool pixel_ray(const Volume& vol, const RefCamera& cam, int px, int py, PixelRay& r) {
  cam.ray(px, py, r.o, r.d);
  const glm::dmat4 w2i = glm::inverse(vol.voxel_to_world());
  r.oi = glm::dvec3(w2i * glm::dvec4(r.o, 1.0));
  r.di = glm::dvec3(w2i * glm::dvec4(r.d, 0.0));
  r.t0 = cam.perspective ? 0.0 : -1e300;
  r.t1 = 1e300;
  return index_chord(vol, r.oi, r.di, r.t0, r.t1);
}
}  // namespace

RefPixel reference_pixel(const Volume& vol, const RefCamera& cam, double step, int px, int py) {
  RefPixel out{kNaN, glm::dvec3(kNaN), kNaN, -1};
  PixelRay ray;
  if (!pixel_ray(vol, cam, px, py, ray)) return out;
  const glm::dvec3 o = ray.o, d = ray.d, oi = ray.oi, di = ray.di;
  const double t0 = ray.t0, t1 = ray.t1;
  const double dt = step * vol.min_spacing();
  const long k0 = long(std::ceil(t0 / dt)), k1 = long(std::floor(t1 / dt));
  double best = -std::numeric_limits<double>::infinity();
  long kb = -1;
  bool any = false;
  for (long k = k0; k <= k1; ++k) {
    const double v = vol.sample_index(oi + di * (double(k) * dt));
    if (!any || v > best) {
      best = v;
      kb = k;
      any = true;
    }
  }
  if (!any) return out;
  out.value = best;
  out.k = kb;
  out.position = o + d * (double(kb) * dt);
  out.depth = glm::dot(out.position - cam.center, cam.forward);
  return out;
}

double interpolant_max(const Volume& vol, glm::dvec3 oi, glm::dvec3 di, double t0, double t1, double* t_max) {
  // The pieces: the stretch cut where the ray crosses a voxel-centre plane.
  std::vector<double> cuts{t0, t1};
  for (int a = 0; a < 3; ++a) {
    if (di[a] == 0.0) continue;
    for (int i = 0; i < vol.dims[a]; ++i) {
      const double t = (double(i) - oi[a]) / di[a];
      if (t > t0 && t < t1) cuts.push_back(t);
    }
  }
  std::sort(cuts.begin(), cuts.end());
  auto f = [&](double t) { return trilinear(vol, oi + di * t); };
  double best = f(t0), tb = t0;
  auto consider = [&](double t) {
    const double v = f(t);
    if (v > best) best = v, tb = t;
  };
  for (size_t i = 0; i + 1 < cuts.size(); ++i) {
    const double a = cuts[i], b = cuts[i + 1], L = b - a;
    consider(b);
    if (!(L > 0)) continue;
    // The piece's cubic p(s), s in [0, 1], through its values at s = 0,
    // 1/3, 2/3, 1 (Newton's divided differences), then p'(s) = 0.
    const double y0 = f(a), y1 = f(a + L / 3), y2 = f(a + 2 * L / 3), y3 = f(b);
    const double c1 = 3 * (y1 - y0), c2 = 4.5 * (y2 - 2 * y1 + y0), c3 = 4.5 * (y3 - 3 * y2 + 3 * y1 - y0);
    // p(s) = y0 + c1 s + c2 s (s - 1/3) + c3 s (s - 1/3) (s - 2/3), so
    // p'(s) = qc + qb s + qa s^2 with:
    const double qc = c1 - c2 / 3 + c3 * 2.0 / 9.0, qb = 2 * (c2 - c3), qa = 3 * c3;
    const double scale = std::abs(qa) + std::abs(qb) + std::abs(qc);
    if (scale == 0) continue;
    if (std::abs(qa) <= 1e-12 * scale) {
      if (qb != 0 && -qc / qb > 0 && -qc / qb < 1) consider(a + L * (-qc / qb));
      continue;
    }
    const double disc = qb * qb - 4 * qa * qc;
    if (disc < 0) continue;
    const double q = -0.5 * (qb + std::copysign(std::sqrt(disc), qb));
    for (double s : {q / qa, q != 0 ? qc / q : 0.0})
      if (s > 0 && s < 1) consider(a + L * s);
  }
  if (t_max) *t_max = tb;
  return best;
}

RefPixel reference_pixel_exact(const Volume& vol, const RefCamera& cam, double step, int px, int py) {
  RefPixel out{kNaN, glm::dvec3(kNaN), kNaN, -1};
  PixelRay ray;
  if (!pixel_ray(vol, cam, px, py, ray)) return out;
  const double dt = step * vol.min_spacing();
  if (std::ceil(ray.t0 / dt) > std::floor(ray.t1 / dt)) return out;
  double tb = 0;
  out.value = interpolant_max(vol, ray.oi, ray.di, ray.t0, ray.t1, &tb);
  out.position = ray.o + ray.d * tb;
  out.depth = glm::dot(out.position - cam.center, cam.forward);
  return out;
}

std::vector<RefPixel> reference_overview(const Volume& vol, const RefCamera& cam, double step) {
  std::vector<RefPixel> out(size_t(cam.width) * cam.height);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) out[size_t(y) * cam.width + x] = reference_pixel(vol, cam, step, x, y);
  return out;
}

}  // namespace closeup::reference
