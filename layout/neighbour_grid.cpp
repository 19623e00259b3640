#include "layout/neighbour_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace closeup::layout {

namespace {

// Cells per outline stay near one while the grid holds at most about this
// many cells per outline (more would cost memory and time to clear).
constexpr double kCellsPerOutline = 4.0;

}  // namespace

void NeighbourGrid::build(const std::vector<Outline>& o, double range, const std::vector<bool>& use) {
  const std::size_t n = o.size();
  half_range_ = 0.5 * std::max(range, 0.0);
  box_.assign(n, Box{1, 0, 0, 0});
  seen_.assign(n, 0);
  query_ = 0;
  // The cell: the median grown box, so that a typical outline covers one to
  // four cells; the grid: the bounds of all grown boxes.
  std::vector<double> sizes;
  glm::dvec2 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < n; ++i) {
    if (!use.empty() && !use[i]) continue;
    const glm::dvec2 h = half_extent(o[i]) + half_range_;
    sizes.push_back(2.0 * std::max(h.x, h.y));
    lo = glm::min(lo, o[i].center_px - h);
    hi = glm::max(hi, o[i].center_px + h);
  }
  nx_ = ny_ = 0;
  start_.assign(1, 0);
  index_.clear();
  if (sizes.empty() || !std::isfinite(lo.x + lo.y + hi.x + hi.y)) return;
  std::nth_element(sizes.begin(), sizes.begin() + sizes.size() / 2, sizes.end());
  const glm::dvec2 span = hi - lo;
  cell_ = std::max({sizes[sizes.size() / 2], 1e-6, std::sqrt(span.x * span.y / (kCellsPerOutline * double(sizes.size())))});
  origin_ = lo;
  nx_ = std::max(1, int(std::min(span.x / cell_ + 1.0, 1e6)));
  ny_ = std::max(1, int(std::min(span.y / cell_ + 1.0, 1e6)));
  // Counting sort of (cell, outline) entries, outlines ascending in each cell.
  std::vector<std::uint32_t> count(std::size_t(nx_) * std::size_t(ny_) + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (!use.empty() && !use[i]) continue;
    box_[i] = cells_of(o[i]);
    const Box& b = box_[i];
    for (int y = b.y0; y <= b.y1; ++y)
      for (int x = b.x0; x <= b.x1; ++x) ++count[std::size_t(y) * nx_ + x + 1];
  }
  for (std::size_t c = 1; c < count.size(); ++c) count[c] += count[c - 1];
  start_ = count;
  index_.resize(start_.back());
  for (std::size_t i = 0; i < n; ++i) {
    const Box& b = box_[i];
    if (b.x0 > b.x1) continue;
    for (int y = b.y0; y <= b.y1; ++y)
      for (int x = b.x0; x <= b.x1; ++x) index_[count[std::size_t(y) * nx_ + x]++] = std::uint32_t(i);
  }
}

NeighbourGrid::Box NeighbourGrid::cells_of(const Outline& o) const {
  const glm::dvec2 h = half_extent(o) + half_range_;
  auto cell = [&](double v, double origin, int cells) {
    const double c = std::floor((v - origin) / cell_);
    return int(std::clamp(c, 0.0, double(cells - 1)));
  };
  return Box{cell(o.center_px.x - h.x, origin_.x, nx_), cell(o.center_px.y - h.y, origin_.y, ny_),
             cell(o.center_px.x + h.x, origin_.x, nx_), cell(o.center_px.y + h.y, origin_.y, ny_)};
}

void NeighbourGrid::near(const Outline& q, std::vector<std::size_t>& out, std::size_t skip) const {
  out.clear();
  if (nx_ == 0) return;
  if (++query_ == 0) {  // the stamp wrapped: forget every earlier query
    std::fill(seen_.begin(), seen_.end(), 0);
    query_ = 1;
  }
  const Box b = cells_of(q);
  for (int y = b.y0; y <= b.y1; ++y)
    for (int x = b.x0; x <= b.x1; ++x) {
      const std::size_t c = std::size_t(y) * nx_ + x;
      for (std::uint32_t e = start_[c]; e < start_[c + 1]; ++e) {
        const std::uint32_t k = index_[e];
        if (k == skip || seen_[k] == query_) continue;
        seen_[k] = query_;
        out.push_back(k);
      }
    }
  std::sort(out.begin(), out.end());
}

std::vector<std::pair<std::size_t, std::size_t>> NeighbourGrid::pairs() const {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (std::size_t c = 0; c + 1 < start_.size(); ++c)
    for (std::uint32_t a = start_[c]; a < start_[c + 1]; ++a)
      for (std::uint32_t b = a + 1; b < start_[c + 1]; ++b) out.emplace_back(index_[a], index_[b]);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace closeup::layout
