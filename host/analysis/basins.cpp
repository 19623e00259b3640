#include "host/analysis/basins.h"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <numeric>
#include <unordered_map>

namespace closeup {

namespace {

int find_root(std::vector<int>& parent, int a) {
  while (parent[a] != a) a = parent[a] = parent[parent[a]];
  return a;
}

// What flooding the voxels from the highest down leaves: one basin per local
// maximum, each basin's highest local mean, and per touching pair of basins
// (low id, high id, packed in one key) the highest touching voxel's value and
// local mean. Hashed: the voxel loop asks once per touching neighbour, and a
// tree walk there was most of the search's time.
struct Flood {
  std::vector<size_t> maxima;
  std::vector<double> height;
  std::unordered_map<uint64_t, std::pair<double, double>> saddle;
};

uint64_t pack_pair(int lo, int hi) { return uint64_t(uint32_t(lo)) << 32 | uint32_t(hi); }

// Labels the voxels' bounding box (out.lo, out.size, out.label), -1 where no
// voxel of the set is, flooding in `order` (highest first). The merge compares
// a voxel's mean with its 26 neighbours, so that one noisy voxel neither makes
// nor breaks a valley.
Flood flood(const SuvGrid& g, const std::vector<std::pair<double, size_t>>& order, Basins& out) {
  const Volume& v = g.volume();
  glm::ivec3 box_lo(std::numeric_limits<int>::max()), box_hi(-1);
  for (const auto& o : order) {
    const glm::ivec3 p = g.ijk(o.second);
    box_lo = glm::min(box_lo, p);
    box_hi = glm::max(box_hi, p);
  }
  if (order.empty()) box_lo = box_hi = glm::ivec3(0, 0, -1);
  out.grid = v.dims;
  out.lo = box_lo;
  out.size = glm::max(box_hi - box_lo + 1, glm::ivec3(0));
  std::vector<int>& label = out.label;
  label.assign(size_t(out.size.x) * size_t(out.size.y) * size_t(out.size.z), -1);
  auto box_index = [&](const glm::ivec3& p) {
    const glm::ivec3 q = p - box_lo;
    return (size_t(q.z) * size_t(out.size.y) + size_t(q.y)) * size_t(out.size.x) + size_t(q.x);
  };
  Flood f;
  for (const auto& [val, at] : order) {
    const glm::ivec3 p = g.ijk(at);
    int best = -1;
    double best_val = 0;
    int touching[26];
    int n_touching = 0;
    for (int dk = -1; dk <= 1; ++dk)
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          const glm::ivec3 q = p + glm::ivec3(di, dj, dk);
          if ((di | dj | dk) == 0 || q.x < box_lo.x || q.y < box_lo.y || q.z < box_lo.z || q.x > box_hi.x ||
              q.y > box_hi.y || q.z > box_hi.z)
            continue;
          const int ln = label[box_index(q)];
          if (ln < 0) continue;
          const size_t n = v.index(q.x, q.y, q.z);
          touching[n_touching++] = ln;
          if (best < 0 || g.suv(n) > best_val) {
            best = ln;
            best_val = g.suv(n);
          }
        }
    if (best < 0) {
      best = int(f.maxima.size());
      f.maxima.push_back(at);
      f.height.push_back(-std::numeric_limits<double>::infinity());
    }
    label[box_index(p)] = best;
    const double m = g.local_mean(at);
    f.height[best] = std::max(f.height[best], m);
    for (int t = 0; t < n_touching; ++t)
      if (touching[t] != best)  // the first is the highest: voxels come highest first
        f.saddle.try_emplace(pack_pair(std::min(best, touching[t]), std::max(best, touching[t])), val, m);
  }
  return f;
}

}  // namespace

Basins find_basins(const SuvGrid& g, const std::vector<size_t>& voxels, const BasinOptions& opt) {
  std::vector<std::pair<double, size_t>> order;
  order.reserve(voxels.size());
  for (size_t i : voxels) order.push_back({g.suv(i), i});
  // Highest first; ties in index order, so the result does not depend on the input's order.
  std::sort(order.begin(), order.end(),
            [](const auto& a, const auto& b) { return a.first > b.first || (a.first == b.first && a.second < b.second); });
  Basins out;
  Flood f = flood(g, order, out);

  // Merge, highest saddle first; a merged basin keeps the higher maximum.
  // Equal saddles in the order of their basin ids (whatever the hash
  // table's order).
  std::vector<std::pair<std::pair<double, double>, std::pair<int, int>>> pairs;
  pairs.reserve(f.saddle.size());
  for (const auto& [k, s] : f.saddle) pairs.push_back({s, {int(k >> 32), int(uint32_t(k))}});
  std::sort(pairs.begin(), pairs.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
  std::stable_sort(pairs.begin(), pairs.end(),
                   [](const auto& a, const auto& b) { return a.first.first > b.first.first; });
  std::vector<int> parent(f.maxima.size());
  std::iota(parent.begin(), parent.end(), 0);
  const std::vector<size_t>& top = f.maxima;
  std::vector<double>& height = f.height;
  for (const auto& [s, k] : pairs) {
    const int a = find_root(parent, k.first), b = find_root(parent, k.second);
    if (a == b) continue;
    const double ma = g.suv(top[a]), mb = g.suv(top[b]);
    // No valley: in the values themselves (a plateau, whose saddles may lie
    // at its rim where the means drop) or in the means (noise).
    const double keep = 1.0 - opt.plateau;
    bool merge = s.first >= keep * std::max(ma, mb) || s.second >= keep * std::max(height[a], height[b]);
    if (!merge && opt.merge_mm > 0 && std::min(ma, mb) >= opt.distance_floor)
      merge = glm::length(g.world(top[a]) - g.world(top[b])) < opt.merge_mm;
    if (!merge) continue;
    const int hi = ma >= mb ? a : b, lo = hi == a ? b : a;
    parent[lo] = hi;
    height[hi] = std::max(height[a], height[b]);
  }
  // Compact the roots into basin ids 0..n-1.
  std::vector<int> id(f.maxima.size(), -1);
  for (size_t m = 0; m < f.maxima.size(); ++m) {
    const int r = find_root(parent, int(m));
    if (id[r] < 0) {
      id[r] = int(out.max_voxel.size());
      out.max_voxel.push_back(top[r]);
    }
  }
  for (int& l : out.label)
    if (l >= 0) l = id[find_root(parent, l)];
  return out;
}

}  // namespace closeup
