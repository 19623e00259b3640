// Double-precision CPU reference of the overview pass, written from
// docs/design.md's conventions independently of host/scene/camera.cpp and the kernel:
// its own view table, rotation, pixel rays, box clipping and lattice.
#pragma once

#include <vector>

#include <glm/glm.hpp>

#include "host/scene/scene.h"
#include "host/core/volume.h"

namespace closeup::reference {

struct RefPixel {
  double value;            // NaN on a miss
  glm::dvec3 position;     // NaN on a miss
  double depth;            // NaN on a miss
  long k;                  // lattice index of the max sample (-1 on a miss)
};

struct RefCamera {
  glm::dvec3 center, right, up, forward;
  double pixel_mm, eye_distance_mm;
  int width, height;
  bool perspective;
  void ray(int px, int py, glm::dvec3& o, glm::dvec3& d) const;
};

RefCamera reference_camera(const OverviewSettings& s, const Volume& ref, int width, int height);

// MIP of `vol` seen by `cam`, samples at t = k * step * min_spacing.
std::vector<RefPixel> reference_overview(const Volume& vol, const RefCamera& cam, double step);

// One pixel only (for spot checks on big images).
RefPixel reference_pixel(const Volume& vol, const RefCamera& cam, double step, int px, int py);

}  // namespace closeup::reference
