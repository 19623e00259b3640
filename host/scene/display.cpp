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

}  // namespace closeup
