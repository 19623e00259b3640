#include "layout/fan_order.h"

#include "layout/fan.h"

namespace closeup::layout::detail {

int crossing_pairs(const std::vector<Outline>& o, const std::vector<glm::dvec2>& anchors) {
  std::vector<Fan> fans(o.size());
  for (std::size_t i = 0; i < o.size(); ++i) fans[i] = fan_for(o[i], anchors[i]);
  int count = 0;
  for (std::size_t i = 0; i < fans.size(); ++i)
    for (std::size_t j = i + 1; j < fans.size(); ++j) count += fans_cross(fans[i], fans[j]) ? 1 : 0;
  return count;
}

int uncross_fans(std::vector<Outline>& o, const std::vector<glm::dvec2>& anchors,
                 const std::vector<bool>& swappable, int max_swaps) {
  const std::size_t n = o.size();
  std::vector<Fan> fans(n);
  for (std::size_t i = 0; i < n; ++i) fans[i] = fan_for(o[i], anchors[i]);
  // Crossings of fan i (given as fan f) with every fan but i and skip.
  auto crossings_of = [&](std::size_t i, const Fan& f, std::size_t skip) {
    int c = 0;
    for (std::size_t k = 0; k < n; ++k)
      if (k != i && k != skip) c += fans_cross(f, fans[k]) ? 1 : 0;
    return c;
  };
  int swaps = 0;
  for (bool improved = true; improved && swaps < max_swaps;) {
    improved = false;
    for (std::size_t i = 0; i < n && swaps < max_swaps; ++i) {
      if (!swappable[i]) continue;
      for (std::size_t j = i + 1; j < n && swaps < max_swaps; ++j) {
        if (!swappable[j] || !fans_cross(fans[i], fans[j])) continue;
        Outline oi = o[i], oj = o[j];
        std::swap(oi.center_px, oj.center_px);
        const Fan fi = fan_for(oi, anchors[i]), fj = fan_for(oj, anchors[j]);
        // The pair's own crossing (1 before) plus its crossings with the rest.
        const int before = 1 + crossings_of(i, fans[i], j) + crossings_of(j, fans[j], i);
        const int after = (fans_cross(fi, fj) ? 1 : 0) + crossings_of(i, fi, j) + crossings_of(j, fj, i);
        if (after >= before) continue;
        o[i].center_px = oi.center_px;
        o[j].center_px = oj.center_px;
        fans[i] = fi;
        fans[j] = fj;
        ++swaps;
        improved = true;
      }
    }
  }
  return swaps;
}

}  // namespace closeup::layout::detail
