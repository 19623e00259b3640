#include "host/analysis/quantitation.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>

#include "host/analysis/basins.h"
#include "host/analysis/hotspots.h"
#include "host/core/error.h"
#include "host/io/suv.h"
#include "host/scene/closeup_geometry.h"

namespace closeup {

PetUnits pet_units(const Volume& v) {
  PetUnits u;
  if (is_suv_unit(v.units) && (v.suv_factor == 1.0 || v.suv_factor == 0.0)) {
    u.suv = true;
    u.units = v.units;
  } else if (v.suv_factor > 0) {
    u.to_suv = v.suv_factor;
    u.suv = true;
    u.units = "SUVbw";
  } else {
    u.units = v.units;
  }
  u.prefix = u.suv ? suv_figure_prefix(u.units) : "";
  return u;
}

MtvThreshold parse_mtv_threshold(const std::string& text, const std::string& what) {
  MtvThreshold t;
  const bool percent = !text.empty() && text.back() == '%';
  const std::string num = percent ? text.substr(0, text.size() - 1) : text;
  char* end = nullptr;
  const double x = std::strtod(num.c_str(), &end);
  if (num.empty() || end != num.c_str() + num.size() || !std::isfinite(x))
    throw Error(what + " '" + text + "' must be a percentage of SUVmax (41%) or an SUV (2.5)");
  if (percent) {
    if (!(x > 0 && x <= 100)) throw Error(what + " '" + text + "' must be in (0%, 100%]");
    t.relative = true;
    t.value = x / 100.0;
  } else {
    if (!(x > 0)) throw Error(what + " '" + text + "' must be > 0");
    t.relative = false;
    t.value = x;
  }
  return t;
}

std::string mtv_threshold_name(const MtvThreshold& t) {
  char buf[48];
  if (t.relative)
    std::snprintf(buf, sizeof buf, "%g%%", t.value * 100.0);
  else
    std::snprintf(buf, sizeof buf, "SUV %g", t.value);
  return buf;
}

SuvGrid::SuvGrid(const Volume& v) : v_(v), units_(pet_units(v)) {
  i2w_ = v.voxel_to_world();
  w2i_ = v.world_to_voxel();
  const glm::dmat3 lin(i2w_);
  voxel_ml_ = std::fabs(glm::determinant(lin)) / 1000.0;
  // The 1 cm^3 sphere's voxel offsets: centres within its radius. The box
  // bound is the radius over the smallest extent of one index step.
  const glm::dvec3 sp = v.spacing();
  const glm::ivec3 reach = glm::ivec3(glm::ceil(kPeakSphereRadiusMm / sp)) + 1;
  for (int k = -reach.z; k <= reach.z; ++k)
    for (int j = -reach.y; j <= reach.y; ++j)
      for (int i = -reach.x; i <= reach.x; ++i)
        if (glm::length(lin * glm::dvec3(i, j, k)) <= kPeakSphereRadiusMm) peak_offsets_.push_back({i, j, k});
}

glm::ivec3 SuvGrid::ijk(size_t linear) const {
  const glm::ivec3 n = v_.dims;
  return {int(linear % size_t(n.x)), int((linear / size_t(n.x)) % size_t(n.y)), int(linear / (size_t(n.x) * n.y))};
}

glm::dvec3 SuvGrid::world(size_t linear) const {
  return glm::dvec3(i2w_ * glm::dvec4(glm::dvec3(ijk(linear)), 1.0));
}

size_t SuvGrid::nearest(const glm::dvec3& w) const {
  const glm::dvec3 p(w2i_ * glm::dvec4(w, 1.0));
  const glm::ivec3 q = glm::clamp(glm::ivec3(glm::round(p)), glm::ivec3(0), v_.dims - 1);
  return v_.index(q.x, q.y, q.z);
}

double SuvGrid::local_mean(size_t at) const {
  const glm::ivec3 p = ijk(at);
  double s = 0;
  int n = 0;
  for (int dk = -1; dk <= 1; ++dk)
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di) {
        const glm::ivec3 q = p + glm::ivec3(di, dj, dk);
        if (q.x < 0 || q.y < 0 || q.z < 0 || q.x >= v_.dims.x || q.y >= v_.dims.y || q.z >= v_.dims.z) continue;
        s += suv(v_.index(q.x, q.y, q.z));
        ++n;
      }
  return s / n;
}

