#include "host/analysis/hotspots.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <future>
#include <map>
#include <memory>
#include <mutex>

#include "host/analysis/basins.h"
#include "host/core/error.h"

namespace closeup {

glm::dvec3 BodyFrame::relative(const glm::dvec3& w) const {
  const glm::dvec3 c = 0.5 * (lo + hi), h = glm::max(0.5 * (hi - lo), glm::dvec3(1e-9));
  return {(w.x - c.x) / h.x, (w.y - c.y) / h.y, (w.z - lo.z) / std::max(hi.z - lo.z, 1e-9)};
}

namespace {

// Voxels whose centres lie within r of voxel `c` (inside the grid).
template <class F>
void for_sphere(const SuvGrid& g, const glm::dvec3& c_mm, double r, F&& f) {
  const Volume& v = g.volume();
  const glm::dmat4 w2i = v.world_to_voxel();
  const glm::dvec3 ci(w2i * glm::dvec4(c_mm, 1.0));
  const glm::dvec3 reach = r / v.spacing() + 1.0;
  const glm::ivec3 a = glm::max(glm::ivec3(glm::floor(ci - reach)), glm::ivec3(0));
  const glm::ivec3 b = glm::min(glm::ivec3(glm::ceil(ci + reach)), v.dims - 1);
  // The offset from the centre steps by the affine's columns along a row
  // (the voxel-to-world map is affine): no matrix product per voxel.
  const glm::dmat4 i2w = v.voxel_to_world();
  const glm::dvec3 step_i(i2w[0]);
  const double r2 = r * r;
  for (int k = a.z; k <= b.z; ++k)
    for (int j = a.y; j <= b.y; ++j) {
      const glm::dvec3 row = glm::dvec3(i2w * glm::dvec4(a.x, j, k, 1.0)) - c_mm;
      const size_t first = v.index(a.x, j, k);
      for (int i = a.x; i <= b.x; ++i) {
        const glm::dvec3 d = row + double(i - a.x) * step_i;
        if (glm::dot(d, d) <= r2) f(first + size_t(i - a.x));
      }
    }
}

struct SphereStats {
  double mean = 0, sd = 0;
  size_t n = 0;
};
SphereStats sphere_stats(const SuvGrid& g, const glm::dvec3& c, double r) {
  double s = 0, s2 = 0;
  size_t n = 0;
  for_sphere(g, c, r, [&](size_t i) {
    const double x = g.suv(i);
    s += x;
    s2 += x * x;
    ++n;
  });
  SphereStats st;
  st.n = n;
  if (n) {
    st.mean = s / double(n);
    st.sd = std::sqrt(std::max(0.0, s2 / double(n) - st.mean * st.mean));
  }
  return st;
}

// The liver's voxels: 6-connected to its reference centre, each with a mean
// over its 27 neighbours within 25% of the liver's mean (the neighbourhood
// mean steadies a noisy voxel).
std::vector<uint8_t> liver_mask(const SuvGrid& g, const LiverReference& liver) {
  const Volume& v = g.volume();
  std::vector<uint8_t> mask(v.voxel_count(), 0), seen(v.voxel_count(), 0);
  auto local_mean = [&g](size_t at) { return g.local_mean(at); };
  auto inside = [&](size_t at) { return std::fabs(local_mean(at) - liver.mean) <= 0.25 * liver.mean; };
  const size_t seed = g.nearest(liver.center_mm);
  if (!inside(seed)) return mask;
  std::vector<size_t> queue{seed};
  seen[seed] = mask[seed] = 1;
  const size_t sy = size_t(v.dims.x), sz = size_t(v.dims.x) * v.dims.y;
  for (size_t head = 0; head < queue.size(); ++head) {
    const size_t at = queue[head];
    const glm::ivec3 p = g.ijk(at);
    const std::pair<bool, size_t> nb[6] = {{p.x > 0, at - 1},           {p.x + 1 < v.dims.x, at + 1},
                                           {p.y > 0, at - sy},          {p.y + 1 < v.dims.y, at + sy},
                                           {p.z > 0, at - sz},          {p.z + 1 < v.dims.z, at + sz}};
    for (const auto& [ok, n] : nb) {
      if (!ok || seen[n]) continue;
      seen[n] = 1;
      if (inside(n)) {
        mask[n] = 1;
        queue.push_back(n);
      }
    }
  }
  return mask;
}

std::string classify(const Hotspot& h, const BodyFrame& body, const std::vector<uint8_t>& liver, size_t max_voxel) {
  if (!liver.empty() && liver[max_voxel]) return "liver";
  if (body.hi.z - body.lo.z < kMinTrunkMm) return "";  // not a whole-body PET: the rules below mean nothing
  const glm::dvec3 r = body.relative(h.max_mm);
  const double ml = h.mtv_ml;
  if (body.has_head && h.max_mm.z > body.neck_z) return ml >= 50.0 ? "brain" : "";
  if (r.z < 0.25 && std::fabs(r.x) < 0.35 && ml >= 15.0) return "bladder";
  if (r.y < 0 && std::fabs(r.x) >= 0.2 && std::fabs(r.x) <= 0.75 && r.z >= 0.2 && r.z <= 0.65 && ml >= 15.0 &&
      ml <= 600.0)
    return r.x > 0 ? "kidney (right)" : "kidney (left)";
  if (r.x >= -0.6 && r.x <= 0.25 && r.y >= -0.5 && r.z >= 0.45 && r.z <= 0.9 && ml >= 15.0 && ml <= 900.0)
    return "myocardium";
  return "";
}

}  // namespace

BodyFrame find_body(const SuvGrid& g) {
  const Volume& v = g.volume();
  std::vector<float> vals(v.voxel_count());
  for (size_t i = 0; i < vals.size(); ++i) vals[i] = float(g.suv(i));
  const size_t q = size_t(0.999 * double(vals.size() - 1));
  std::nth_element(vals.begin(), vals.begin() + q, vals.end());
  const double level = 0.02 * vals[q];
  // Per 5 mm of world z: the body's voxel count and x/y bounds.
  struct Slab {
    size_t n = 0;
    glm::dvec2 lo{1e300}, hi{-1e300};
  };
  std::map<int, Slab> slabs;
  for (size_t i = 0; i < v.voxel_count(); ++i) {
    if (!(g.suv(i) > level)) continue;
    const glm::dvec3 w = g.world(i);
    Slab& s = slabs[int(std::floor(w.z / 5.0))];
    ++s.n;
    s.lo = glm::min(s.lo, glm::dvec2(w));
    s.hi = glm::max(s.hi, glm::dvec2(w));
  }
  BodyFrame b;
  if (slabs.empty()) return b;
  size_t biggest = 0;
  for (const auto& [z, s] : slabs) biggest = std::max(biggest, s.n);
  std::vector<std::pair<int, Slab>> body;  // slabs of the body proper, bottom to top
  for (const auto& [z, s] : slabs)
    if (s.n >= biggest / 20) body.push_back({z, s});
  const size_t nz = body.size();
  // The neck: the narrowest slab of the top 40% with a head (a slab at least
  // 1.3x wider) above it and a trunk at least twice as wide below.
  size_t neck = nz;
  for (size_t i = size_t(0.6 * double(nz)); i + 1 < nz; ++i) {
    if (neck < nz && body[i].second.n >= body[neck].second.n) continue;
    size_t above = 0, below = 0;
    for (size_t k = i + 1; k < nz; ++k) above = std::max(above, body[k].second.n);
    for (size_t k = 0; k < i; ++k) below = std::max(below, body[k].second.n);
    if (double(above) >= 1.3 * double(body[i].second.n) && double(below) >= 2.0 * double(body[i].second.n)) neck = i;
  }
  b.has_head = neck < nz;
  b.neck_z = b.has_head ? 5.0 * (body[neck].first + 0.5) : 0.0;
  glm::dvec2 lo(1e300), hi(-1e300);
  for (size_t i = 0; i < (b.has_head ? neck : nz); ++i) {
    lo = glm::min(lo, body[i].second.lo);
    hi = glm::max(hi, body[i].second.hi);
  }
  b.lo = {lo, 5.0 * body.front().first};
  b.hi = {hi, b.has_head ? b.neck_z : 5.0 * (body.back().first + 1)};
  return b;
}

LiverReference liver_reference(const SuvGrid& g, const BodyFrame& body, const std::optional<glm::dvec3>& at) {
  constexpr double kVoiMm = 15.0, kHomogeneousMm = 30.0, kMaxCov = 0.15;
  LiverReference best;
  auto consider = [&](const glm::dvec3& c) {
    const SphereStats s = sphere_stats(g, c, kVoiMm);
    if (s.n == 0 || !(s.mean > 0) || s.mean <= best.mean) return;
    const SphereStats wide = sphere_stats(g, c, kHomogeneousMm);
    if (!(wide.sd <= kMaxCov * wide.mean)) return;
    best.found = true;
    best.center_mm = c;
    best.mean = s.mean;
    best.sd = s.sd;
  };
  if (at) {
    const SphereStats s = sphere_stats(g, *at, kVoiMm);
    if (s.n == 0) throw Error("--liver centre lies outside the PET");
    best.found = true;
    best.center_mm = *at;
    best.mean = s.mean;
    best.sd = s.sd;
    return best;
  }
  // The right upper abdomen, on an 8 mm lattice.
  const glm::dvec3 c = 0.5 * (body.lo + body.hi), h = 0.5 * (body.hi - body.lo);
  for (double z = body.lo.z + 0.3 * (body.hi.z - body.lo.z); z <= body.lo.z + 0.8 * (body.hi.z - body.lo.z); z += 8.0)
    for (double y = c.y - 0.6 * h.y; y <= c.y + 0.7 * h.y; y += 8.0)
      for (double x = c.x + 0.1 * h.x; x <= c.x + 0.8 * h.x; x += 8.0) consider({x, y, z});
  best.estimated = best.found;
  return best;
}

namespace {

// One candidate while the hotspots are found: its figures, MTV region,
// maximum and the uptake basins it is made of.
struct Candidate {
  Hotspot h;
  std::vector<size_t> region;
  size_t max_voxel = 0;
  std::vector<int> basins;
};

// Everything find_hotspots works out: the result without its list, the
// basins of the flooded voxels and the final candidates (hottest first).
struct HotspotRun {
  HotspotResult r;
  std::vector<size_t> flooded;
  Basins basins;
  std::vector<Candidate> candidates;
};

// Each basin whose maximum reaches T, its MTV region grown inside the basin.
std::vector<Candidate> basin_candidates(const SuvGrid& g, const HotspotRun& run, double T, const MtvThreshold& mtv) {
  const Basins& b = run.basins;
  std::vector<std::vector<size_t>> members(b.max_voxel.size());
  for (size_t i : run.flooded)
    if (g.suv(b.max_voxel[size_t(b.of(i))]) >= T) members[size_t(b.of(i))].push_back(i);
  std::vector<Candidate> found;
  std::vector<uint8_t> allowed(g.volume().voxel_count(), 0);
  for (size_t basin = 0; basin < b.max_voxel.size(); ++basin) {
    const size_t top = b.max_voxel[basin];
    if (!(g.suv(top) >= T)) continue;
    Candidate c;
    c.max_voxel = top;
    c.basins = {int(basin)};
    for (size_t i : members[basin]) allowed[i] = 1;
    const LesionMeasure m = measure_lesion(g, top, mtv, &allowed);
    for (size_t i : members[basin]) allowed[i] = 0;
    c.region = m.region;
    c.h.suvmax = m.suvmax;
    c.h.max_mm = g.world(top);
    found.push_back(std::move(c));
  }
  return found;
}

// Moves b's voxels, basins and (when hotter) maximum into a.
void absorb(Candidate& a, const Candidate& b) {
  a.region.insert(a.region.end(), b.region.begin(), b.region.end());
  a.basins.insert(a.basins.end(), b.basins.begin(), b.basins.end());
  if (b.h.suvmax > a.h.suvmax) {
    a.h.suvmax = b.h.suvmax;
    a.h.max_mm = b.h.max_mm;
    a.max_voxel = b.max_voxel;
  }
}

// A candidate of a few voxels (under kMinMl) is a noise spike, typically on
// a lesion's surface: it joins a candidate its region touches, or goes.
std::vector<Candidate> absorb_noise(const SuvGrid& g, std::vector<Candidate> found) {
  constexpr double kMinMl = 0.1;
  const Volume& pet = g.volume();
  const size_t min_voxels = std::max<size_t>(3, size_t(std::ceil(kMinMl / g.voxel_ml())));
  std::vector<int> owner(pet.voxel_count(), -1);
  std::vector<Candidate> kept;
  for (Candidate& c : found)
    if (c.region.size() >= min_voxels) {
      for (size_t i : c.region) owner[i] = int(kept.size());
      kept.push_back(c);
    }
  for (const Candidate& c : found) {
    if (c.region.size() >= min_voxels) continue;
    int into = -1;
    for (size_t i : c.region) {
      const glm::ivec3 p = g.ijk(i);
      for (int dk = -1; dk <= 1 && into < 0; ++dk)
        for (int dj = -1; dj <= 1 && into < 0; ++dj)
          for (int di = -1; di <= 1 && into < 0; ++di) {
            const glm::ivec3 q = p + glm::ivec3(di, dj, dk);
            if (q.x < 0 || q.y < 0 || q.z < 0 || q.x >= pet.dims.x || q.y >= pet.dims.y || q.z >= pet.dims.z) continue;
            into = owner[pet.index(q.x, q.y, q.z)];
          }
    }
    if (into >= 0) absorb(kept[size_t(into)], c);
  }
  return kept;
}

// SUVmean, MTV, TLG, extent and SUVpeak of a candidate's region.
void describe(const SuvGrid& g, Candidate& c) {
  double sum = 0;
  glm::dvec3 lo(1e300), hi(-1e300);
  for (size_t i : c.region) {
    sum += g.suv(i);
    const glm::dvec3 w = g.world(i);
    lo = glm::min(lo, w);
    hi = glm::max(hi, w);
  }
  c.h.mtv_ml = double(c.region.size()) * g.voxel_ml();
  c.h.suvmean = c.region.empty() ? 0.0 : sum / double(c.region.size());
  c.h.tlg = c.h.suvmean * c.h.mtv_ml;
  c.h.lo_mm = lo;
  c.h.hi_mm = hi;
  c.h.suvpeak = suv_peak(g, c.region.empty() ? std::vector<size_t>{c.max_voxel} : c.region);
}

HotspotRun run_hotspots(const SuvGrid& g, const HotspotOptions& opt) {
  const Volume& pet = g.volume();
  HotspotRun run;
  HotspotResult& r = run.r;
  r.units = g.units();
  r.body = find_body(g);
  r.liver = liver_reference(g, r.body, opt.liver_mm);
  if (opt.percist) {
    if (!r.liver.found)
      throw Error("PERCIST threshold: the liver could not be found automatically; give its centre with --liver X,Y,Z");
    r.threshold = 1.5 * r.liver.mean + 2.0 * r.liver.sd;
  } else {
    r.threshold = opt.threshold.value_or(2.5);
  }
  const double T = r.threshold;
  const double floor = opt.mtv.relative ? opt.mtv.value * T : std::min(T, opt.mtv.value);
  for (size_t i = 0; i < pet.voxel_count(); ++i)
    if (g.suv(i) >= floor) run.flooded.push_back(i);
  BasinOptions bo;
  bo.merge_mm = opt.merge_mm;
  bo.distance_floor = T;
  run.basins = find_basins(g, run.flooded, bo);
  const std::vector<uint8_t> liver = r.liver.found ? liver_mask(g, r.liver) : std::vector<uint8_t>();
  std::vector<Candidate> found = absorb_noise(g, basin_candidates(g, run, T, opt.mtv));
  // Physiological organs, and one candidate per organ.
  std::map<std::string, size_t> organ_at;
  for (Candidate& c : found) {
    describe(g, c);
    c.h.organ = classify(c.h, r.body, liver, c.max_voxel);
    auto it = c.h.organ.empty() ? organ_at.end() : organ_at.find(c.h.organ);
    if (it != organ_at.end()) {
      absorb(run.candidates[it->second], c);
      continue;
    }
    if (!c.h.organ.empty()) organ_at[c.h.organ] = run.candidates.size();
    run.candidates.push_back(std::move(c));
  }
  for (Candidate& c : run.candidates) {
    std::sort(c.region.begin(), c.region.end());
    describe(g, c);
  }
  std::sort(run.candidates.begin(), run.candidates.end(),
            [](const Candidate& a, const Candidate& b) { return a.h.suvmax > b.h.suvmax; });
  for (size_t i = 0; i < run.candidates.size(); ++i) run.candidates[i].h.id = int(i) + 1;
  return run;
}

// A 64-bit FNV-1a hash of what the physiological map depends on: the grid,
// its geometry and every stored value with its scale to SUV.
uint64_t content_hash(const SuvGrid& g) {
  const Volume& v = g.volume();
  uint64_t h = 1469598103934665603ull;
  auto mix = [&h](const void* p, size_t n) {
    const unsigned char* b = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  };
  mix(&v.dims, sizeof v.dims);
  const glm::dmat4 a = v.voxel_to_world();
  mix(&a, sizeof a);
  const double scale[3] = {v.value_scale, v.value_offset, g.units().to_suv};
  mix(scale, sizeof scale);
  // Whole 64-bit words of the stored values first: the hash of a whole-body
  // PET stays a few milliseconds.
  const size_t bytes = v.stored.size() * sizeof(uint16_t), words = bytes / 8;
  const unsigned char* data = reinterpret_cast<const unsigned char*>(v.stored.data());
  for (size_t i = 0; i < words; ++i) {
    uint64_t w;
    std::memcpy(&w, data + 8 * i, 8);
    h = (h ^ w) * 1099511628211ull;
  }
  mix(data + 8 * words, bytes - 8 * words);
  return h;
}

}  // namespace

HotspotResult find_hotspots(const Volume& pet, const HotspotOptions& opt) {
  const SuvGrid g(pet);
  HotspotRun run = run_hotspots(g, opt);
  for (const Candidate& c : run.candidates) run.r.hotspots.push_back(c.h);
  return run.r;
}

const std::string* PhysiologicalUptake::organ_at(size_t voxel) const {
  if (organ.empty() || organ[voxel] == 0) return nullptr;
  return &names[organ[voxel] - 1];
}

namespace {

// The uptake map of one PET (physiological_uptake without its cache).
std::shared_ptr<const PhysiologicalUptake> make_physiological_uptake(const SuvGrid& g) {
  const HotspotRun run = run_hotspots(g, HotspotOptions{});
  auto map = std::make_shared<PhysiologicalUptake>();
  std::vector<uint8_t> organ_of_basin(run.basins.max_voxel.size(), 0);
  for (const Candidate& c : run.candidates) {
    // The liver is the reference tissue, not an organ whose uptake a lesion's figures could be mistaken for.
    if (!c.h.physiological() || c.h.organ == "liver") continue;
    map->names.push_back(c.h.organ);
    for (int b : c.basins) organ_of_basin[size_t(b)] = uint8_t(map->names.size());
  }
  map->organ.assign(g.volume().voxel_count(), 0);
  for (size_t i : run.flooded) map->organ[i] = organ_of_basin[size_t(run.basins.of(i))];
  return map;
}

}  // namespace

std::shared_ptr<const PhysiologicalUptake> physiological_uptake(const SuvGrid& g) {
  using Map = std::shared_ptr<const PhysiologicalUptake>;
  static std::mutex mutex;
  // Newest last. A map being made is in it already: a second caller (the
  // labels of several closeups made on several threads, or a label and the
  // start of a command, which makes it while other volumes load) waits for it instead of
  // making it again.
  static std::vector<std::pair<uint64_t, std::shared_future<Map>>> cache;
  constexpr size_t kCached = 4;
  if (!g.units().suv) return std::make_shared<PhysiologicalUptake>();  // SUV thresholds mean nothing here
  const uint64_t key = content_hash(g);
  std::promise<Map> made;
  {
    std::unique_lock<std::mutex> lock(mutex);
    for (const auto& [k, map] : cache)
      if (k == key) {
        const std::shared_future<Map> wait = map;
        lock.unlock();
        return wait.get();
      }
    cache.push_back({key, made.get_future().share()});
    if (cache.size() > kCached) cache.erase(cache.begin());
  }
  try {
    Map map = make_physiological_uptake(g);
    made.set_value(map);
    return map;
  } catch (...) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      cache.erase(std::remove_if(cache.begin(), cache.end(), [&](const auto& e) { return e.first == key; }),
                  cache.end());
    }
    made.set_exception(std::current_exception());
    throw;
  }
}

