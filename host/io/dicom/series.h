// DICOM series (CT, PET, MR; one single-frame image per file): grouping
// files into series, ordering their slices, the geometry and the units (SUV).
// The parts: host/io/dicom/data_set.h (our parser of each file's data set),
// host/io/dicom/pixel_data.h (pixels, GDCM for compressed ones).
//
// A folder (searched recursively, at most 8 levels and 100000 files) may hold
// several series; each is named by its SeriesInstanceUID, and `DIR#UID` picks
// one. Files that are not DICOM images (DICOMDIR, reports, readmes) are
// skipped. Within a series:
//
// - All slices must share Rows/Columns, ImageOrientationPatient (1e-4),
//   PixelSpacing (relative 1e-4), BitsAllocated and one sample per pixel;
//   otherwise Error ("mixed sizes/orientations" naming a file of each).
// - Slices are sorted by their position along the slice normal
//   n = row direction x column direction (the order of the files and their
//   InstanceNumbers do not matter); two slices at one position are an Error
//   (several echoes/time points in one series).
// - The slice spacing comes from the positions, not SliceThickness: the mean
//   step (last - first) / (slices - 1). Steps that differ from the mean by
//   more than max(0.01 mm, 1% of it) are reported as uneven (warning) and the
//   mean is used, so the first and last slices stay where they are and the
//   others are off by at most the reported deviation.
// - A gap wider than 1.5x the median step is reported as missing slices
//   (warning naming the files on either side). When every gap is within 0.2
//   of a whole number of median steps, the missing slices are inserted,
//   filled with the series minimum (a MIP ignores them), and every slice
//   keeps its position; otherwise the mean spacing is used as above.
// - Gantry tilt (the step between slices is not along n, by more than 0.05
//   degrees) is reported (warning) and kept: the third affine column is the
//   mean step vector itself, so every slice stays at its DICOM position (a
//   sheared affine). Slices whose in-plane positions stray from that line by
//   more than half a pixel are an Error.
// - index_to_world (RAS): columns row direction * column spacing (PixelSpacing[1]),
//   column direction * row spacing (PixelSpacing[0]), the slice step, and the
//   first slice's ImagePositionPatient; all converted LPS -> RAS (negate x, y).
//   A single slice uses SpacingBetweenSlices, else SliceThickness, else the
//   smaller pixel spacing, for its third axis.
// - Files are parsed by our own reader (explicit/implicit VR, little/big
//   endian, deflated data sets, files without meta): every length is checked
//   against the bytes that remain and sequences nest at most 32 deep, because
//   the Debian GDCM is built with assertions and its fallback parsers abort
//   or allocate what a broken header claims. GDCM decodes the compressed
//   pixel data (RLE, JPEG, JPEG-LS, JPEG 2000) from a bitmap built from the
//   checked header (Image::GetBuffer). BitsStored/HighBit are honoured;
//   RescaleSlope/Intercept are applied per slice. Units: CT "HU"; PET as
//   host/io/suv.h derives them (vendor scale factors and per-slice decay
//   folded into each slice's rescale), with suv_factor when the SUV rules
//   are met (otherwise the reason, naming the tag, in suv_problem) and the
//   patient's weight, size and sex; MR and others "" (as stored). Colour, palette and multi-frame images are refused.
// - Memory is checked (host/io/volume_io.h) before any pixel data is decoded.
// Errors are one line: "<file or folder>: <tag or what>: <why>".
#pragma once

#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "host/io/suv.h"
#include "host/core/volume.h"

namespace closeup {

struct SeriesInfo {
  std::string uid;          // SeriesInstanceUID
  std::string modality;     // Modality tag as written ("CT", "PT", "MR", ...)
  std::string description;  // SeriesDescription
  std::string folder;       // folder of its first file
  int files = 0;            // number of image files
  glm::ivec3 dims{0};       // columns, rows, files
  // What its values will be in once loaded and shown: "HU", "SUVbw" (PET
  // with an SUV factor: the scene shows it in SUV), "Bq/ml (no SUV: <why>)",
  // "" (as stored).
  std::string units;
  SuvDerivation suv;        // a PET's: how its SUV is derived
};

// Every image series below `dir`, sorted by folder, then description, then uid.
std::vector<SeriesInfo> list_series(const std::string& dir);

// A table for `closeup series DIR`: one line per series with the DIR#UID
// spec to pass to --volume; for a PET, how its SUV is derived: the units and
// method, the decay mode, the decay reference time and the tag it came
// from, the injection, the factor, whether SUL and SUVbsa are available, and
// any plausibility warning.
std::string format_series_table(const std::string& dir, const std::vector<SeriesInfo>& series);

// `spec` is a folder holding one series, `DIR#SeriesInstanceUID`, or one
// DICOM file (a one-slice volume).
Volume load_dicom_series(const std::string& spec, const std::string& name);

// The same for files held in memory (fuzzing): every file of `files` is
// parsed; `series_uid` picks a series (empty: the only one). `source` names
// the set in messages, file i is "source[i]".
Volume load_dicom_memory(const std::vector<std::string>& files, const std::string& series_uid,
                         const std::string& source, const std::string& name);

// What the assembly needs of one slice's header (exposed for tests and the
// assembly fuzzer; the loader fills it from each file).
struct SliceHeader {
  std::string source;                     // file name for messages
  std::string series_uid, modality, description;
  int rows = 0, columns = 0, frames = 1;
  int bits_allocated = 0, samples_per_pixel = 1;
  bool has_position = false, has_orientation = false, has_spacing = false;
  glm::dvec3 position{0.0};               // ImagePositionPatient, LPS mm
  glm::dvec3 row_dir{1, 0, 0};            // IOP[0..2]: along a row (increasing column index i)
  glm::dvec3 col_dir{0, 1, 0};            // IOP[3..5]: along a column (increasing row index j)
  glm::dvec2 pixel_spacing{1.0};          // PixelSpacing: (between rows, between columns)
  double slice_thickness = 0.0, spacing_between_slices = 0.0;
  double slope = 1.0, intercept = 0.0;
  PetTags pet;                            // acquisition date/time: this slice's
};

struct SeriesGeometry {
  std::vector<size_t> order;              // indices into the slices, sorted along the normal
  std::vector<size_t> slot;               // z index of each sorted slice (gaps left for missing ones)
  int nz = 0;                             // slices in the volume, missing ones included
  glm::dmat4 index_to_world{1.0};         // RAS
  double spacing = 0.0;                   // mean slice spacing along the normal (mm)
};

// Checks and sorts the slices of one series and builds its affine, as
// described above; warnings go to closeup::warn. Throws Error.
SeriesGeometry assemble_series(const std::vector<SliceHeader>& slices, const std::string& source);

}  // namespace closeup
