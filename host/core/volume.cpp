#include "host/core/volume.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <type_traits>

#include "host/core/error.h"

namespace closeup {

const char* modality_name(Modality m) {
  switch (m) {
    case Modality::CT: return "CT";
    case Modality::PT: return "PT";
    case Modality::MR: return "MR";
    case Modality::Other: return "other";
  }
  return "other";
}

Modality parse_modality(const std::string& s) {
  if (s == "CT") return Modality::CT;
  if (s == "PT" || s == "PET") return Modality::PT;
  if (s == "MR" || s == "MRI") return Modality::MR;
  if (s == "other") return Modality::Other;
  throw Error("unknown modality '" + s + "' (expected CT, PT, MR or other)");
}

double Volume::min_value() const {
  if (stored.empty()) return std::numeric_limits<double>::quiet_NaN();
  return physical(*std::min_element(stored.begin(), stored.end()));
}

double Volume::max_value() const {
  if (stored.empty()) return std::numeric_limits<double>::quiet_NaN();
  return physical(*std::max_element(stored.begin(), stored.end()));
}

glm::dmat4 Volume::world_to_voxel() const {
  const glm::dmat4 m = voxel_to_world();
  const double det = glm::determinant(glm::dmat3(m));
  if (!std::isfinite(det) || std::fabs(det) < 1e-12)
    throw Error("volume '" + name + "': index_to_world affine is singular");
  return glm::inverse(m);
}

glm::dvec3 Volume::spacing() const {
  const glm::dmat4 m = voxel_to_world();
  return {glm::length(glm::dvec3(m[0])), glm::length(glm::dvec3(m[1])), glm::length(glm::dvec3(m[2]))};
}

double Volume::min_spacing() const {
  const glm::dvec3 s = spacing();
  return std::min({s.x, s.y, s.z});
}

Box3 Volume::world_bounds() const {
  const glm::dmat4 m = voxel_to_world();
  Box3 b;
  b.lo = glm::dvec3(std::numeric_limits<double>::infinity());
  b.hi = -b.lo;
  for (int c = 0; c < 8; ++c) {
    const glm::dvec4 p((c & 1) ? dims.x - 0.5 : -0.5, (c & 2) ? dims.y - 0.5 : -0.5,
                       (c & 4) ? dims.z - 0.5 : -0.5, 1.0);
    const glm::dvec3 w(m * p);
    b.lo = glm::min(b.lo, w);
    b.hi = glm::max(b.hi, w);
  }
  return b;
}

double Volume::sample_index(glm::dvec3 p) const {
  const glm::dvec3 hi(dims.x - 1, dims.y - 1, dims.z - 1);
  p = glm::clamp(p, glm::dvec3(0.0), hi);
  const glm::dvec3 f = glm::floor(p);
  const glm::ivec3 i0(f);
  const glm::ivec3 i1 = glm::min(i0 + 1, glm::ivec3(hi));
  const glm::dvec3 w = p - f;
  auto at = [&](int i, int j, int k) { return double(stored[index(i, j, k)]); };
  const double c00 = at(i0.x, i0.y, i0.z) * (1 - w.x) + at(i1.x, i0.y, i0.z) * w.x;
  const double c10 = at(i0.x, i1.y, i0.z) * (1 - w.x) + at(i1.x, i1.y, i0.z) * w.x;
  const double c01 = at(i0.x, i0.y, i1.z) * (1 - w.x) + at(i1.x, i0.y, i1.z) * w.x;
  const double c11 = at(i0.x, i1.y, i1.z) * (1 - w.x) + at(i1.x, i1.y, i1.z) * w.x;
  const double c0 = c00 * (1 - w.y) + c10 * w.y;
  const double c1 = c01 * (1 - w.y) + c11 * w.y;
  return physical(c0 * (1 - w.z) + c1 * w.z);
}

void validate_geometry(const std::string& what, glm::ivec3 dims, const glm::dmat4& a) {
  if (dims.x < 1 || dims.y < 1 || dims.z < 1) {
    std::ostringstream s;
    s << what << ": dimensions " << dims.x << "x" << dims.y << "x" << dims.z << " must all be >= 1";
    throw Error(s.str());
  }
  // 2^31 voxels (4 GiB at 16 bits) is far beyond any clinical volume and keeps
  // every device index in 32 bits.
  const double count = double(dims.x) * dims.y * dims.z;
  if (count > double(std::numeric_limits<int32_t>::max())) {
    std::ostringstream s;
    s << what << ": dimensions " << dims.x << "x" << dims.y << "x" << dims.z
      << " hold more than 2^31 voxels";
    throw Error(s.str());
  }
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(a[c][r])) throw Error(what + ": index_to_world affine is not finite");
  const double det = glm::determinant(glm::dmat3(a));
  const glm::dvec3 sp(glm::length(glm::dvec3(a[0])), glm::length(glm::dvec3(a[1])),
                      glm::length(glm::dvec3(a[2])));
  if (!(sp.x > 0 && sp.y > 0 && sp.z > 0) || std::fabs(det) < 1e-9 * sp.x * sp.y * sp.z)
    throw Error(what + ": index_to_world affine is singular");
}

