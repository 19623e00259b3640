// The overview camera of docs/design.md: named views, azimuth about world +z,
// elevation about the rotated right axis, centre and field of view from the
// reference volume's world box, square pixels.
#pragma once

#include <glm/glm.hpp>

#include "host/scene/scene.h"
#include "host/core/volume.h"

namespace closeup {

struct OverviewCamera {
  glm::dvec3 center{0.0};      // world point at the image centre (mm)
  glm::dvec3 right{1, 0, 0}, up{0, 0, 1}, forward{0, -1, 0};
  int width = 0, height = 0;   // px
  double pixel_mm = 1.0;       // s = fov_mm / width
  double fov_mm = 0.0;
  bool perspective = false;
  // Perspective: the eye sits at center - forward * eye_distance_mm; the
  // image plane through `center` still covers fov_mm (a 30 degree
  // horizontal opening).
  double eye_distance_mm = 0.0;

  // Ray through pixel (px, py) (py down): origin and unit direction. For the
  // orthographic camera the origin lies on the image plane.
  void pixel_ray(double px, double py, glm::dvec3& origin, glm::dvec3& dir) const;
  // Projection of a world point to pixel coordinates (continuous; pixel
  // centres at +0.5) and its depth along forward from the image plane.
  glm::dvec2 project(const glm::dvec3& world) const;
  double depth(const glm::dvec3& world) const { return glm::dot(world - center, forward); }
};

// forward and up of a named view (docs/design.md table).
void named_view_axes(View v, glm::dvec3& forward, glm::dvec3& up);
// The overview's unit axes after azimuth and elevation (docs/design.md).
void overview_axes(const OverviewSettings& s, glm::dvec3& forward, glm::dvec3& up, glm::dvec3& right);

// Throws Error for an image size of zero.
OverviewCamera make_overview_camera(const OverviewSettings& s, const Volume& reference, int width, int height);

constexpr double kPerspectiveHalfAngleDeg = 15.0;

}  // namespace closeup
