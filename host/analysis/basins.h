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

#include "host/analysis/quantitation.h"

namespace closeup {

struct BasinOptions {
  double plateau = 0.2;               // merge when saddle >= (1 - plateau) x higher maximum
  double merge_mm = 0;                // > 0: merge adjacent basins with maxima closer than this
  double distance_floor = -std::numeric_limits<double>::infinity();  // both maxima at least this
};

struct Basins {
  std::vector<int> label;             // per voxel of the grid: basin, -1 outside the flooded set
  std::vector<size_t> max_voxel;      // per basin: its highest voxel
  int of(size_t voxel) const { return label[voxel]; }
};

// Floods `voxels` (linear indices of the grid; any order) and merges.
Basins find_basins(const SuvGrid& g, const std::vector<size_t>& voxels, const BasinOptions& opt = {});

}  // namespace closeup
