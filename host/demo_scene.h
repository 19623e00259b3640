// The paper's Figure-1 scene on the built-in phantom: the demo, the image
// regression test and the benchmarks share it.
#pragma once

#include <string>

#include "host/phantom.h"
#include "host/scene.h"

namespace closeup {

// A PET MIP overview with closeups on the three tumours (3D ghosting on the
// throat, a 2D fused axial slice on the chest, 3D PET-modulated CT on the
// abdomen), a 3D PET MIP on the spot beside the bladder and a coronal MR
// slice; `ct`, `pet`, `mr` are the volume paths written into the scene.
Scene figure1_scene(const Phantom& ph, const std::string& ct, const std::string& pet, const std::string& mr);

}  // namespace closeup
