// The display stage of a frame (docs/design.md "One frame"): how every
// volume is shown in every view (window, LUTs, transfer function,
// shading), resolved from the volumes' styles, the closeups' own display
// overrides and the data, before any pass casts. Its key covers all of
// those inputs, so a frame that changed none of them resolves nothing; the
// windows derived from the data (percentiles of a volume, of the overview
// MIP or of a closeup's region) are computed once.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "host/core/volume.h"
#include "host/frame/scene_volumes.h"
#include "host/scene/display.h"
#include "host/scene/scene.h"
#include "kernels/shared/params.h"

namespace closeup {

// How scene volume `style` is shown, with data-derived defaults.
ShownVolume shown_volume(const VolumeStyle& style, const Volume& v);

// The overview's window: its own (numbers or a fixed preset); else for a
// PET the PET's window (`reference_shown`: a fixed SUV scale); else, and for
// "auto", the 1st to 99.5th percentile of the MIP's own values (display.h
// axis_mip along `forward`).
glm::dvec2 overview_window(const Scene& scene, const SceneVolumes& vols, const ShownVolume& reference_shown,
                           const glm::dvec3& forward);

// Gives each closeup that shows a volume its own way (Closeup::display, or
// a window "auto" that comes from the closeup's own region) a style of its
// own: appended to `shown` (one per device volume on entry), with the
// closeup's CuCloseup::styles slot pointing at it (and, with no iso value
// of its own, its iso value from the primary volume's window). Reads
// `cus`' volumes and volume_count. `scene_of_device[d]` is the scene index
// of device volume d; `closeups` are in the order of `cus`.
void apply_closeup_displays(const Scene& scene, const SceneVolumes& vols, const std::vector<Closeup>& closeups,
                            const std::vector<size_t>& scene_of_device, std::vector<ShownVolume>& shown,
                            std::vector<CuCloseup>& cus);

// What the display stage resolved, and the key of its inputs.
struct Displays {
  std::string key;                 // displays_key of the inputs below
  std::vector<glm::dvec2> data_windows;  // per device volume: data_window (all its voxels)
  int data_windows_generation = -1;      // the device set they were computed for
  // Per device volume how it is shown, then the closeups' own styles.
  std::vector<ShownVolume> shown;
  // Per closeup: its volume slots' entries in `shown` (CuCloseup::styles),
  // and its iso value where its own window sets it (NaN: none).
  std::vector<cu_int4> styles;
  std::vector<float> iso_values;
  glm::dvec2 overview_window{0, 1};  // what the overview is coloured with
  Lut overview_lut = Lut::Gray;
};

// The device set the displays are resolved for: the scene index of each
// device volume, the volumes themselves, and a generation that changes
// whenever that set is made again.
struct DisplayVolumes {
  std::vector<size_t> scene_of_device;
  std::vector<const Volume*> volumes;
  int generation = 0;
};

// The key of every input of resolve_displays: the device set's
// generation, the used volumes' styles, the overview's window settings and
// the index axis nearest its view (the MIP an "auto" window comes from), and
// per closeup its volumes, display overrides, iso value and volume domain.
std::string displays_key(const Scene& scene, const DisplayVolumes& dv, int overview_axis);

// Resolves `d` for the scene (`forward`: the overview camera's view
// direction); returns false and changes nothing where its key is unchanged.
bool resolve_displays(const Scene& scene, const SceneVolumes& vols, const DisplayVolumes& dv,
                      const glm::dvec3& forward, Displays& d);

}  // namespace closeup
