// NIfTI test files of any kind the loader must read or refuse: either
// version and byte order, any data type, sform only, qform only, both or
// neither. Written here with niftilib's header structs, apart from the
// product's writer (save_nifti), so that the loader is checked against
// headers it did not write itself.
#pragma once

#include <nifti2_io.h>
#include <zlib.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

#include <glm/glm.hpp>

#include "host/core/error.h"

namespace closeup {

// Everything a NIfTI header can say that the loader reads.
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

namespace nifti_writer_detail {

// Assigns with a cast to the field's own type (float in NIfTI-1, double in
// NIfTI-2); a macro because NIfTI-2's packed fields cannot bind to references.
#define CLOSEUP_PUT(field, value) ((field) = static_cast<std::remove_reference_t<decltype(field)>>(value))

template <class H>
void fill(H& h, const NiftiRawSpec& s, int nbyper) {
  CLOSEUP_PUT(h.dim[0], s.dims.size());
  for (int i = 1; i < 8; ++i) CLOSEUP_PUT(h.dim[i], i <= int(s.dims.size()) ? s.dims[size_t(i - 1)] : 1);
  for (int i = 0; i < 8; ++i) CLOSEUP_PUT(h.pixdim[i], s.pixdim[size_t(i)]);
  CLOSEUP_PUT(h.datatype, s.datatype);
  CLOSEUP_PUT(h.bitpix, 8 * nbyper);
  CLOSEUP_PUT(h.scl_slope, s.scl_slope);
  CLOSEUP_PUT(h.scl_inter, s.scl_inter);
  CLOSEUP_PUT(h.xyzt_units, s.xyzt_units);
  CLOSEUP_PUT(h.qform_code, s.qform_code);
  CLOSEUP_PUT(h.sform_code, s.sform_code);
  CLOSEUP_PUT(h.quatern_b, s.quatern_b);
  CLOSEUP_PUT(h.quatern_c, s.quatern_c);
  CLOSEUP_PUT(h.quatern_d, s.quatern_d);
  CLOSEUP_PUT(h.qoffset_x, s.qoffset.x);
  CLOSEUP_PUT(h.qoffset_y, s.qoffset.y);
  CLOSEUP_PUT(h.qoffset_z, s.qoffset.z);
  for (int c = 0; c < 4; ++c) {
    CLOSEUP_PUT(h.srow_x[c], s.sform[c][0]);
    CLOSEUP_PUT(h.srow_y[c], s.sform[c][1]);
    CLOSEUP_PUT(h.srow_z[c], s.sform[c][2]);
  }
  // The data follows the header and a 4-byte extension flag (all zero: no
  // extensions), at a multiple of 16 for both versions.
  CLOSEUP_PUT(h.vox_offset, sizeof h + 4);
  std::snprintf(h.descrip, sizeof h.descrip, "%s", s.descrip.c_str());
  std::snprintf(h.aux_file, sizeof h.aux_file, "%s", s.aux_file.c_str());
}
#undef CLOSEUP_PUT

// One version's header (H: nifti_1_header or nifti_2_header), swapped by
// `swap` for the other byte order, then the 4-byte extension flag.
template <class H>
std::vector<unsigned char> header_as(const NiftiRawSpec& s, int nbyper, const char* magic, size_t magic_size,
                                     void (*swap)(H*)) {
  H h;
  std::memset(&h, 0, sizeof h);
  h.sizeof_hdr = sizeof h;
  fill(h, s, nbyper);
  std::memcpy(h.magic, magic, magic_size);
  if (s.big_endian) swap(&h);
  std::vector<unsigned char> out(sizeof h + 4, 0);
  std::memcpy(out.data(), &h, sizeof h);
  return out;
}

inline std::vector<unsigned char> header(const NiftiRawSpec& s, int nbyper) {
  if (s.version == 1) return header_as<nifti_1_header>(s, nbyper, "n+1\0", 4, nifti_swap_as_nifti1);
  return header_as<nifti_2_header>(s, nbyper, "n+2\0\r\n\032\n", 8, nifti_swap_as_nifti2);
}

}  // namespace nifti_writer_detail

// Writes `spec` to `path` (gzip when it ends in ".gz"). NIfTI-1 stores the
// floating-point fields as float. Throws Error when the spec cannot be
// written (data size does not match dims, dims do not fit NIfTI-1's 16
// bits, unknown datatype, I/O failure).
inline void write_nifti_raw(const std::string& path, const NiftiRawSpec& s) {
  auto refuse = [&](const std::string& why) { throw Error(ErrorKind::Format, path, why); };
  if (s.version != 1 && s.version != 2) refuse("cannot write NIfTI version " + std::to_string(s.version));
  if (s.dims.empty() || s.dims.size() > 7) refuse("cannot write " + std::to_string(s.dims.size()) + " dimensions (1..7)");
  int nbyper = 0, swapsize = 0;
  nifti_datatype_sizes(s.datatype, &nbyper, &swapsize);
  if (nbyper == 0) refuse("cannot write unknown datatype " + std::to_string(s.datatype));
  size_t count = 1;
  for (int64_t n : s.dims) {
    if (n < 1 || (s.version == 1 && n > 32767))
      refuse("cannot write dimension " + std::to_string(n) + " in NIfTI-" + std::to_string(s.version));
    count *= size_t(n);
  }
  if (s.data.size() != count * size_t(nbyper))
    refuse("data holds " + std::to_string(s.data.size()) + " bytes, dims need " + std::to_string(count * size_t(nbyper)));
  if (s.descrip.size() > 79) refuse("descrip is longer than 79 characters");
  if (s.aux_file.size() > 23) refuse("aux_file is longer than 23 characters");
  const std::vector<unsigned char> head = nifti_writer_detail::header(s, nbyper);
  std::vector<uint8_t> data = s.data;
  if (s.big_endian && swapsize > 1) nifti_swap_Nbytes(int64_t(data.size() / size_t(swapsize)), swapsize, data.data());
  const bool gz = path.size() >= 3 && path.compare(path.size() - 3, 3, ".gz") == 0;
  gzFile f = gzopen(path.c_str(), gz ? "wb6" : "wbT");  // "T": a plain file through the same calls
  if (!f) throw Error(ErrorKind::File, path, "cannot create the file");
  const bool ok = gzwrite(f, head.data(), unsigned(head.size())) == int(head.size()) &&
                  (data.empty() || gzwrite(f, data.data(), unsigned(data.size())) == int(data.size()));
  if (gzclose(f) != Z_OK || !ok) throw Error(ErrorKind::File, path, "write failed");
}

}  // namespace closeup
