// The scene's volumes as the frame uses them: loaded only where some view
// uses them (docs/design.md: a modality no view uses is not uploaded). How
// each is shown is the display stage's (displays.h).
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "host/core/volume.h"
#include "host/scene/scene.h"

namespace closeup {

// The scene's volumes that some view uses, loaded (nullptr for the others:
// a modality no view uses is neither loaded nor uploaded).
struct SceneVolumes {
  std::vector<std::unique_ptr<Volume>> by_index;  // parallel to Scene::volumes
  const Volume* get(const Scene& s, const std::string& name) const;
  // Windows derived from the values a view shows (auto), by what they were
  // derived from: an overview camera axis or a closeup's volume domain. They
  // cost a pass over the voxels, and most frames ask for the same ones.
  mutable std::map<std::string, std::optional<glm::dvec2>> derived_windows;
};
// A PET with an SUV factor comes out in the scene's SUV (Scene::suv, host/io/suv.h express_in_suv).
// The volumes load at once, each on a thread; `loaded` (if set) is called
// with each as soon as it is ready, on its loading thread.
SceneVolumes load_scene_volumes(const Scene& scene, const std::function<void(const Volume&)>& loaded = {});
// One line for each loaded PET that is not in SUV (no SUV factor), or in
// SUL or SUVbsa: the commands print them once on stdout, so that a user
// reading Bq/ml (or SUL) knows.
std::vector<std::string> unit_notes(const Scene& scene, const SceneVolumes& vols);
// Indices of the scene volumes the overview or a closeup uses.
std::vector<size_t> used_volumes(const Scene& scene);
// Index of the scene volume called `name`, -1 when there is none.
int scene_index(const Scene& s, const std::string& name);

}  // namespace closeup
