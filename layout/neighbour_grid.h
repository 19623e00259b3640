// Which closeups can be near which: a uniform grid over the closeups'
// bounding boxes, so that the layout's pairwise work (the distribution
// force, jams, the separation pass, start positions) looks at each closeup's
// neighbours instead of at every other closeup: O(n) per pass for closeups
// of similar size, not O(n^2).
//
// Exact, not approximate: two outlines whose border-to-border gap is below
// `range` always have boxes, grown by range / 2, that share a cell, so every
// such pair is found (with others that merely share a cell: callers still
// test the gap). Neighbours come back in
// ascending index order, so sums over them run in the same order as a loop
// over all closeups and give bit-identical results.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "layout/geometry.h"

namespace closeup::layout {

class NeighbourGrid {
 public:
  // Indexes o[i] for every i with use[i] (all when `use` is empty), each by
  // its bounding box grown by range / 2 on every side. range >= 0, px.
  void build(const std::vector<Outline>& o, double range, const std::vector<bool>& use = {});

  // The indexed outlines in the cells that q's box (grown by the same
  // range / 2) covers, ascending; `skip` is left out (e.g. q's own index).
  void near(const Outline& q, std::vector<std::size_t>& out, std::size_t skip = SIZE_MAX) const;
  // Every pair i < j of indexed outlines that share a cell, sorted.
  std::vector<std::pair<std::size_t, std::size_t>> pairs() const;

 private:
  struct Box {
    int x0, y0, x1, y1;  // cells covered, inclusive
  };
  Box cells_of(const Outline& o) const;

  double cell_ = 1.0, half_range_ = 0.0;
  glm::dvec2 origin_{0.0};
  int nx_ = 0, ny_ = 0;
  std::vector<std::uint32_t> start_;  // CSR: entries of cell c are index_[start_[c] .. start_[c + 1])
  std::vector<std::uint32_t> index_;
  std::vector<Box> box_;              // per outline; x0 > x1 when not indexed
  mutable std::vector<std::uint32_t> seen_;  // per outline: last query that found it
  mutable std::uint32_t query_ = 0;
};

}  // namespace closeup::layout
