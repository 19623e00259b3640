// A volume in world space (docs/design.md "A volume"): dims, an index_to_world
// affine (mm, RAS+), and values in physical units stored compactly as 16 bits
// with a scale and offset, next to a brick min/max grid (bricks of CU_BRICK^3
// voxels, kernels/shared/bricks.h) used to skip empty space. Host and device
// hold the very same stored values, so the CPU reference and the kernels
// sample identical data.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "kernels/shared/bricks.h"
#include "kernels/shared/enums.h"

namespace closeup {

// Values from kernels/shared/enums.h: an int(Modality) is the kernels' CuModality.
enum class Modality { CT = CU_MOD_CT, PT = CU_MOD_PT, MR = CU_MOD_MR, Other = CU_MOD_OTHER };
const char* modality_name(Modality m);                // "CT", "PT", "MR", "other"
Modality parse_modality(const std::string& s);        // throws Error on unknown

// Edge length of a brick in voxels: the kernels' brick (kernels/shared/bricks.h).
constexpr int kBrickSize = CU_BRICK;

struct Box3 {
  glm::dvec3 lo{0.0}, hi{0.0};
  glm::dvec3 center() const { return (lo + hi) * 0.5; }
  double diagonal() const { return glm::length(hi - lo); }
};

// Min and max stored value of each brick, including a one-voxel apron on the
// high side of every axis: every trilinear sample whose cell lies in the
// brick is bounded by them.
struct BrickGrid {
  glm::ivec3 dims{0};                 // bricks per axis
  std::vector<uint16_t> min, max;     // x fastest, then y, then z
};

// The patient figures behind SUL and SUVbsa (DICOM PatientWeight,
// PatientSize, PatientSex); 0 = unknown.
struct PatientBody {
  double weight_kg = 0, size_m = 0;
  char sex = 0;                       // 'M', 'F', 0 unknown
};

struct Volume {
  std::string name;
  Modality modality = Modality::Other;
  std::string units;                  // "HU", "Bq/ml", "SUVbw", "" (as stored)
  // A PET without an SUV factor: why not (a missing or unusable DICOM tag),
  // said once with the unit note (host/frame/scene_volumes.h unit_notes).
  std::string suv_problem;
  glm::ivec3 dims{0};                 // nx, ny, nz >= 1
  glm::dmat4 index_to_world{1.0};     // glm is column-major: [col][row]
  // Registration: world-to-world transform applied after index_to_world
  // (identity unless a co-registration transform is loaded).
  glm::dmat4 registration{1.0};

  // physical = value_offset + value_scale * stored; value_scale > 0 always,
  // so a max of stored values is the max of physical values.
  std::vector<uint16_t> stored;       // x fastest, then y, then z
  double value_scale = 1.0;
  double value_offset = 0.0;
  // Multiply a physical value by this to get body-weight SUV; 0 = unknown.
  double suv_factor = 0.0;
  PatientBody patient;                // a PET's, from its DICOM header
  // Voxels that were NaN or +-Inf in the source, replaced by the minimum
  // finite value so that they never raise a MIP.
  size_t nonfinite_voxels = 0;

  BrickGrid bricks;

  size_t voxel_count() const { return size_t(dims.x) * dims.y * dims.z; }
  size_t index(int i, int j, int k) const { return (size_t(k) * dims.y + j) * dims.x + i; }
  double value(size_t linear) const { return value_offset + value_scale * stored[linear]; }
  double value(int i, int j, int k) const { return value(index(i, j, k)); }
  double physical(double stored_value) const { return value_offset + value_scale * stored_value; }
  double min_value() const;           // physical min / max over all voxels
  double max_value() const;

  // Full voxel-to-world map: registration * index_to_world.
  glm::dmat4 voxel_to_world() const { return registration * index_to_world; }
  glm::dmat4 world_to_voxel() const;  // throws Error if singular
  glm::dvec3 spacing() const;         // lengths of the affine's columns (mm)
  double min_spacing() const;
  // Axis-aligned world box around the 8 corners at index -0.5 and n-0.5.
  Box3 world_bounds() const;
  // Trilinear sample in index space, clamped to the edge voxels, in physical
  // units; double precision (reference and host-side picking use it).
  double sample_index(glm::dvec3 p) const;
};

// Builds a volume from raw values: applies slope/intercept, replaces
// non-finite values (counted in nonfinite_voxels, one warning naming the
// volume), chooses the 16-bit storage and builds the brick grid. Integer
// sources whose range spans at most 65536 codes are stored exactly; others
// are quantised over [min, max] in 65535 steps (error <= half a step).
// Throws Error for bad dims, a singular or non-finite affine, or a size that
// overflows.
// Largest physical value magnitude a volume may hold: the kernels compute
// in float (max 3.4e38), and a range beyond this overflows there.
constexpr double kMaxPhysicalValue = 1e37;

template <class T>
Volume make_volume(std::string name, Modality modality, glm::ivec3 dims,
                   const glm::dmat4& index_to_world, const T* raw, double slope = 1.0,
                   double intercept = 0.0);

// Checks dims (each >= 1, product fits in memory limits) and the affine
// (finite, non-singular). Throws Error with `what` as the subject.
void validate_geometry(const std::string& what, glm::ivec3 dims, const glm::dmat4& index_to_world);

// Rebuilds the brick grid from `stored` (after stored values change).
void build_bricks(Volume& v);

}  // namespace closeup