std::string hotspot_annotation(const Hotspot& h, const std::string& prefix) {
  char buf[200];
  std::snprintf(buf, sizeof buf, "H%d %smax %.1f MTV %.1f ml%s%s%s", h.id, prefix.c_str(), h.suvmax, h.mtv_ml,
                h.physiological() ? " (" : "", h.organ.c_str(), h.physiological() ? ")" : "");
  return buf;
}

std::string hotspots_csv(const HotspotResult& r) {
  std::string s = "id,suvmax,suvpeak,mtv_ml,x_mm,y_mm,z_mm,physiological\n";
  char buf[256];
  for (const Hotspot& h : r.hotspots) {
    std::snprintf(buf, sizeof buf, "%d,%.3f,%.3f,%.3f,%.2f,%.2f,%.2f,%d\n", h.id, h.suvmax, h.suvpeak, h.mtv_ml,
                  h.max_mm.x, h.max_mm.y, h.max_mm.z, h.physiological() ? 1 : 0);
    s += buf;
  }
  return s;
}

std::string hotspots_table(const HotspotResult& r) {
  std::string s;
  char buf[320];
  std::snprintf(buf, sizeof buf, "%-4s %7s %8s %8s %9s %9s  %-24s %-22s %s\n", "id", "SUVmax", "SUVpeak", "SUVmean",
                "MTV ml", "TLG", "max at (x, y, z) mm", "extent mm", "physiological");
  s += buf;
  for (const Hotspot& h : r.hotspots) {
    char at[64], ext[64];
    std::snprintf(at, sizeof at, "(%.1f, %.1f, %.1f)", h.max_mm.x, h.max_mm.y, h.max_mm.z);
    const glm::dvec3 e = h.hi_mm - h.lo_mm;
    std::snprintf(ext, sizeof ext, "%.0f x %.0f x %.0f", e.x, e.y, e.z);
    std::snprintf(buf, sizeof buf, "H%-3d %7.1f %8.1f %8.1f %9.1f %9.1f  %-24s %-22s %s\n", h.id, h.suvmax, h.suvpeak,
                  h.suvmean, h.mtv_ml, h.tlg, at, ext, h.physiological() ? h.organ.c_str() : "-");
    s += buf;
  }
  return s;
}

