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
      // The preset whose normal axis (axial z, coronal y, sagittal x) is
      // nearest n, turned by the smallest rotation taking that axis (with the
      // sign nearer n) onto n: a slightly tilted slice looks like its preset.
      const glm::dvec3 m = glm::abs(n);
      const Alignment near = m.z >= m.y && m.z >= m.x ? Alignment::Axial
                             : m.y >= m.x              ? Alignment::Coronal
                                                       : Alignment::Sagittal;
      a = slice_axes(near, n);
      const glm::dvec3 axis = near == Alignment::Axial ? glm::dvec3(0, 0, 1)
                              : near == Alignment::Coronal ? glm::dvec3(0, 1, 0) : glm::dvec3(1, 0, 0);
      const glm::dvec3 from = glm::dot(axis, n) >= 0 ? axis : -axis;
      const glm::dvec3 k = glm::cross(from, n);
      const double s = glm::length(k), c = glm::dot(from, n);
      if (s > 0) {  // Rodrigues about k / s by the angle between from and n
        const glm::dvec3 u = k / s;
        auto turn = [&](glm::dvec3 v) { return v * c + glm::cross(u, v) * s + u * glm::dot(u, v) * (1 - c); };
        a.right = turn(a.right);
        a.up = turn(a.up);
      }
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

double slice_aspect(const Closeup& c) { return c.size_px && c.size_px->x > 0 ? c.size_px->y / c.size_px->x : 1.0; }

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
