// Analytic test volumes: small volumes whose answers are known in closed
// form or by construction, for the tests and the benchmarks (STYLE.md: one
// set of phantoms feeds tests, benchmarks and the demo; the full patient is
// host/phantom/phantom.h). Every builder is deterministic bit for bit.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include <glm/glm.hpp>

#include "host/core/volume.h"

namespace closeup {

// A uniform ball of value `v` and radius `r` voxels in an n^3 grid of
// spacing `sp` mm, axis-aligned, its grid centred on the world origin;
// background 0, modality PT. `shift` (voxels) moves the ball off the grid
// centre. A voxel belongs to the ball when its centre is within r.
Volume ball_volume(int n, double sp, double r, float v, glm::dvec3 shift = glm::dvec3(0.0));

// An affine with spacing `spacing` (mm per voxel along i, j, k), axes turned
// off the world axes by `angle_deg` about z with a tilt (none of them
// axis-parallel), and index (0, 0, 0) at `origin`.
glm::dmat4 oblique_affine(glm::dvec3 spacing, double angle_deg, glm::dvec3 origin);

// An affine with spacing `spacing`, axes turned by `yaw_deg` about z after
// `pitch_deg` about x, whose grid of `n` voxels is centred on `center`.
glm::dmat4 centred_affine(glm::dvec3 spacing, double yaw_deg, double pitch_deg, glm::dvec3 center, glm::ivec3 n);

// Smooth, non-symmetric content: six Gaussian blobs (sigma 1.5..4.5 voxels,
// peaks 50..1000) placed from `seed`, on any grid, so rays cross voxels at
// every angle. Modality PT.
Volume blob_volume(glm::ivec3 n, const glm::dmat4& affine, std::uint64_t seed);

// `f` (of the world position in mm) at every voxel centre of the grid,
// converted to the source type T (int16_t for a CT-like volume, float...).
template <class T>
Volume sample_world(const char* name, Modality m, glm::ivec3 n, const glm::dmat4& affine,
                    const std::function<double(glm::dvec3)>& f) {
  std::vector<T> data(size_t(n.x) * n.y * n.z);
  for (int k = 0; k < n.z; ++k)
    for (int j = 0; j < n.y; ++j)
      for (int i = 0; i < n.x; ++i)
        data[(size_t(k) * n.y + j) * n.x + i] = T(f(glm::dvec3(affine * glm::dvec4(i, j, k, 1))));
  return make_volume<T>(name, m, n, affine, data.data());
}

// An analytic "patient" in world mm for fused closeups: a body ellipsoid of
// soft tissue (40 HU, radii 25 x 20 x 22) in air with a bone shell of radius
// 9 +- 2 about (5, 0, 0) and a faint texture (CT, HU), and a PET lesion (a
// Gaussian of sigma 4 about (-6, 3, 2) over a textured background of 1000).
double analytic_ct_at(glm::dvec3 world_mm);
double analytic_pet_at(glm::dvec3 world_mm);

}  // namespace closeup
