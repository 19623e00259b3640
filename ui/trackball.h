// Trackball rotation of a 3D closeup's camera (paper 3.3: each 3D closeup is
// rotated on its own by dragging inside it). Pure maths on the scene's
// quaternion convention (scene.h: (w, x, y, z), camera -> world).
#pragma once

#include <glm/glm.hpp>

namespace closeup::ui {

// Point in a circle of radius r about c (px, y down) lifted onto the
// trackball in camera coordinates (right +X, up +Y, towards the viewer +Z):
// a sphere in the middle, Holroyd's hyperbolic sheet beyond r / sqrt(2), so
// dragging past the border keeps turning smoothly. Unit length.
glm::dvec3 trackball_point(glm::dvec2 p_px, glm::dvec2 c_px, double r_px);

// The camera rotation after dragging from `from` to `to` (px) inside the
// closeup's circle: the content turns with the cursor, so the camera turns
// the other way. Renormalised every step, so any number of small steps stays
// a unit quaternion.
glm::dvec4 trackball_rotate(const glm::dvec4& q_wxyz, glm::dvec2 from_px, glm::dvec2 to_px, glm::dvec2 c_px,
                            double r_px);

// Hamilton product and normalisation on (w, x, y, z) stored in a dvec4 as
// x = w, y = x, z = y, w = z (the scene's order).
glm::dvec4 quat_multiply(const glm::dvec4& a, const glm::dvec4& b);
glm::dvec4 quat_normalize(const glm::dvec4& q);

}  // namespace closeup::ui
