#include "host/scene/display.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "host/scene/closeup_geometry.h"
#include "host/scene/window_preset.h"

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

std::optional<glm::dvec2> quantile_window(const Volume& v, const std::vector<uint16_t>& stored) {
  if (stored.empty()) return std::nullopt;
  std::vector<size_t> hist(65536, 0);
  for (uint16_t s : stored) ++hist[s];
  auto quantile = [&](double fraction) {
    const double target = fraction * double(stored.size());
    double seen = 0;
    for (size_t s = 0; s < hist.size(); ++s) {
      seen += double(hist[s]);
      if (seen >= target && hist[s] > 0) return v.physical(double(s));
    }
    return v.physical(65535.0);
  };
  const glm::dvec2 w(quantile(kAutoLowFraction), quantile(kAutoHighFraction));
  if (!(w.y > w.x)) return std::nullopt;
  return w;
}

int nearest_index_axis(const Volume& v, const glm::dvec3& forward) {
  const glm::dmat4 m = v.voxel_to_world();
  int axis = 0;
  double best = -1;
  for (int a = 0; a < 3; ++a) {
    const glm::dvec3 col(m[a]);
    const double c = std::abs(glm::dot(col / glm::length(col), forward));
    if (c > best) {
      best = c;
      axis = a;
    }
  }
  return axis;
}

std::vector<uint16_t> axis_mip(const Volume& v, const glm::dvec3& forward) {
  const int axis = nearest_index_axis(v, forward);
  const glm::ivec3 d = v.dims;
  const int u = axis == 0 ? 1 : 0, w = axis == 2 ? 1 : 2;  // the two other axes
  std::vector<uint16_t> out(size_t(d[u]) * d[w], 0);
  for (int k = 0; k < d.z; ++k)
    for (int j = 0; j < d.y; ++j)
      for (int i = 0; i < d.x; ++i) {
        const glm::ivec3 p(i, j, k);
        uint16_t& o = out[size_t(p[w]) * d[u] + p[u]];
        o = std::max(o, v.stored[v.index(i, j, k)]);
      }
  return out;
}

std::vector<uint16_t> region_values(const Volume& v, const Closeup& c, double aspect) {
  const glm::dmat4 w2i = v.world_to_voxel();
  const glm::dmat4 i2w = v.voxel_to_world();
  const CloseupAxes ax = closeup_axes(c);
  const bool is3d = c.kind == CloseupKind::Volume3D;
  const double half_w = 0.5 * c.size_mm, half_h = is3d ? half_w : half_w * aspect;
  // A slab at least one voxel thick along any axis, so that it always holds
  // a layer of voxel centres.
  const glm::dvec3 sp = v.spacing();
  const double half_t = is3d ? half_w : std::max(0.5 * c.thickness_mm, 0.5 * std::max(sp.x, std::max(sp.y, sp.z)));
  // Index-space bounding box of the domain's box (half sizes along the
  // closeup's right, up and forward; a sphere's cube), through its corners.
  glm::dvec3 blo(1e300), bhi(-1e300);
  for (int corner = 0; corner < 8; ++corner) {
    const glm::dvec3 w = c.center_mm + ax.right * (corner & 1 ? half_w : -half_w) +
                         ax.up * (corner & 2 ? half_h : -half_h) + ax.forward * (corner & 4 ? half_t : -half_t);
    const glm::dvec3 idx(w2i * glm::dvec4(w, 1.0));
    blo = glm::min(blo, idx);
    bhi = glm::max(bhi, idx);
  }
  const glm::ivec3 lo = glm::max(glm::ivec3(glm::floor(blo)), glm::ivec3(0));
  const glm::ivec3 hi = glm::min(glm::ivec3(glm::ceil(bhi)), v.dims - 1);
  std::vector<uint16_t> out;
  for (int k = lo.z; k <= hi.z; ++k)
    for (int j = lo.y; j <= hi.y; ++j)
      for (int i = lo.x; i <= hi.x; ++i) {
        const glm::dvec3 d = glm::dvec3(i2w * glm::dvec4(i, j, k, 1.0)) - c.center_mm;
        const bool inside = is3d ? glm::dot(d, d) <= half_w * half_w
                                 : std::abs(glm::dot(d, ax.right)) <= half_w && std::abs(glm::dot(d, ax.up)) <= half_h &&
                                       std::abs(glm::dot(d, ax.forward)) <= half_t;
        if (inside) out.push_back(v.stored[v.index(i, j, k)]);
      }
  return out;
}

}  // namespace closeup
