#include "host/scene/display.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace closeup {

double value_percentile(const Volume& v, double fraction) {
  std::vector<size_t> hist(65536, 0);
  for (uint16_t s : v.stored) ++hist[s];
  const double target = std::clamp(fraction, 0.0, 1.0) * double(v.stored.size());
  double seen = 0;
  for (size_t s = 0; s < hist.size(); ++s) {
    seen += double(hist[s]);
    if (seen >= target && hist[s] > 0) return v.physical(double(s));
  }
  return v.max_value();
}

glm::dvec2 data_window(const Volume& v) {
  glm::dvec2 w;
  switch (v.modality) {
    case Modality::PT:
      if (v.suv_factor > 0) {
        w = {0.0, 7.0 / v.suv_factor};
      } else {
        w = {0.0, value_percentile(v, 0.999)};
      }
      break;
    case Modality::CT: w = {-160.0, 240.0}; break;
    default: w = {value_percentile(v, 0.01), value_percentile(v, 0.995)}; break;
  }
  if (!(w.y > w.x)) w = {v.min_value(), v.max_value() > v.min_value() ? v.max_value() : v.min_value() + 1.0};
  return w;
}

double max_in_sphere(const Volume& v, const glm::dvec3& c, double r) {
  const glm::dmat4 w2i = v.world_to_voxel();
  const glm::dmat4 i2w = v.voxel_to_world();
  const glm::dvec3 ci(w2i * glm::dvec4(c, 1.0));
  const glm::dvec3 sp = v.spacing();
  const glm::ivec3 lo = glm::max(glm::ivec3(glm::floor(ci - r / glm::min(sp.x, glm::min(sp.y, sp.z)))), glm::ivec3(0));
  const glm::ivec3 hi = glm::min(glm::ivec3(glm::ceil(ci + r / glm::min(sp.x, glm::min(sp.y, sp.z)))), v.dims - 1);
  double best = std::numeric_limits<double>::quiet_NaN();
  for (int k = lo.z; k <= hi.z; ++k)
    for (int j = lo.y; j <= hi.y; ++j)
      for (int i = lo.x; i <= hi.x; ++i) {
        const glm::dvec3 w(i2w * glm::dvec4(i, j, k, 1.0));
        if (glm::length(w - c) > r) continue;
        const double val = v.value(i, j, k);
        if (!(val <= best)) best = val;
      }
  return best;
}

}  // namespace closeup
