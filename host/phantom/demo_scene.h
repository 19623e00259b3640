// The paper's Figure-1 scene on the built-in phantom: the demo, the image
// regression test and the benchmarks share it.
#pragma once

#include <string>

#include <glm/glm.hpp>

#include "host/phantom/phantom.h"
#include "host/scene/scene.h"

namespace closeup {

struct PhantomFiles {
  std::string ct, pet, mr, mr_transform;  // absolute paths
};

// The rigid misregistration the written MRI carries (a scanner-to-scanner
// offset: 4 degrees about x, 2 about z, shifted (6, -5, 9) mm), undone by
// the transform file written next to it.
glm::dmat4 phantom_mr_misregistration();

// Writes the phantom into `dir` as NIfTI (ct, pet, mr; ".nii.gz" when
// compress) and the MRI's registration as an ITK transform (mr_to_ct.tfm):
// the MRI file's own affine is misregistered, and loading it with its
// transform lines it up with the CT and PET again.
PhantomFiles write_phantom_files(const Phantom& ph, const std::string& dir, bool compress);

// A PET MIP overview with closeups on the three tumours and the spot beside
// the bladder, each 3D closeup in its anatomical context (CT ghosting on the
// throat, the chest and the bladder, PET-modulated CT on the abdomen), a 3D
// PET MIP on the bladder spot, 2D slices in lung and soft-tissue windows
// and a coronal MR slice; `files` are the volume paths written into the
// scene.
Scene figure1_scene(const Phantom& ph, const PhantomFiles& files);

}  // namespace closeup
