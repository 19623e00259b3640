// Intensity-based registration of a follow-up CT to a baseline CT with ITK
// (the only file pair of the project that uses ITK: registration.cpp).
//
// Fixed image: the baseline CT; moving image: the follow-up CT. Both are
// first block-averaged to about working_spacing_mm (the CT's 512x512 in-plane
// grid to 2 mm) and converted to ITK images in LPS (ITK's convention:
// origin, spacing and direction from Volume::voxel_to_world, conjugated by
// D = diag(-1, -1, 1)). The metric is Mattes mutual information over a body
// mask (fixed voxels above body_hu: the skin is the strongest edge), sampled
// on a regular grid (jittered with a fixed seed, so results repeat) with the
// same number of samples at each level: sampling_fraction of the finest
// level's voxels, those inside the mask kept. The transform starts from the
// shift between the body masks' centres of mass (rotation about the fixed
// body's centre) unless `initial` is given, then a regular-step gradient
// descent (scales from physical shifts) over a multi-resolution pyramid
// (shrink 4, 2, 1 of the working grid, Gaussian
// smoothing 2, 1, 0 voxels). Rigid: VersorRigid3DTransform; affine:
// AffineTransform (12 parameters), started from the rigid result and refined
// over the pyramid's two finest levels.
//
// The result is the world-to-world matrix that goes into the follow-up
// volumes' Volume::registration (docs/design.md "A volume": volume world ->
// reference world, RAS mm): follow-up world -> baseline world, the matrix
// transform_io.h's save_itk_transform writes and load_transform reads. The
// follow-up PET shares its CT's frame of reference and takes the same matrix.
#pragma once

#include <optional>
#include <string>

#include <glm/glm.hpp>

#include "host/core/volume.h"

namespace closeup {

enum class RegistrationKind { Rigid, Affine };
// "rigid", "affine"; throws Error naming `what` otherwise.
RegistrationKind parse_registration_kind(const std::string& text, const std::string& what);
const char* registration_kind_name(RegistrationKind k);

struct RegistrationOptions {
  RegistrationKind kind = RegistrationKind::Rigid;
  double working_spacing_mm = 2.0;   // grids block-averaged to about this before the pyramid
  int levels = 3;                    // shrink factors 2^(levels-1) .. 1
  double body_hu = -500;             // the fixed image's mask: voxels above this (HU)
  double sampling_fraction = 0.02;   // at the finest level, of the working grid (masked), regular grid
  int histogram_bins = 50;
  int max_iterations = 200;          // per level
  double min_step = 1e-4;            // the optimiser's convergence (its step, in scaled units)
  // A start (follow-up world -> baseline world); unset: centres of mass.
  std::optional<glm::dmat4> initial;
};

struct RegistrationResult {
  RegistrationKind kind = RegistrationKind::Rigid;
  glm::dmat4 follow_up_to_baseline{1.0};  // into the follow-up volumes' Volume::registration
  double metric = 0;                 // Mattes MI at the end (negative: lower is better)
  int iterations = 0;                // summed over levels (and both stages for affine)
  double seconds = 0;                // wall time, conversion included
};

// Registers `follow_up_ct` (moving) to `baseline_ct` (fixed), both CTs in
// HU. The baseline's world includes its Volume::registration; the
// follow-up's is its own (index_to_world): the result replaces its
// registration, and `initial` is given in the same terms. Throws Error
// when a CT holds no body voxel or ITK fails (its message on one line).
RegistrationResult register_ct(const Volume& baseline_ct, const Volume& follow_up_ct,
                               const RegistrationOptions& opt = {});

// How far apart two world transforms are: the angle (degrees) of the
// rotation between their linear parts' rotations and the distance (mm)
// between the images of `at` under both.
struct TransformDifference {
  double rotation_deg = 0;
  double shift_mm = 0;
};
TransformDifference transform_difference(const glm::dmat4& a, const glm::dmat4& b, const glm::dvec3& at);

// "rigid registration: metric -0.712, 143 iterations, 9.8 s" (the line the
// command line prints).
std::string registration_summary(const RegistrationResult& r);

}  // namespace closeup
