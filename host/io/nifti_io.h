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

#include <optional>
#include <string>
#include <string_view>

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

}  // namespace closeup
