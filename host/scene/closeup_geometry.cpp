#include "host/scene/closeup_geometry.h"

#include <cmath>

#include <glm/gtc/quaternion.hpp>

#include "host/core/error.h"

namespace closeup {

CloseupAxes rotation_axes(const glm::dvec4& q4) {
  glm::dquat q(q4.x, q4.y, q4.z, q4.w);  // glm order: w, x, y, z
  const double n = glm::length(q);
  if (!(n > 0) || !std::isfinite(n)) throw Error("closeup rotation quaternion must be non-zero and finite");
  q = q / n;
  CloseupAxes a;
  a.right = q * glm::dvec3(1, 0, 0);
  a.up = q * glm::dvec3(0, 1, 0);
  a.forward = q * glm::dvec3(0, 0, -1);
  return a;
}

glm::dvec4 axes_rotation(const CloseupAxes& a) {
  const glm::dmat3 m(a.right, a.up, -a.forward);
  const glm::dquat q = glm::normalize(glm::quat_cast(m));
  return {q.w, q.x, q.y, q.z};
}

CloseupAxes slice_axes(Alignment al, const glm::dvec3& normal) {
  CloseupAxes a;
  switch (al) {
    case Alignment::Axial: a.right = {-1, 0, 0}; a.up = {0, 1, 0}; break;
    case Alignment::Coronal: a.right = {-1, 0, 0}; a.up = {0, 0, 1}; break;
    case Alignment::Sagittal: a.right = {0, -1, 0}; a.up = {0, 0, 1}; break;
    case Alignment::Oblique: {
      const double len = glm::length(normal);
      if (!(len > 0) || !std::isfinite(len)) throw Error("oblique closeup normal must be non-zero");
      const glm::dvec3 n = normal / len;
      glm::dvec3 up0 = std::fabs(n.z) > std::cos(glm::radians(25.0)) ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1);
      a.up = glm::normalize(up0 - n * glm::dot(up0, n));
      a.right = glm::cross(a.up, n);
      a.forward = n;
      return a;
    }
  }
  a.forward = glm::cross(a.right, a.up);
  return a;
}

CloseupAxes closeup_axes(const Closeup& c) {
  return c.kind == CloseupKind::Volume3D ? rotation_axes(c.rotation) : slice_axes(c.alignment, c.normal);
}

double closeup_mm_per_px(const Closeup& c) {
  if (c.kind == CloseupKind::Volume3D) {
    const double r = c.radius_px.value_or(0.0);
    return r > 0 ? c.size_mm / (2.0 * r) : 0.0;
  }
  const double w = c.size_px ? c.size_px->x : 0.0;
  return w > 0 ? c.size_mm / w : 0.0;
}

double closeup_magnification(const Closeup& c, const OverviewCamera& cam) {
  const double k = closeup_mm_per_px(c);
  return k > 0 ? cam.pixel_mm / k : 0.0;
}

void place_at_anchors(std::vector<Closeup>& closeups, const OverviewCamera& cam, double size_px) {
  for (Closeup& c : closeups) {
    if (!c.center_px) c.center_px = cam.project(c.center_mm);
    if (c.kind == CloseupKind::Volume3D && !c.radius_px) c.radius_px = 0.5 * size_px;
    if (c.kind == CloseupKind::Slice2D && !c.size_px) c.size_px = glm::dvec2(size_px, size_px);
  }
}

}  // namespace closeup
