// Uptake basins: the watershed of a PET's SUV by flooding from its maxima
// (Beucher and Meyer), the step that keeps a lesion apart from a hotter
// neighbour whose glow it sits on (the phantom's spot beside the bladder):
// voxels are visited from the highest down, and each joins the basin of its
// highest already-visited neighbour (26 neighbours); a voxel with none starts
// a basin (a local maximum or plateau). Where a voxel touches two basins, the
// highest such voxel is their saddle.
//
// Noise splits one hot structure into many basins, so adjacent basins merge
// (highest saddle first) when there is no real valley between them: when
// their saddle is at least (1 - plateau) x the higher maximum, in the
// values themselves (a plateau) or as means over a voxel and its 26
// neighbours (noise: one noisy voxel neither makes nor breaks a valley);
// and, as an
// option, when both maxima reach `distance_floor` and lie closer than
// `merge_mm`. A small lesion on the slope of the bladder's glow keeps its
// basin: its saddle with the bladder is far below the bladder's maximum.
#pragma once

#include <cstddef>
#include <limits>
#include <vector>

#include <glm/glm.hpp>

#include "host/analysis/quantitation.h"

namespace closeup {

struct BasinOptions {
  double plateau = 0.2;               // merge when saddle >= (1 - plateau) x higher maximum
  double merge_mm = 0;                // > 0: merge adjacent basins with maxima closer than this
  double distance_floor = -std::numeric_limits<double>::infinity();  // both maxima at least this
};

// The basins over the flooded voxels' bounding box in the grid (a closeup's
// domain is a small part of the volume: nothing is allocated per voxel of
// the whole grid).
struct Basins {
  glm::ivec3 grid{0};                 // the grid's dimensions
  glm::ivec3 lo{0}, size{0};          // the bounding box: first voxel and extent
  std::vector<int> label;             // per voxel of the box (x fastest): basin, -1 outside the flooded set
  std::vector<size_t> max_voxel;      // per basin: its highest voxel
  // The basin of a voxel of the grid (linear index), -1 outside the flooded set.
  int of(size_t voxel) const {
    const glm::ivec3 p(int(voxel % size_t(grid.x)), int((voxel / size_t(grid.x)) % size_t(grid.y)),
                       int(voxel / (size_t(grid.x) * size_t(grid.y))));
    return at(p);
  }
  // The same by grid coordinates.
  int at(const glm::ivec3& p) const {
    const glm::ivec3 q = p - lo;
    if (q.x < 0 || q.y < 0 || q.z < 0 || q.x >= size.x || q.y >= size.y || q.z >= size.z) return -1;
    return label[(size_t(q.z) * size_t(size.y) + size_t(q.y)) * size_t(size.x) + size_t(q.x)];
  }
};

// Floods `voxels` (linear indices of the grid; any order) and merges.
Basins find_basins(const SuvGrid& g, const std::vector<size_t>& voxels, const BasinOptions& opt = {});

}  // namespace closeup
