// NRRD volumes (.nrrd with attached data, .nhdr with a detached data file),
// read by teem's nrrd library in two passes: the header alone first, checked
// (sizes, spatial axes, geometry, and the memory the data needs against
// volume_memory_limit) before anything is allocated, then the data, which
// teem reads into an array of exactly the header's size, so a gzip/bzip2
// bomb cannot make it allocate more. teem prints nothing; its messages
// (biff) become our one line.
//
// Supported (teem's format spec, NRRD0001-0005):
//   type        every integer type (8-64 bits, 64-bit read as double), float, double
//   encoding    raw, gzip, bzip2, ascii, hex (whatever teem reads)
//   dimension   2 or 3 spatial axes; further axes only with size 1 (a scalar
//               volume); a non-spatial axis ("none" direction or a kind such
//               as vector/RGB-color/time) of size > 1 is refused
//   space       right-anterior-superior (RAS), left-anterior-superior (LAS:
//               x negated), left-posterior-superior (DICOM's LPS: x and y
//               negated), and scanner-xyz / 3D-right-handed / 3D-left-handed
//               (no patient frame: taken as RAS with a warning); spaces with
//               time are refused. Without "space" (with or without "space
//               dimension") coordinates are taken as RAS as written.
//   space directions / space origin (world = origin + sum index_a * dir_a;
//   the origin is the first sample whatever the centering), else "spacings"
//   (> 0; NaN = unknown = 1) and "axis mins" on the diagonal, where a
//   cell-centred axis ("centers: cell") starts half a spacing before its
//   first sample; space units mm (default), cm, m, um
//   data file   one file, relative to the header's folder; line skip, byte skip
// A 2D image becomes an nx x ny x 1 volume whose third axis is the unit
// normal of the first two times the smaller in-plane spacing.
// Errors are one line: "<file>: <field>: <why>". Where teem accepts what the
// format forbids or silently misreads it (data that is not gzip under
// "encoding: gzip", an ascii value outside its type, a size past 2^64), we
// check before teem reads.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "host/core/volume.h"

namespace closeup {

// Reads a .nrrd or .nhdr file. Modality: `modality` if given, else Other
// (NRRD has no modality field).
Volume load_nrrd(const std::string& path, const std::string& name, std::optional<Modality> modality = {});

// Parses a whole NRRD file held in memory: header plus attached data, or a
// detached header whose "data file" resolves against `base_dir`. An empty
// base_dir refuses detached data (fuzzing uses this: no filesystem access).
// `source` names the file in messages.
Volume parse_nrrd(std::string_view bytes, const std::string& source, const std::string& name,
                  const std::string& base_dir, std::optional<Modality> modality = {});

}  // namespace closeup
