// NRRD volumes (.nrrd with attached data, .nhdr with a detached data file),
// read by a small reader of our own: every header field is checked before
// anything is allocated, and compressed data is inflated only up to the
// size the header implies, so a gzip/bzip2 bomb cannot make it allocate more.
//
// Supported (teem's format spec, NRRD0001-0005):
//   type        every integer type (8-64 bits, 64-bit read as double), float, double
//   encoding    raw, gzip/gz, bzip2/bz2, ascii/text/txt, hex
//   endian      little, big (required for multi-byte raw/gzip/bzip2/hex data)
//   dimension   2 or 3 spatial axes; further axes only with size 1 (a scalar
//               volume); a non-spatial axis ("none" direction or a kind such
//               as vector/RGB-color/time) of size > 1 is refused
//   space       right-anterior-superior (RAS), left-anterior-superior (LAS),
//               left-posterior-superior (LPS), their short names, and
//               scanner-xyz / 3D-right-handed / 3D-left-handed (no patient
//               frame: taken as RAS with a warning). Without "space" but with
//               "space dimension", coordinates are taken as RAS as written.
//   space directions / space origin (world = origin + sum index_a * dir_a),
//   else "spacings" (> 0; NaN = unknown = 1) and "axis mins" on the diagonal;
//   space units mm (default), cm, m, um
//   data file   one file, relative to the header's folder; line skip (lines
//               skipped before the data, before decompression) and byte skip
//               (bytes skipped after decompression; -1 for raw: the data is
//               the last bytes of the file)
// A 2D image becomes an nx x ny x 1 volume whose third axis is the unit
// normal of the first two times the smaller in-plane spacing.
// Errors are one line: "<file>: <field>: <why>".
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
