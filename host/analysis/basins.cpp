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

}  // namespace

Basins find_basins(const SuvGrid& g, const std::vector<size_t>& voxels, const BasinOptions& opt) {
  const Volume& v = g.volume();
  std::vector<std::pair<double, size_t>> order;
  order.reserve(voxels.size());
  for (size_t i : voxels) order.push_back({g.suv(i), i});
  // Highest first; ties in index order, so the result does not depend on the input's order.
  std::sort(order.begin(), order.end(),
            [](const auto& a, const auto& b) { return a.first > b.first || (a.first == b.first && a.second < b.second); });

  // Labels over the voxels' bounding box only, -1 until a voxel is flooded
  // (a voxel outside the set is never flooded).
  Basins out;
  out.grid = v.dims;
  glm::ivec3 box_lo(std::numeric_limits<int>::max()), box_hi(-1);
  for (size_t i : voxels) {
    const glm::ivec3 p = g.ijk(i);
    box_lo = glm::min(box_lo, p);
    box_hi = glm::max(box_hi, p);
  }
  if (voxels.empty()) box_lo = box_hi = glm::ivec3(0, 0, -1);
  out.lo = box_lo;
  out.size = glm::max(box_hi - box_lo + 1, glm::ivec3(0));
  std::vector<int>& label = out.label;
  label.assign(size_t(out.size.x) * size_t(out.size.y) * size_t(out.size.z), -1);
  auto box_index = [&](const glm::ivec3& p) {
    const glm::ivec3 q = p - box_lo;
    return (size_t(q.z) * size_t(out.size.y) + size_t(q.y)) * size_t(out.size.x) + size_t(q.x);
  };
  // A voxel's mean with its 26 neighbours (inside the grid): what the merge
  // compares, so that one noisy voxel neither makes nor breaks a valley.
  auto local_mean = [&g](size_t at) { return g.local_mean(at); };
  std::vector<size_t> maxima;
  std::vector<double> height;  // per basin: its highest local mean
  // (low id, high id) -> the highest touching voxel's value and local mean,
  // the ids packed in one key (hashed: the voxel loop asks once per touching
  // neighbour, and a tree walk there was most of the function's time).
  std::unordered_map<uint64_t, std::pair<double, double>> saddle;
  auto pack = [](int lo, int hi) { return uint64_t(uint32_t(lo)) << 32 | uint32_t(hi); };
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
      best = int(maxima.size());
      maxima.push_back(at);
      height.push_back(-std::numeric_limits<double>::infinity());
    }
    label[box_index(p)] = best;
    const double m = local_mean(at);
    height[best] = std::max(height[best], m);
    for (int t = 0; t < n_touching; ++t)
      if (touching[t] != best) {
        const uint64_t key = pack(std::min(best, touching[t]), std::max(best, touching[t]));
        saddle.try_emplace(key, val, m);  // the first is the highest: voxels come highest first
      }
  }

  // Merge, highest saddle first; a merged basin keeps the higher maximum.
  // In the order of their ids first (the sort below is not stable: equal
  // saddles stay in id order, whatever the hash table's order).
  std::vector<std::pair<std::pair<double, double>, std::pair<int, int>>> pairs;
  pairs.reserve(saddle.size());
  for (const auto& [k, s] : saddle) pairs.push_back({s, {int(k >> 32), int(uint32_t(k))}});
  std::sort(pairs.begin(), pairs.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
  std::sort(pairs.begin(), pairs.end(), [](const auto& a, const auto& b) { return a.first.first > b.first.first; });
  std::vector<int> parent(maxima.size());
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<size_t> top = maxima;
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
  std::vector<int> id(maxima.size(), -1);
  for (size_t m = 0; m < maxima.size(); ++m) {
    const int r = find_root(parent, int(m));
    if (id[r] < 0) {
      id[r] = int(out.max_voxel.size());
      out.max_voxel.push_back(top[r]);
    }
  }
  for (int& l : label)
    if (l >= 0) l = id[find_root(parent, l)];
  return out;
}

}  // namespace closeup
