// NIfTI-1 and NIfTI-2 volumes (.nii, .nii.gz) in and out.
//
// The loader parses and validates the 348/540-byte header itself before
// anything is allocated (niftilib trusts headers and prints to stderr), reads
// exactly the header-derived number of data bytes through zlib (a gzip bomb
// cannot make it read or allocate more), and hands the raw values to
// make_volume. niftilib supplies the header structs, the constants, the
// byte-swapping of headers and the quaternion <-> matrix conversions, so the
// qform and sform follow the NIfTI standard exactly.
#pragma once

#include <array>
#include <cstdint>
#include <glm/glm.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "host/core/volume.h"

namespace closeup {

// Reads a NIfTI-1 or NIfTI-2 file, plain or gzip-compressed, either byte
// order. index_to_world is the sform when sform_code > 0, else the qform when
// qform_code > 0, else diag(pixdim) with a warning; spatial units (metres,
// microns) are converted to mm. scl_slope/scl_inter are applied (slope 0: no
// scaling). Of a 4D+ file only the first volume is read (with a warning).
// Modality: `modality` if given, else the `closeup:modality=..` tag in
// descrip (see save_nifti), else Other; units and suv_factor come from that
// tag, the patient's weight, size and sex (SUL, SUVbsa) from the
// `kg=..;m=..;sex=..` tag in aux_file. Every failure throws Error with one line: "<path>: <reason>".
Volume load_nifti(const std::string& path, const std::string& name,
                  std::optional<Modality> modality = {});

// The same for a file's bytes held in memory (plain, or gzip when they start
// with its magic); `source` names them in messages. The fuzzer's way in: no
// file on disk.
Volume load_nifti_memory(std::string_view bytes, const std::string& source, const std::string& name,
                         std::optional<Modality> modality = {});

// Writes v as NIfTI-2 (double-precision affine and scaling, so a round trip
// through load_nifti is exact): the stored values as DT_UINT16 with
// scl_slope = value_scale and scl_inter = value_offset, sform and qform both
// from index_to_world (qform_code 0 when the affine has shear and no
// quaternion can represent it), xyzt_units mm, and descrip
// "closeup:modality=PT;units=Bq/ml;suvbw=0.000202"; a PET's known patient
// figures go to aux_file as "kg=72;m=1.78;sex=M" (descrip has no room for
// them, and without them a PET reads in SUVbw, not SUL). `registration` is not
// written. A path ending in ".gz" is compressed. Written to a temporary file
// in the same folder, then renamed over `path`.
void save_nifti(const Volume& v, const std::string& path);

// Everything a NIfTI header can say that the loader reads, for writing test
// files of any data type, either version and byte order, with sform only,
// qform only, both or neither.
struct NiftiRawSpec {
  int version = 1;            // 1: NIfTI-1 (348-byte header), 2: NIfTI-2 (540)
  bool big_endian = false;    // byte-swap header and data (non-native order)
  int datatype = 512;         // NIfTI DT_* code (DT_UINT16 by default)
  std::vector<int64_t> dims;  // dim[1..dim[0]]: 1 to 7 entries
  // Voxel bytes in native byte order, x fastest; exactly
  // product(dims) * bytes per voxel of `datatype`.
  std::vector<uint8_t> data;
  std::array<double, 8> pixdim{1, 1, 1, 1, 1, 1, 1, 1};  // pixdim[0] is qfac (+1 or -1)
  int xyzt_units = 2;                                    // NIFTI_UNITS_MM
  double scl_slope = 0.0;                                // 0: no scaling
  double scl_inter = 0.0;
  int qform_code = 0;  // > 0: the quaternion below is written as the qform
  double quatern_b = 0.0, quatern_c = 0.0, quatern_d = 0.0;
  glm::dvec3 qoffset{0.0};  // qoffset_x, y, z
  int sform_code = 0;       // > 0: srow_x/y/z are the first three rows of `sform`
  glm::dmat4 sform{1.0};    // glm: [col][row]
  std::string descrip;      // at most 79 characters
  std::string aux_file;     // at most 23 characters

  template <class T>
  void set_voxels(const std::vector<T>& values) {
    const auto* bytes = reinterpret_cast<const uint8_t*>(values.data());
    data.assign(bytes, bytes + values.size() * sizeof(T));
  }
};

// Writes `spec` to `path` (gzip when it ends in ".gz") through a temporary
// file and a rename. NIfTI-1 stores the floating-point fields as float.
// Throws Error when the spec cannot be written (data size does not match
// dims, dims do not fit NIfTI-1's 16 bits, unknown datatype, I/O failure).
void write_nifti_raw(const std::string& path, const NiftiRawSpec& spec);

}  // namespace closeup