double SuvGrid::peak_mean(size_t centre) const {
  const glm::ivec3 c = ijk(centre);
  double sum = 0;
  int count = 0;
  for (const glm::ivec3& o : peak_offsets_) {
    const glm::ivec3 q = c + o;
    if (q.x < 0 || q.y < 0 || q.z < 0 || q.x >= v_.dims.x || q.y >= v_.dims.y || q.z >= v_.dims.z) continue;
    sum += suv(v_.index(q.x, q.y, q.z));
    ++count;
  }
  return count ? sum / count : 0.0;
}

std::vector<size_t> closeup_domain(const Closeup& c, const SuvGrid& g) {
  const Volume& v = g.volume();
  const glm::dmat4 w2i = v.world_to_voxel();
  const glm::dmat4 i2w = v.voxel_to_world();
  // The domain's world test and its world-space corners (bounding its index box).
  std::vector<glm::dvec3> corners;
  glm::dvec3 right{1, 0, 0}, up{0, 1, 0}, normal{0, 0, 1};
  double half_w = 0, half_h = 0, half_t = 0;
  const double r = 0.5 * c.size_mm;
  if (c.kind == CloseupKind::Volume3D) {
    for (int s = 0; s < 8; ++s)
      corners.push_back(c.center_mm + glm::dvec3(s & 1 ? r : -r, s & 2 ? r : -r, s & 4 ? r : -r));
  } else {
    const CloseupAxes ax = closeup_axes(c);
    right = ax.right;
    up = ax.up;
    normal = glm::normalize(ax.forward);
    half_w = r;
    half_h = r * slice_aspect(c);
    // A voxel's extent along the normal: the projections of its index steps.
    const glm::dmat3 lin(i2w);
    const double layer = 0.5 * (std::fabs(glm::dot(normal, lin[0])) + std::fabs(glm::dot(normal, lin[1])) +
                                std::fabs(glm::dot(normal, lin[2])));
    half_t = std::max(0.5 * c.thickness_mm, layer);
    for (int s = 0; s < 8; ++s)
      corners.push_back(c.center_mm + right * (s & 1 ? half_w : -half_w) + up * (s & 2 ? half_h : -half_h) +
                        normal * (s & 4 ? half_t : -half_t));
  }
  glm::dvec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
  for (const glm::dvec3& w : corners) {
    const glm::dvec3 p(w2i * glm::dvec4(w, 1.0));
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  const glm::ivec3 a = glm::max(glm::ivec3(glm::floor(lo)), glm::ivec3(0));
  const glm::ivec3 b = glm::min(glm::ivec3(glm::ceil(hi)), v.dims - 1);
  std::vector<size_t> out;
  for (int k = a.z; k <= b.z; ++k)
    for (int j = a.y; j <= b.y; ++j)
      for (int i = a.x; i <= b.x; ++i) {
        const glm::dvec3 d = glm::dvec3(i2w * glm::dvec4(i, j, k, 1.0)) - c.center_mm;
        const bool in = c.kind == CloseupKind::Volume3D
                            ? glm::length(d) <= r
                            : std::fabs(glm::dot(d, right)) <= half_w && std::fabs(glm::dot(d, up)) <= half_h &&
                                  std::fabs(glm::dot(d, normal)) <= half_t;
        if (in) out.push_back(v.index(i, j, k));
      }
  return out;
}

std::vector<size_t> grow_region(const SuvGrid& g, size_t seed, double level, const std::vector<uint8_t>* allowed) {
  const Volume& v = g.volume();
  std::vector<size_t> region;
  if (!(g.suv(seed) >= level) || (allowed && !(*allowed)[seed])) return region;
  std::vector<uint8_t> seen(v.voxel_count(), 0);
  seen[seed] = 1;
  region.push_back(seed);
  const size_t sx = 1, sy = size_t(v.dims.x), sz = size_t(v.dims.x) * v.dims.y;
  for (size_t head = 0; head < region.size(); ++head) {
    const size_t at = region[head];
    const glm::ivec3 p = g.ijk(at);
    const std::pair<bool, size_t> nb[6] = {{p.x > 0, at - sx},          {p.x + 1 < v.dims.x, at + sx},
                                           {p.y > 0, at - sy},          {p.y + 1 < v.dims.y, at + sy},
                                           {p.z > 0, at - sz},          {p.z + 1 < v.dims.z, at + sz}};
    for (const auto& [ok, n] : nb) {
      if (!ok || seen[n]) continue;
      seen[n] = 1;
      if (g.suv(n) >= level && (!allowed || (*allowed)[n])) region.push_back(n);
    }
  }
  std::sort(region.begin(), region.end());
  return region;
}

double suv_peak(const SuvGrid& g, const std::vector<size_t>& centres, size_t* where) {
  double best = -std::numeric_limits<double>::infinity();
  size_t at = centres.empty() ? 0 : centres.front();
  for (size_t c : centres) {
    const double m = g.peak_mean(c);
    if (m > best) {
      best = m;
      at = c;
    }
  }
  if (where) *where = at;
  return centres.empty() ? 0.0 : best;
}

LesionMeasure measure_lesion(const SuvGrid& g, size_t seed_max, const MtvThreshold& t,
                             const std::vector<uint8_t>* allowed) {
  LesionMeasure m;
  m.max_voxel = seed_max;
  m.suvmax = g.suv(seed_max);
  m.region = grow_region(g, seed_max, t.level(m.suvmax), allowed);
  if (m.region.empty()) return m;
  double sum = 0;
  for (size_t i : m.region) sum += g.suv(i);
  m.suvmean = sum / double(m.region.size());
  m.mtv_ml = double(m.region.size()) * g.voxel_ml();
  m.tlg = m.suvmean * m.mtv_ml;
  return m;
}

namespace {

struct LesionChoice {
  int basin = -1;                    // -1: only physiological uptake
  std::vector<std::string> organs;   // of the physiological basins in the domain
};

// The rule of quantify_closeup (quantitation.h) over the domain's basins.
LesionChoice lesion_basin(const SuvGrid& g, const std::vector<size_t>& domain, const Basins& b, size_t centre,
                          const glm::dvec3& centre_mm) {
  const std::shared_ptr<const PhysiologicalUptake> organs = physiological_uptake(g);
  const size_t n = b.max_voxel.size();
  std::vector<const std::string*> organ(n, nullptr);
  LesionChoice out;
  for (size_t k = 0; k < n; ++k) {
    organ[k] = organs->organ_at(b.max_voxel[k]);
    if (organ[k] && std::find(out.organs.begin(), out.organs.end(), *organ[k]) == out.organs.end())
      out.organs.push_back(*organ[k]);
  }
  std::vector<double> background;
  for (size_t i : domain)
    if (!organ[size_t(b.of(i))]) background.push_back(g.suv(i));
  if (background.empty()) return out;
  std::nth_element(background.begin(), background.begin() + background.size() / 2, background.end());
  const double level = kUptakeContrast * background[background.size() / 2];
  auto uptake = [&](size_t k) { return !organ[k] && g.suv(b.max_voxel[k]) >= level; };
  const size_t at = size_t(b.of(centre));
  if (uptake(at)) {
    out.basin = int(at);
    return out;
  }
  double best = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < n; ++k) {
    const double d = glm::length(g.world(b.max_voxel[k]) - centre_mm);
    if (uptake(k) && d < best) {
      best = d;
      out.basin = int(k);
    }
  }
  if (out.basin < 0 && !organ[at]) out.basin = int(at);
  return out;
}

}  // namespace