void build_bricks(Volume& v) {
  BrickGrid& g = v.bricks;
  g.dims = (v.dims + (kBrickSize - 1)) / kBrickSize;
  const size_t n = size_t(g.dims.x) * g.dims.y * g.dims.z;
  g.min.assign(n, 0xffff);
  g.max.assign(n, 0);
  // Each voxel belongs to its own brick and, through the apron, to the brick
  // below it on every axis where it sits on a brick's first layer.
  for (int k = 0; k < v.dims.z; ++k) {
    const int bk0 = k / kBrickSize, bk1 = (k % kBrickSize == 0 && k > 0) ? bk0 - 1 : bk0;
    for (int j = 0; j < v.dims.y; ++j) {
      const int bj0 = j / kBrickSize, bj1 = (j % kBrickSize == 0 && j > 0) ? bj0 - 1 : bj0;
      const uint16_t* row = &v.stored[v.index(0, j, k)];
      for (int bi = 0; bi < g.dims.x; ++bi) {
        const int i_lo = bi * kBrickSize, i_hi = std::min(v.dims.x - 1, i_lo + kBrickSize);
        uint16_t lo = 0xffff, hi = 0;
        for (int i = i_lo; i <= i_hi; ++i) {
          lo = std::min(lo, row[i]);
          hi = std::max(hi, row[i]);
        }
        for (int bk = bk1; bk <= bk0; ++bk)
          for (int bj = bj1; bj <= bj0; ++bj) {
            const size_t b = (size_t(bk) * g.dims.y + bj) * g.dims.x + bi;
            g.min[b] = std::min(g.min[b], lo);
            g.max[b] = std::max(g.max[b], hi);
          }
      }
    }
  }
}

