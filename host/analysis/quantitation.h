// Lesion quantitation over exactly what a closeup shows: for the lesion it
// shows (quantify_closeup below) SUVmax, SUVpeak, SUVmean, the metabolic
// tumour volume (MTV) and the total lesion glycolysis (TLG = SUVmean x MTV),
// and the domain's own maximum, which may be an organ's.
//
// Everything works on voxels, selected by where their centres lie in world
// space (Volume::voxel_to_world, registration included):
//   3D closeup  the volume domain: centres within size_mm / 2 of center_mm;
//   2D closeup  the slab over the shown section: centres within size_mm / 2
//               along the plane's right axis, within the shown height / 2
//               along its up axis (size_mm x size_px.y / size_px.x; square
//               before a layout gave it a screen domain), and within
//               max(thickness_mm / 2, half the voxel's extent along the
//               normal) of the plane, so a single-sample slice covers the
//               one voxel layer it cuts.
// SUVpeak is the highest mean over a 1 cm^3 sphere (radius 6.20 mm, PERCIST
// 1.0) whose centre is a voxel centre of the lesion's MTV region; the
// sphere's voxels (centres within its radius) come from the whole volume,
// since the peak describes the tissue, not the view. The lesion is an uptake
// basin (basins.h: the watershed from the maxima, noise merged away),
// flooded inside the domain; its voxels 6-connected to the basin's maximum
// at or above the MTV threshold (41% of that maximum, or an absolute SUV)
// make the MTV, so a lesion beside a hotter organ is measured without the
// organ.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "host/core/volume.h"
#include "host/scene/scene.h"

namespace closeup {

// How a PET's values read as SUV. Values already in SUV (units "SUVbw",
// "SUL", "SUVbsa") have to_suv 1; values with a known SUV factor are
// multiplied by it (SUVbw); others stay in their stored units (suv false)
// and `units` names them.
struct PetUnits {
  double to_suv = 1.0;
  bool suv = false;
  std::string units;      // "SUVbw", "SUL", "SUVbsa", or the volume's own ("Bq/ml", "" as stored)
  std::string prefix;     // of the figures' names: "SUV" (SUVmax), "SUL" (SULmax), "SUVbsa "; "" without SUV
};
PetUnits pet_units(const Volume& v);

// The MTV's threshold: a fraction of the lesion's SUVmax (PERCIST's 41%) or
// an absolute SUV (2.5, say).
struct MtvThreshold {
  bool relative = true;
  double value = 0.41;    // relative: fraction in (0, 1]; absolute: SUV > 0
  double level(double suvmax) const { return relative ? value * suvmax : value; }
};
// "41%" (relative) or "2.5" (absolute SUV); throws Error naming `what`.
MtvThreshold parse_mtv_threshold(const std::string& text, const std::string& what);
std::string mtv_threshold_name(const MtvThreshold& t);  // "41%", "SUV 2.5"

// Radius of the sphere of volume 1 cm^3 (mm): SUVpeak's sphere.
constexpr double kPeakSphereRadiusMm = 6.2035049089940;

// A volume read as SUV (computed per access, nothing copied), its voxel
// volume and the geometry helpers the measures share.
class SuvGrid {
 public:
  explicit SuvGrid(const Volume& v);
  const Volume& volume() const { return v_; }
  const PetUnits& units() const { return units_; }
  double suv(size_t linear) const { return v_.value(linear) * units_.to_suv; }
  double voxel_ml() const { return voxel_ml_; }
  glm::ivec3 ijk(size_t linear) const;
  glm::dvec3 world(size_t linear) const;       // the voxel centre, mm
  // The voxel whose centre is nearest to a world point (clamped to the grid).
  size_t nearest(const glm::dvec3& world_mm) const;
  // Mean over the 1 cm^3 sphere about a voxel's centre (voxels outside the
  // grid left out).
  double peak_mean(size_t centre) const;
  // Mean SUV of a voxel and its 26 neighbours (inside the grid): a value one
  // noisy voxel neither makes nor breaks (basins' merges, the liver's mask).
  double local_mean(size_t at) const;

 private:
  const Volume& v_;
  PetUnits units_;
  double voxel_ml_ = 0;
  glm::dmat4 i2w_{1.0};
  glm::dmat4 w2i_{1.0};
  std::vector<glm::ivec3> peak_offsets_;
};

// The voxels (linear indices, ascending) whose centres lie in the closeup's
// volume domain (3D) or shown slab (2D), as described above.
std::vector<size_t> closeup_domain(const Closeup& c, const SuvGrid& g);

// Voxels 6-connected to `seed` with SUV >= level whose `allowed` byte is
// non-zero (nullptr: every voxel); empty when the seed itself is below level.
std::vector<size_t> grow_region(const SuvGrid& g, size_t seed, double level, const std::vector<uint8_t>* allowed);

// SUVpeak over candidate sphere centres; `where` gets the best centre.
double suv_peak(const SuvGrid& g, const std::vector<size_t>& centres, size_t* where = nullptr);

struct LesionMeasure {
  double suvmax = 0;                 // of the lesion (its grown region's max)
  double suvmean = 0;                // mean over the region
  double mtv_ml = 0;
  double tlg = 0;                    // suvmean x mtv_ml
  size_t max_voxel = 0;              // where suvmax is
  std::vector<size_t> region;        // ascending
};
// The lesion grown from its maximum `seed_max` inside `allowed` (nullptr:
// everywhere): SUVmax is the seed's value.
LesionMeasure measure_lesion(const SuvGrid& g, size_t seed_max, const MtvThreshold& t,
                             const std::vector<uint8_t>* allowed);

struct Quantitation {
  std::string volume;                // the PET's name in the scene
  PetUnits units;
  size_t domain_voxels = 0;          // 0: the closeup shows none of the PET
  double domain_suvmax = 0;          // over the whole domain, whatever it holds
  glm::dvec3 domain_suvmax_mm{0.0};
  // The lesion the closeup shows (see lesion_basin): its SUVmax, SUVpeak
  // (sphere centres in its MTV region) and, when asked for, MTV figures.
  bool has_lesion = false;
  double suvmax = 0;
  glm::dvec3 suvmax_mm{0.0};
  double suvpeak = 0;
  bool has_peak = false;
  LesionMeasure lesion;              // region, SUVmean, MTV, TLG
  // Without a lesion: the organs of the physiological uptake that is all the
  // domain holds ("bladder"), comma-separated; empty otherwise.
  std::string physiological;
};

struct QuantitationRequest {
  bool peak = true;                  // SUVpeak costs a sphere mean per domain voxel
  MtvThreshold threshold;
};

// The lesion a closeup shows: the uptake basin (basins.h, flooded inside
// the domain) of the domain voxel nearest its centre when that basin is
// uptake, or else the uptake basin whose maximum lies nearest the centre.
// A basin is uptake when it is not physiological (host/analysis/hotspots.h:
// bladder, kidneys, brain, myocardium) and its maximum reaches
// kUptakeContrast x the median of the domain's non-physiological voxels
// (the background). Without one, the basin at the centre when that is not
// physiological (tissue without a lesion), else none: the domain holds only
// physiological uptake.
constexpr double kUptakeContrast = 1.5;

Quantitation quantify_closeup(const Closeup& c, const SuvGrid& pet, const QuantitationRequest& req = {});

}  // namespace closeup
