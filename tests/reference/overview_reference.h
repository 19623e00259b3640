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

// The chord [t0, t1] (narrowed from what is passed in) of the index-space
// ray oi + t di through the box [-0.5, n - 0.5]^3; false when it misses.
bool index_chord(const Volume& vol, glm::dvec3 oi, glm::dvec3 di, double& t0, double& t1);

// The maximum of the trilinear interpolant of `vol` (its stored values,
// physical units) along the index-space ray oi + t di over [t0, t1], and the
// t where it lies (t_max may be null). By the pieces of the ray between its
// crossings of the voxel-centre planes: on each piece the interpolant is a
// polynomial of degree <= 3 in t, fitted here through four of its values and
// maximised in closed form. No step, so it is exact on sharp volumes too,
// where dense samples converge only linearly at the creases on cell faces.
double interpolant_max(const Volume& vol, glm::dvec3 oi, glm::dvec3 di, double t0, double t1, double* t_max);

// The MIP of pixel (px, py) as the maximum of the interpolant along its ray
// inside the box (interpolant_max); `k` is -1. A ray through the box with no
// lattice sample at `step` is a miss, as the passes count it.
RefPixel reference_pixel_exact(const Volume& vol, const RefCamera& cam, double step, int px, int py);

}  // namespace closeup::reference
