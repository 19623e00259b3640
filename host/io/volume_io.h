// Loading a volume by what its path names (DICOM folder, NRRD, NIfTI), and
// the host-side memory limit every loader checks before it allocates.
#pragma once

#include <cstddef>
#include <optional>
#include <string>

#include <glm/glm.hpp>

#include "host/core/volume.h"

namespace closeup {

// Picks the loader by path:
//   DIR or DIR#SeriesInstanceUID      -> load_dicom_series (a folder of DICOM files)
//   FILE.dcm, or a file with "DICM" at byte 128 -> load_dicom_series (one file)
//   FILE.nrrd, FILE.nhdr              -> load_nrrd
//   FILE.nii, FILE.nii.gz             -> load_nifti
// A path that does not exist: Error "SPEC: no such file or directory".
// `modality`, when given, overrides the one the file says (NRRD says none).
Volume load_volume(const std::string& spec, const std::string& name,
                   std::optional<Modality> modality = {});

// Bytes a loader needs to build a volume of `dims` from a source with
// `source_bytes_per_voxel` bytes per voxel: the decoded source array, the
// 16-bit stored copy and the brick grid, which live at the same time.
double volume_bytes_needed(glm::ivec3 dims, double source_bytes_per_voxel);

// Throws Error "<what>: a 512x512x9000 volume needs 7.0 GiB of memory, more
// than the limit of 4.0 GiB" when volume_bytes_needed exceeds the limit.
// Called by every loader before it allocates voxel memory; `dims` may be
// anything a header claims (each component >= 1 is checked here too).
void check_volume_memory(const std::string& what, glm::ivec3 dims, double source_bytes_per_voxel);

// The limit: by default 3/4 of the machine's physical memory. Fuzzers and
// tests lower it; 0 restores the default.
size_t volume_memory_limit();
void set_volume_memory_limit(size_t bytes);

}  // namespace closeup
