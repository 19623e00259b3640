#include "host/scene/camera.h"

#include <cmath>

#include "host/core/error.h"

namespace closeup {

void named_view_axes(View v, glm::dvec3& forward, glm::dvec3& up) {
  switch (v) {
    case View::Anterior: forward = {0, -1, 0}; up = {0, 0, 1}; return;
    case View::Posterior: forward = {0, 1, 0}; up = {0, 0, 1}; return;
    case View::Left: forward = {1, 0, 0}; up = {0, 0, 1}; return;
    case View::Right: forward = {-1, 0, 0}; up = {0, 0, 1}; return;
    case View::Superior: forward = {0, 0, -1}; up = {0, 1, 0}; return;
    case View::Inferior: forward = {0, 0, 1}; up = {0, 1, 0}; return;
  }
}

void overview_axes(const OverviewSettings& s, glm::dvec3& forward, glm::dvec3& up, glm::dvec3& right) {
  glm::dvec3 f, u;
  named_view_axes(s.view, f, u);
  // Azimuth: counter-clockwise about world +z seen from above.
  const double a = glm::radians(s.azimuth_deg);
  auto rot_z = [a](glm::dvec3 v) {
    return glm::dvec3(std::cos(a) * v.x - std::sin(a) * v.y, std::sin(a) * v.x + std::cos(a) * v.y, v.z);
  };
  f = rot_z(f);
  u = rot_z(u);
  // Elevation: tilt about the rotated right axis; positive looks down.
  const double e = glm::radians(s.elevation_deg);
  forward = glm::normalize(std::cos(e) * f - std::sin(e) * u);
  up = glm::normalize(std::sin(e) * f + std::cos(e) * u);
  right = glm::normalize(glm::cross(forward, up));
}

OverviewCamera make_overview_camera(const OverviewSettings& s, const Volume& reference, int width, int height) {
  if (width <= 0 || height <= 0)
    throw Error("image size " + std::to_string(width) + "x" + std::to_string(height) + " must be at least 1x1");
  OverviewCamera c;
  c.width = width;
  c.height = height;
  overview_axes(s, c.forward, c.up, c.right);
  const Box3 box = reference.world_bounds();
  c.center = s.center_mm ? *s.center_mm : box.center();
  c.fov_mm = s.fov_mm ? *s.fov_mm : box.diagonal();
  if (!(c.fov_mm > 0) || !std::isfinite(c.fov_mm)) throw Error("fov_mm must be > 0");
  c.pixel_mm = c.fov_mm / width;
  c.perspective = s.perspective;
  c.eye_distance_mm = 0.5 * c.fov_mm / std::tan(glm::radians(kPerspectiveHalfAngleDeg));
  return c;
}

void OverviewCamera::pixel_ray(double px, double py, glm::dvec3& origin, glm::dvec3& dir) const {
  const glm::dvec3 p = center + right * ((px + 0.5 - width * 0.5) * pixel_mm) +
                       up * ((height * 0.5 - py - 0.5) * pixel_mm);
  if (!perspective) {
    origin = p;
    dir = forward;
    return;
  }
  origin = center - forward * eye_distance_mm;
  dir = glm::normalize(p - origin);
}

glm::dvec2 OverviewCamera::project(const glm::dvec3& world) const {
  glm::dvec3 q = world - center;
  double scale = 1.0;
  if (perspective) {
    const double z = glm::dot(q, forward) + eye_distance_mm;
    scale = z > 1e-9 ? eye_distance_mm / z : 0.0;
  }
  const double x = glm::dot(q, right) * scale / pixel_mm;
  const double y = glm::dot(q, up) * scale / pixel_mm;
  return {width * 0.5 + x, height * 0.5 - y};
}

}  // namespace closeup