// One 3D closeup per candidate: ghosting of CT+PET (a PET MIP without a CT)
// about the maximum, a little more than twice the region's size, importance
// from SUVpeak (physiological uptake down-weighted), the figures in the
// annotation.
std::vector<Closeup> hotspot_closeups(const HotspotResult& r, const Scene& scene, const std::string& pet) {
  std::string ct;
  for (const VolumeStyle& v : scene.volumes)
    if (v.modality == Modality::CT && ct.empty()) ct = v.name;
  double top = 0;
  for (const Hotspot& h : r.hotspots)
    if (!h.physiological()) top = std::max(top, h.suvpeak);
  std::vector<Closeup> out;
  for (const Hotspot& h : r.hotspots) {
    Closeup c;
    c.kind = CloseupKind::Volume3D;
    c.volumes = ct.empty() ? std::vector<std::string>{pet} : std::vector<std::string>{ct, pet};
    c.style3d = ct.empty() ? Style3D::Mip : Style3D::Ghosting;
    c.center_mm = h.max_mm;
    const double extent = glm::length(h.hi_mm - h.lo_mm);
    c.size_mm = std::clamp(2.5 * extent, 40.0, 120.0);
    c.rotation = overview_rotation(scene.overview);
    const double rel = top > 0 ? std::min(1.0, h.suvpeak / top) : 1.0;
    c.importance = std::clamp(h.physiological() ? 0.15 : 0.3 + 0.7 * rel, 0.05, 1.0);
    c.annotation = hotspot_annotation(h, r.units.prefix);
    c.hotspot = HotspotReview::Candidate;  // the viewer steps through these (n / p) to accept or reject
    c.figures = std::vector<std::string>{};  // the annotation carries them
    out.push_back(c);
  }
  return out;
}

}  // namespace closeup