Quantitation quantify_closeup(const Closeup& c, const SuvGrid& g, const QuantitationRequest& req) {
  Quantitation q;
  q.volume = g.volume().name;
  q.units = g.units();
  const std::vector<size_t> domain = closeup_domain(c, g);
  q.domain_voxels = domain.size();
  if (domain.empty()) return q;
  size_t top = domain.front();
  size_t centre = domain.front();
  double centre_d = std::numeric_limits<double>::infinity();
  for (size_t i : domain) {
    if (g.suv(i) > g.suv(top)) top = i;
    const double d = glm::length(g.world(i) - c.center_mm);
    if (d < centre_d) {
      centre_d = d;
      centre = i;
    }
  }
  q.domain_suvmax = g.suv(top);
  q.domain_suvmax_mm = g.world(top);
  const Basins b = find_basins(g, domain);
  const LesionChoice choice = lesion_basin(g, domain, b, centre, c.center_mm);
  if (choice.basin < 0) {
    for (const std::string& o : choice.organs) q.physiological += (q.physiological.empty() ? "" : ", ") + o;
    return q;
  }
  std::vector<uint8_t> in(g.volume().voxel_count(), 0);
  for (size_t i : domain) in[i] = b.of(i) == choice.basin;
  q.has_lesion = true;
  q.lesion = measure_lesion(g, b.max_voxel[size_t(choice.basin)], req.threshold, &in);
  q.suvmax = q.lesion.suvmax;
  q.suvmax_mm = g.world(q.lesion.max_voxel);
  if (req.peak) {
    q.suvpeak = suv_peak(g, q.lesion.region.empty() ? std::vector<size_t>{q.lesion.max_voxel} : q.lesion.region);
    q.has_peak = true;
  }
  return q;
}

}  // namespace closeup
