// Hotspots: candidate lesions in a PET, proposed as
// closeups.
//
//   1. Threshold T: an SUV (default 2.5), or PERCIST's 1.5 x liver mean +
//      2 SD over a 3 cm sphere in the liver, the liver found automatically or
//      given; in the PET's own SUV (`closeup hotspots --threshold percist`
//      reads it in SUL, as PERCIST defines it).
//   2. Uptake basins (basins.h) of the voxels at or above the lowest level an
//      MTV can reach (41% of T, or the absolute MTV threshold), noise merged
//      away, and adjacent basins whose maxima both reach T merged when those
//      lie closer than merge_mm.
//   3. Each basin whose maximum reaches T is a candidate: its MTV region is
//      grown from the maximum inside its basin (quantitation.h's rule), with
//      SUVmax, SUVpeak (centres in the region), SUVmean, MTV, TLG, the
//      maximum's world position and the region's extent. A candidate under
//      0.1 ml (and 3 voxels) is a noise spike, typically on a lesion's
//      surface: it joins a candidate it touches, or is dropped.
//   4. Physiological uptake is marked, never hidden: the body is found in
//      the PET (its voxels above 2% of the 99.9th percentile), its head above
//      the neck (the narrowest slice in its top 40%, when a wider head sits
//      above it), its trunk below; a candidate is the brain (in the head,
//      >= 50 ml), the bladder (lowest quarter of the trunk, within 35% of
//      its half-width of the midline, >= 15 ml), a kidney (posterior, 20-75%
//      of the half-width to one side, 20-65% up the trunk, 15-600 ml), the
//      myocardium (left of midline to 25% right, front 3/4, 45-90% up the
//      trunk, 15-900 ml) or the liver (its maximum inside the liver: the
//      region of homogeneous uptake around the liver's reference sphere).
//      Candidates of one organ merge into one. These rules are a heuristic
//      for whole-body PET with the patient supine, head up (world +z); a
//      trunk shorter than kMinTrunkMm (a small field of view) gets none but
//      the liver's.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "host/analysis/quantitation.h"
#include "host/scene/scene.h"

namespace closeup {

constexpr double kMinTrunkMm = 250.0;

struct HotspotOptions {
  std::optional<double> threshold;        // SUV; unset: 2.5 (or PERCIST's when percist)
  bool percist = false;
  std::optional<glm::dvec3> liver_mm;     // centre of the liver's 3 cm sphere; unset: found
  double merge_mm = 10.0;
  MtvThreshold mtv;                       // 41% of each candidate's SUVmax
};

// The body as found in the PET (world mm): trunk box and the neck's height.
struct BodyFrame {
  glm::dvec3 lo{0.0}, hi{0.0};            // the trunk's box (below the neck)
  bool has_head = false;
  double neck_z = 0;                      // world z of the narrowest slice under the head
  // Position in the trunk's frame: x (+ = patient right) and y (+ = anterior)
  // in half-widths from the trunk's centre, z as a fraction of its height.
  glm::dvec3 relative(const glm::dvec3& world_mm) const;
};

// PERCIST's liver reference: mean and SD over a 3 cm sphere.
struct LiverReference {
  bool found = false;
  bool estimated = false;                 // found automatically (not given)
  glm::dvec3 center_mm{0.0};
  double mean = 0, sd = 0;
};

struct Hotspot {
  int id = 0;                             // 1, 2, ... by SUVmax, hottest first
  double suvmax = 0, suvpeak = 0, suvmean = 0, mtv_ml = 0, tlg = 0;
  glm::dvec3 max_mm{0.0};                 // world mm of the maximum
  glm::dvec3 lo_mm{0.0}, hi_mm{0.0};      // the MTV region's box (voxel centres)
  std::string organ;                      // "" or brain, myocardium, kidney, bladder, liver
  bool physiological() const { return !organ.empty(); }
};

struct HotspotResult {
  PetUnits units;
  double threshold = 0;                   // T, SUV
  BodyFrame body;
  LiverReference liver;
  std::vector<Hotspot> hotspots;
};

// Throws Error when PERCIST is asked for and the liver cannot be found.
HotspotResult find_hotspots(const Volume& pet, const HotspotOptions& opt = {});

BodyFrame find_body(const SuvGrid& g);
// Around `at`, or searched on the trunk's right upper side: the 3 cm sphere of
// highest mean whose 6 cm sphere varies by less than 15% (homogeneous: a
// kidney or the heart is not).
LiverReference liver_reference(const SuvGrid& g, const BodyFrame& body, const std::optional<glm::dvec3>& at);

// Where a PET's physiological uptake lies: the uptake basins of the
// physiological candidates find_hotspots finds with its default options
// (SUV 2.5) but the liver's (the reference tissue), per voxel. Empty for a PET not in SUV. Kept for the last few
// PETs by their content, since every closeup's label asks for it.
struct PhysiologicalUptake {
  std::vector<uint8_t> organ;             // per voxel: 0, or 1 + an index into names
  std::vector<std::string> names;         // "bladder", "kidney (left)", ...
  const std::string* organ_at(size_t voxel) const;  // nullptr: not physiological
};
std::shared_ptr<const PhysiologicalUptake> physiological_uptake(const SuvGrid& g);

// CSV with the header `id,suvmax,suvpeak,mtv_ml,x_mm,y_mm,z_mm,physiological`.
std::string hotspots_csv(const HotspotResult& r);
// The list for the terminal, with SUVmean, TLG, extent and organ.
std::string hotspots_table(const HotspotResult& r);
// "H1 SUVmax 12.0 MTV 8.4 ml" (+ " (bladder)" when physiological); `prefix`
// names the unit of the figures ("SUV", "SUL": "SULmax").
std::string hotspot_annotation(const Hotspot& h, const std::string& prefix = "SUV");

// The closeups `closeup hotspots --out` proposes: one 3D closeup per
// candidate, ghosting of CT+PET (a PET MIP without a CT in the scene) about
// its maximum, a little more than twice its region's size, importance from
// SUVpeak (physiological uptake down-weighted), its figures in the
// annotation, marked as a candidate for review. `pet`: the PET's volume name.
std::vector<Closeup> hotspot_closeups(const HotspotResult& r, const Scene& scene, const std::string& pet);

}  // namespace closeup
