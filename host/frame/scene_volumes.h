// The scene's volumes as the frame uses them: loaded only where some view
// uses them (DESIGN.md: a modality no view uses is not uploaded), and how
// each is shown, with data-derived defaults.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "host/core/volume.h"
#include "host/gpu/closeup_pass.h"
#include "host/scene/scene.h"

namespace closeup {

// The scene's volumes that some view uses, loaded (nullptr for the others:
// a modality no view uses is neither loaded nor uploaded).
struct SceneVolumes {
  std::vector<std::unique_ptr<Volume>> by_index;  // parallel to Scene::volumes
  const Volume* get(const Scene& s, const std::string& name) const;
};
// A PET with an SUV factor comes out in SUVbw (host/io/suv.h express_in_suv).
SceneVolumes load_scene_volumes(const Scene& scene);
// One line for each loaded PET that is not in SUV (no SUV factor): the
// commands print them once on stdout, so that a user reading Bq/ml knows.
std::vector<std::string> unit_notes(const Scene& scene, const SceneVolumes& vols);
// Indices of the scene volumes the overview or a closeup uses.
std::vector<size_t> used_volumes(const Scene& scene);
// Index of the scene volume called `name`, -1 when there is none.
int scene_index(const Scene& s, const std::string& name);

// How scene volume `style` is shown, with data-derived defaults.
ShownVolume shown_volume(const VolumeStyle& style, const Volume& v);

}  // namespace closeup
