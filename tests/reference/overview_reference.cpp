#include "tests/reference/overview_reference.h"

#include <cmath>
#include <limits>

namespace closeup::reference {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

glm::dvec3 rotate_about(glm::dvec3 v, glm::dvec3 axis, double angle) {  // Rodrigues
  axis = glm::normalize(axis);
  return v * std::cos(angle) + glm::cross(axis, v) * std::sin(angle) +
         axis * glm::dot(axis, v) * (1 - std::cos(angle));
}
}  // namespace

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

RefPixel reference_pixel(const Volume& vol, const RefCamera& cam, double step, int px, int py) {
  RefPixel out{kNaN, glm::dvec3(kNaN), kNaN, -1};
  glm::dvec3 o, d;
  cam.ray(px, py, o, d);
  const glm::dmat4 w2i = glm::inverse(vol.voxel_to_world());
  const glm::dvec3 oi(w2i * glm::dvec4(o, 1.0)), di(w2i * glm::dvec4(d, 0.0));
  double t0 = cam.perspective ? 0.0 : -1e300, t1 = 1e300;
  const glm::dvec3 n(vol.dims);
  for (int a = 0; a < 3; ++a) {
    const double lo = -0.5, hi = n[a] - 0.5;
    if (di[a] == 0.0) {
      if (oi[a] < lo || oi[a] > hi) return out;
      continue;
    }
    double ta = (lo - oi[a]) / di[a], tb = (hi - oi[a]) / di[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (t0 > t1) return out;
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

std::vector<RefPixel> reference_overview(const Volume& vol, const RefCamera& cam, double step) {
  std::vector<RefPixel> out(size_t(cam.width) * cam.height);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) out[size_t(y) * cam.width + x] = reference_pixel(vol, cam, step, x, y);
  return out;
}

}  // namespace closeup::reference