template <class T>
Volume make_volume(std::string name, Modality modality, glm::ivec3 dims, const glm::dmat4& index_to_world,
                   const T* raw, double slope, double intercept) {
  validate_geometry("volume '" + name + "'", dims, index_to_world);
  if (!std::isfinite(slope) || !std::isfinite(intercept))
    throw Error("volume '" + name + "': value slope/intercept is not finite");
  if (slope == 0.0) slope = 1.0;  // NIfTI: scl_slope 0 means "no scaling"

  Volume v;
  v.name = std::move(name);
  v.modality = modality;
  v.dims = dims;
  v.index_to_world = index_to_world;
  const size_t n = v.voxel_count();
  v.stored.resize(n);

  // Range of the raw values over the finite ones. Integers are all finite,
  // and so are their physical values when the extremes' are (the mapping is
  // monotonic): their range is taken in T, which the compiler vectorises.
  double rmin = std::numeric_limits<double>::infinity(), rmax = -rmin;
  size_t nonfinite = 0;
  bool scanned = false;
  if constexpr (std::is_integral_v<T>) {
    T lo = raw[0], hi = raw[0];  // (n >= 1: validated) a plain min/max loop, which vectorises
    for (size_t i = 1; i < n; ++i) {
      lo = std::min(lo, raw[i]);
      hi = std::max(hi, raw[i]);
    }
    const double a = double(lo), b = double(hi);
    if (std::isfinite(a * slope + intercept) && std::isfinite(b * slope + intercept)) {
      rmin = a;
      rmax = b;
      scanned = true;
    }
  }
  for (size_t i = 0; i < n && !scanned; ++i) {
    const double r = double(raw[i]);
    if (!std::isfinite(r) || !std::isfinite(r * slope + intercept)) {
      ++nonfinite;
      continue;
    }
    rmin = std::min(rmin, r);
    rmax = std::max(rmax, r);
  }
  if (nonfinite == n) {
    rmin = rmax = 0.0;  // nothing finite: a constant zero volume
  }
  v.nonfinite_voxels = nonfinite;
  // The kernels compute physical = offset + scale * stored in float: a range
  // beyond kMaxPhysicalValue would overflow there (Inf where a ray hits).
  const double pa = rmin * slope + intercept, pb = rmax * slope + intercept;
  if (std::max(std::fabs(pa), std::fabs(pb)) > kMaxPhysicalValue)
    throw Error("volume '" + v.name + "': values reach " + std::to_string(std::max(std::fabs(pa), std::fabs(pb))) +
                ", beyond the renderer's limit of +-1e37 (float arithmetic would overflow)");

  const bool exact = std::is_integral_v<T> && (rmax - rmin) <= 65535.0;
  if (exact) {
    // stored = raw - rmin (or rmax - raw for a negative slope), so the scale
    // stays positive and the mapping is exact.
    const bool flip = slope < 0;
    v.value_scale = std::fabs(slope);
    v.value_offset = intercept + slope * (flip ? rmax : rmin);
    // In integers (exact: the range fits 16 bits), which vectorise.
    const int64_t base = int64_t(flip ? rmax : rmin);
    uint16_t* out = v.stored.data();
    if (flip)
      for (size_t i = 0; i < n; ++i) out[i] = uint16_t(base - int64_t(raw[i]));
    else
      for (size_t i = 0; i < n; ++i) out[i] = uint16_t(int64_t(raw[i]) - base);
  } else {
    const double pmin = std::min(rmin * slope + intercept, rmax * slope + intercept);
    const double pmax = std::max(rmin * slope + intercept, rmax * slope + intercept);
    v.value_offset = pmin;
    v.value_scale = pmax > pmin ? (pmax - pmin) / 65535.0 : 1.0;
    const double inv = 1.0 / v.value_scale;
    for (size_t i = 0; i < n; ++i) {
      const double p = double(raw[i]) * slope + intercept;
      if (!std::isfinite(p)) {
        v.stored[i] = 0;
        continue;
      }
      v.stored[i] = uint16_t(std::clamp(std::lround((p - pmin) * inv), 0L, 65535L));
    }
  }
  if (nonfinite > 0)
    warn("volume '" + v.name + "': " + std::to_string(nonfinite) +
         " NaN/Inf voxels ignored (set to the minimum value)");
  build_bricks(v);
  return v;
}

#define CLOSEUP_INSTANTIATE(T)                                                                     \
  template Volume make_volume<T>(std::string, Modality, glm::ivec3, const glm::dmat4&, const T*, \
                                 double, double);
CLOSEUP_INSTANTIATE(uint8_t)
CLOSEUP_INSTANTIATE(int8_t)
CLOSEUP_INSTANTIATE(uint16_t)
CLOSEUP_INSTANTIATE(int16_t)
CLOSEUP_INSTANTIATE(uint32_t)
CLOSEUP_INSTANTIATE(int32_t)
CLOSEUP_INSTANTIATE(float)
CLOSEUP_INSTANTIATE(double)
#undef CLOSEUP_INSTANTIATE

}  // namespace closeup
