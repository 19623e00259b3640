// Twin closeups of a follow-up reading (docs/design.md "Time points"): each
// closeup of the baseline gets a twin on the follow-up's volumes at the same
// world point (the registered position: the follow-up's volumes carry the
// registration), with the same camera, kind, style and display, so both
// read on one SUV scale. Twins share Closeup::lesion; while linked, an edit
// of one's view (rotation, magnification, centre, slice) goes to the other.
#pragma once

#include <string>
#include <vector>

#include "host/scene/scene.h"

namespace closeup {

// The follow-up study to add to a baseline scene.
struct FollowUpStudy {
  std::string name = "follow-up";
  std::string baseline_name = "baseline";
  std::vector<VolumeStyle> volumes;          // unique names, not the baseline's
  std::string transform, resolved_transform;  // follow-up world -> baseline world
};

// Makes a scene of one study a scene of two: the baseline's volumes become
// time point 0, `fu`'s volumes time point 1 with its transform. A follow-up
// volume without a window of its own takes the window of the baseline volume
// of its modality (one SUV scale for both). Throws Error when the scene
// already holds time points or a name is used twice.
void add_follow_up(Scene& scene, const FollowUpStudy& fu);

// The follow-up volume that stands for baseline volume `name` (the first of
// the same modality at time point `to`), or "" when there is none.
std::string counterpart_volume(const Scene& scene, const std::string& name, size_t to);

// c's twin at time point `to`: every volume replaced by its counterpart
// (those without one dropped), display overrides with them, the screen
// domain left to the layout. Throws Error when no volume has a counterpart.
Closeup make_twin(const Scene& scene, const Closeup& c, size_t to);

// Gives every closeup of time point 0 that has no twin one on time point 1,
// inserted right after it (none where the follow-up has no volume of its
// modalities); a closeup without a lesion id gets "C<n>" (n its
// position among the baseline closeups, from 1) for both.
void add_twins(Scene& scene);

// Where a lesion of the response lies, in the baseline's world.
struct LesionPlace {
  std::string lesion;                         // "L1"
  std::string status;                         // "matched", "new", "gone"
  glm::dvec3 at_mm{0.0};                      // baseline maximum; new: the follow-up's, registered
};

// Names each baseline closeup that shows a PET (time point 0, before
// add_twins) after the
// nearest matched or gone lesion within tolerance_mm of its centre, each
// lesion used once, nearest pairs first; then gives each new lesion a
// closeup of its own on the follow-up (a 3D MIP of the follow-up's PET,
// `size_mm`, the overview's orientation), appended.
void assign_lesions(Scene& scene, const std::vector<LesionPlace>& lesions, double tolerance_mm, double size_mm = 60.0);

// The label line of a follow-up reading: "baseline L1", "follow-up L1 PMR
// -50%", "follow-up L3 gone CMR", "follow-up L5 new PMD"; "" outside one.
std::string response_label(const Scene& scene, const Closeup& c);

// Copies closeup a's view (centre, size, rotation, alignment, normal, slab
// thickness) to b, when both are of one kind. True when b changed.
bool copy_view(const Closeup& a, Closeup& b);
// copy_view from closeup `from` to its twin. True when the twin changed.
bool follow_twin(Scene& scene, size_t from);

}  // namespace closeup
