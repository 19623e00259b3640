#include "ui/trackball.h"

#include <algorithm>
#include <cmath>

namespace closeup::ui {

glm::dvec3 trackball_point(glm::dvec2 p_px, glm::dvec2 c_px, double r_px) {
  const double r = std::max(r_px, 1e-9);
  const glm::dvec2 v((p_px.x - c_px.x) / r, (c_px.y - p_px.y) / r);  // y up
  const double d2 = glm::dot(v, v);
  const double z = d2 <= 0.5 ? std::sqrt(1.0 - d2) : 0.5 / std::sqrt(d2);
  return glm::normalize(glm::dvec3(v, z));
}

glm::dvec4 quat_multiply(const glm::dvec4& a, const glm::dvec4& b) {
  // a = (w1, v1), b = (w2, v2): (w1 w2 - v1.v2, w1 v2 + w2 v1 + v1 x v2)
  const glm::dvec3 va(a.y, a.z, a.w), vb(b.y, b.z, b.w);
  const glm::dvec3 v = a.x * vb + b.x * va + glm::cross(va, vb);
  return {a.x * b.x - glm::dot(va, vb), v.x, v.y, v.z};
}

glm::dvec4 quat_normalize(const glm::dvec4& q) {
  const double n = std::sqrt(glm::dot(q, q));
  if (!(n > 0.0) || !std::isfinite(n)) return {1, 0, 0, 0};
  return q / n;
}

glm::dvec4 trackball_rotate(const glm::dvec4& q_wxyz, glm::dvec2 from_px, glm::dvec2 to_px, glm::dvec2 c_px,
                            double r_px) {
  const glm::dvec3 a = trackball_point(from_px, c_px, r_px), b = trackball_point(to_px, c_px, r_px);
  const glm::dvec3 axis = glm::cross(a, b);
  const double s = glm::length(axis);
  if (s < 1e-15) return quat_normalize(q_wxyz);
  const double angle = std::atan2(s, glm::dot(a, b));
  // The content turns by `angle` about `axis` (camera coordinates); the
  // camera turns by -angle about the same axis, applied in its own frame:
  // q' = q * conj(r).
  const glm::dvec3 u = axis / s;
  const double h = 0.5 * angle;
  const glm::dvec4 r_conj(std::cos(h), -u.x * std::sin(h), -u.y * std::sin(h), -u.z * std::sin(h));
  return quat_normalize(quat_multiply(q_wxyz, r_conj));
}

}  // namespace closeup::ui
