// The NRRD reader's teem driver: teem reads the header, then the data; what
// teem 1.12 would misread is refused before it sees the bytes
// (nrrd_teem_guards.h) and its messages become ours (nrrd_teem_messages.h).
#include "host/io/nrrd_io.h"

#include <teem/nrrd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <mutex>
#include <sstream>
#include <vector>

#include "host/core/error.h"
#include "host/io/file_io.h"
#include "host/io/nrrd_teem_guards.h"
#include "host/io/nrrd_teem_messages.h"
#include "host/io/volume_io.h"

namespace closeup {

namespace fs = std::filesystem;

namespace {

std::string snippet(const std::string& s, size_t n = 40) { return printable_snippet(s, n); }

// teem keeps its error messages in biff, a process-wide table, and has other
// global state: one read at a time.
std::mutex& teem_mutex() {
  static std::mutex m;
  return m;
}

// teem's Nrrd and its reading state, freed together.
struct TeemNrrd {
  Nrrd* nrrd = nrrdNew();
  NrrdIoState* nio = nrrdIoStateNew();
  TeemNrrd(const std::string& dir, bool header_only) {
    nrrdIoStateSet(nio, nrrdIoStateSkipData, header_only ? AIR_TRUE : AIR_FALSE);
    // Detached data files resolve against the header's folder.
    if (!dir.empty()) nio->path = airStrdup(dir.c_str());
  }
  ~TeemNrrd() {
    nrrdNuke(nrrd);
    nrrdIoStateNix(nio);
  }
  TeemNrrd(const TeemNrrd&) = delete;
  TeemNrrd& operator=(const TeemNrrd&) = delete;
};

// Reads `bytes` with teem, through a FILE over memory so that files and
// fuzzer input take the same path. Returns the offset where attached data
// starts (where teem stopped reading the header). `need`: the data's bytes,
// for messages.
long teem_read(std::string_view bytes, TeemNrrd& t, const std::string& source, size_t need = 0) {
  FILE* f = fmemopen(const_cast<char*>(bytes.data()), bytes.size(), "rb");
  if (!f) fail(ErrorKind::Other, source, "cannot open it in memory");
  const int bad = nrrdRead(t.nrrd, f, t.nio);
  const long end = std::ftell(f);
  std::fclose(f);
  if (bad) teem::fail_from_biff(source, need);
  return end;
}

size_t type_size(int type) {
  switch (type) {
    case nrrdTypeChar: case nrrdTypeUChar: return 1;
    case nrrdTypeShort: case nrrdTypeUShort: return 2;
    case nrrdTypeInt: case nrrdTypeUInt: case nrrdTypeFloat: return 4;
    case nrrdTypeLLong: case nrrdTypeULLong: case nrrdTypeDouble: return 8;
    default: return 0;
  }
}

// Frame conversion to RAS+ (docs/design.md): the sign of x and y in the file's
// space; DICOM's LPS negates both, Analyze's LAS only x.
glm::dvec3 frame_signs(const Nrrd* n, const std::string& source) {
  switch (n->space) {
    case nrrdSpaceUnknown:  // no "space" field: coordinates taken as RAS, as written
    case nrrdSpaceRightAnteriorSuperior: return {1, 1, 1};
    case nrrdSpaceLeftAnteriorSuperior: return {-1, 1, 1};
    case nrrdSpaceLeftPosteriorSuperior: return {-1, -1, 1};
    case nrrdSpaceScannerXYZ:
    case nrrdSpace3DRightHanded:
    case nrrdSpace3DLeftHanded:
      warn(source + ": space '" + airEnumStr(nrrdSpace, n->space) + "' has no patient orientation; taken as RAS");
      return {1, 1, 1};
    case nrrdSpaceRightAnteriorSuperiorTime:
    case nrrdSpaceLeftAnteriorSuperiorTime:
    case nrrdSpaceLeftPosteriorSuperiorTime:
    case nrrdSpaceScannerXYZTime:
    case nrrdSpace3DRightHandedTime:
    case nrrdSpace3DLeftHandedTime:
      fail(ErrorKind::Format, source + ": space",
           std::string("'") + airEnumStr(nrrdSpace, n->space) + "' has a time axis; only 3D spaces are supported");
    default:
      fail(ErrorKind::Format, source + ": space",
           std::string("'") + airEnumStr(nrrdSpace, n->space) + "' is not a 3D patient space");
  }
}

// "space units": one per space axis, all the same; millimetres by default.
double units_to_mm(const Nrrd* n, const std::string& source) {
  double scale = 0.0;
  for (unsigned c = 0; c < n->spaceDim; ++c) {
    if (!n->spaceUnits[c]) continue;
    std::string u = n->spaceUnits[c];
    for (char& ch : u) ch = char(std::tolower((unsigned char)ch));
    double s;
    if (u == "mm" || u == "millimeter" || u == "millimeters" || u.empty() || u == "???") s = 1.0;
    else if (u == "cm") s = 10.0;
    else if (u == "m" || u == "meter" || u == "meters") s = 1000.0;
    else if (u == "um" || u == "micron" || u == "microns") s = 0.001;
    else
      fail(ErrorKind::Format, source + ": space units", "unknown unit '" + snippet(n->spaceUnits[c], 20) + "'");
    if (scale != 0.0 && s != scale) fail(ErrorKind::Format, source + ": space units", "axes have different units");
    scale = s;
  }
  return scale == 0.0 ? 1.0 : scale;
}

bool has_direction(const NrrdAxisInfo& a) { return !std::isnan(a.spaceDirection[0]); }

// The axes that map to space, in order: those with a space direction, else
// those whose kind is spatial (domain, space or unknown).
std::vector<unsigned> spatial_axes(const Nrrd* n, bool has_dirs) {
  std::vector<unsigned> spatial;
  for (unsigned a = 0; a < n->dim; ++a) {
    const NrrdAxisInfo& ax = n->axis[a];
    if (has_dirs ? has_direction(ax)
                 : (ax.kind == nrrdKindUnknown || ax.kind == nrrdKindDomain || ax.kind == nrrdKindSpace))
      spatial.push_back(a);
  }
  // Drop surplus size-1 axes from the end: a 1 x nx x ny x nz scalar file.
  for (int a = int(spatial.size()) - 1; !has_dirs && spatial.size() > 3 && a >= 0; --a)
    if (n->axis[spatial[a]].size == 1) spatial.erase(spatial.begin() + a);
  return spatial;
}

// index_to_world of the spatial axes, in RAS+ mm (see nrrd_io.h).
glm::dmat4 geometry(const Nrrd* n, const std::vector<unsigned>& spatial, bool has_dirs, const std::string& source) {
  const glm::dvec3 signs = frame_signs(n, source);
  const double mm = units_to_mm(n, source);
  glm::dvec3 cols[3] = {glm::dvec3(0.0), glm::dvec3(0.0), glm::dvec3(0.0)};
  glm::dvec3 origin(0.0);
  const unsigned sd = std::min(n->spaceDim, 3u);
  if (has_dirs) {
    for (size_t s = 0; s < spatial.size(); ++s)
      for (unsigned c = 0; c < sd; ++c) cols[s][int(c)] = n->axis[spatial[s]].spaceDirection[c] * mm * signs[int(c)];
  } else {
    for (size_t s = 0; s < spatial.size(); ++s) {
      const NrrdAxisInfo& ax = n->axis[spatial[s]];
      double sp = ax.spacing;
      if (std::isnan(sp)) sp = 1.0;  // NaN: spacing unknown
      else if (!(sp > 0.0) || !std::isfinite(sp))
        fail(ErrorKind::Format, source + ": spacings",
             "axis " + std::to_string(spatial[s]) + " spacing " + std::to_string(sp) + " must be > 0");
      cols[s][int(s)] = sp * mm * signs[int(s)];
      // "axis mins" is where the axis starts: on a cell-centred axis that is
      // the edge of the first cell, half a spacing before its sample.
      if (std::isfinite(ax.min))
        origin[int(s)] = (ax.min + (ax.center == nrrdCenterCell ? 0.5 * sp : 0.0)) * mm * signs[int(s)];
    }
  }
  if (n->spaceDim > 0 && !std::isnan(n->spaceOrigin[0])) {
    origin = glm::dvec3(0.0);
    for (unsigned c = 0; c < sd; ++c) origin[int(c)] = n->spaceOrigin[c] * mm * signs[int(c)];
  }
  for (size_t s = 0; s < spatial.size(); ++s) {
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(cols[s][c]))
        fail(ErrorKind::Format, source + ": space directions", "axis " + std::to_string(spatial[s]) + " is not finite");
    if (glm::length(cols[s]) <= 0.0)
      fail(ErrorKind::Format, source + ": space directions",
           "axis " + std::to_string(spatial[s]) + " has zero spacing");
  }
  for (int c = 0; c < 3; ++c)
    if (!std::isfinite(origin[c])) fail(ErrorKind::Format, source + ": space origin", "is not finite");
  if (spatial.size() == 2) {
    // A 2D image: the third axis is the unit normal times the smaller spacing.
    const glm::dvec3 nrm = glm::cross(cols[0], cols[1]);
    const double ln = glm::length(nrm);
    if (!(ln > 1e-12 * glm::length(cols[0]) * glm::length(cols[1])))
      fail(ErrorKind::Format, source + ": space directions", "the two axes are parallel");
    cols[2] = nrm / ln * std::min(glm::length(cols[0]), glm::length(cols[1]));
  }
  glm::dmat4 m(1.0);
  for (int c = 0; c < 3; ++c) m[c] = glm::dvec4(cols[c], 0.0);
  m[3] = glm::dvec4(origin, 1.0);
  return m;
}

template <class T>
Volume build(const std::string& name, Modality mod, glm::ivec3 dims, const glm::dmat4& m, const void* data) {
  return make_volume<T>(name, mod, dims, m, static_cast<const T*>(data));
}

// make_volume has no 64-bit integer storage: values that all fit in 32 bits
// go through int32 (stored exactly), others through double (exact to 2^53,
// then quantised like any wide range).
template <class T>
Volume build64(const std::string& name, Modality mod, glm::ivec3 dims, const glm::dmat4& m, const void* data) {
  const T* p = static_cast<const T*>(data);
  const size_t n = size_t(dims.x) * size_t(dims.y) * size_t(dims.z);
  const bool fits = std::all_of(p, p + n, [](T x) {
    return double(x) >= double(std::numeric_limits<int32_t>::min()) &&
           double(x) <= double(std::numeric_limits<int32_t>::max());
  });
  if (fits) {
    std::vector<int32_t> narrow(p, p + n);
    return make_volume<int32_t>(name, mod, dims, m, narrow.data());
  }
  std::vector<double> wide(p, p + n);
  return make_volume<double>(name, mod, dims, m, wide.data());
}

}  // namespace

Volume parse_nrrd(std::string_view bytes, const std::string& source, const std::string& name,
                  const std::string& base_dir, std::optional<Modality> modality) {
  std::string terminated;
  bytes = teem::check_header(bytes, source, terminated);
  std::lock_guard<std::mutex> lock(teem_mutex());
  nrrdStateVerboseIO = 0;  // teem's progress notes would go to stderr

  // The header alone first: nothing is allocated for the data yet.
  TeemNrrd head(base_dir, true);
  const long data_offset = teem_read(bytes, head, source);
  const Nrrd* n = head.nrrd;
  const NrrdIoState* nio = head.nio;
  const size_t tsize = type_size(n->type);
  if (tsize == 0)
    fail(ErrorKind::Format, source + ": type",
         std::string("unsupported data type '") + airEnumStr(nrrdType, n->type) + "'");
  for (unsigned a = 0; a < n->dim; ++a)
    if (n->axis[a].size > size_t(std::numeric_limits<int32_t>::max()))
      fail(ErrorKind::Format, source + ": sizes", "size " + std::to_string(n->axis[a].size) + " is too large");

  // Space and the spatial axes.
  bool has_dirs = false;
  for (unsigned a = 0; a < n->dim && n->spaceDim > 0; ++a) has_dirs = has_dirs || has_direction(n->axis[a]);
  if (n->spaceDim != 0 && n->spaceDim != 2 && n->spaceDim != 3)
    fail(ErrorKind::Format, source + ": space dimension", std::to_string(n->spaceDim) + " is not 2 or 3");
  const std::vector<unsigned> spatial = spatial_axes(n, has_dirs);
  for (unsigned a = 0; a < n->dim; ++a)
    if (std::find(spatial.begin(), spatial.end(), a) == spatial.end() && n->axis[a].size != 1)
      fail(ErrorKind::Format, source + ": sizes",
           "axis " + std::to_string(a) + " is not spatial and has size " + std::to_string(n->axis[a].size) +
               " (vector, colour or time data): only scalar volumes are supported");
  if (spatial.size() > 3)
    fail(ErrorKind::Format, source + ": sizes",
         std::to_string(spatial.size()) +
             " axes of size > 1: only scalar 2D and 3D volumes are supported (vector, colour or time data?)");
  if (spatial.size() < 2) fail(ErrorKind::Format, source + ": dimension", "a 1D array is not a volume");
  glm::ivec3 dims(1);
  for (size_t s = 0; s < spatial.size(); ++s) dims[int(s)] = int(n->axis[spatial[s]].size);
  const glm::dmat4 m = geometry(n, spatial, has_dirs, source);
  validate_geometry(source + ": space directions", dims, m);

  // Memory: the data as read, the decoded copy and the 16-bit volume.
  check_volume_memory(source, dims, 2.0 * double(tsize));

  // Where the data is.
  std::string detached;
  std::string_view data;
  const unsigned files = nio->dataFNArr ? nio->dataFNArr->len : 0;
  if (files > 0 || nio->dataFNFormat) {
    if (files != 1 || nio->dataFNFormat)
      fail(ErrorKind::Format, source + ": data file", "lists of data files are not supported");
    if (base_dir.empty()) fail(ErrorKind::Format, source + ": data file", "detached data is not allowed here");
    fs::path p(nio->dataFN[0]);
    if (p.is_relative()) p = fs::path(base_dir) / p;
    detached = read_file(p.string(), volume_memory_limit(), "data file");
    data = detached;
  } else {
    const bool blank_line = bytes.find("\n\n") != std::string_view::npos || bytes.find("\n\r\n") != std::string_view::npos;
    if (!blank_line)
      fail(ErrorKind::Format, source + ": data", "no blank line ends the header and no data file is named");
    data = bytes.substr(std::min(bytes.size(), size_t(std::max(0L, data_offset))));
  }
  if (nio->encoding == nrrdEncodingGzip) teem::check_gzip_magic(data, nio, source);
  if (nio->encoding == nrrdEncodingAscii) teem::check_ascii_range(data, nio, n->type, source);
  detached.clear();
  detached.shrink_to_fit();

  // Then the data, read by teem into an array it allocates for the header's size.
  TeemNrrd full(base_dir, false);
  teem_read(bytes, full, source, size_t(dims.x) * dims.y * dims.z * tsize);
  if (!full.nrrd->data || nrrdElementNumber(full.nrrd) != size_t(dims.x) * dims.y * dims.z)
    fail(ErrorKind::Format, source + ": data", "teem read no data");

  const Modality mod = modality.value_or(Modality::Other);
  const void* d = full.nrrd->data;
  switch (full.nrrd->type) {
    case nrrdTypeChar: return build<int8_t>(name, mod, dims, m, d);
    case nrrdTypeUChar: return build<uint8_t>(name, mod, dims, m, d);
    case nrrdTypeShort: return build<int16_t>(name, mod, dims, m, d);
    case nrrdTypeUShort: return build<uint16_t>(name, mod, dims, m, d);
    case nrrdTypeInt: return build<int32_t>(name, mod, dims, m, d);
    case nrrdTypeUInt: return build<uint32_t>(name, mod, dims, m, d);
    case nrrdTypeLLong: return build64<int64_t>(name, mod, dims, m, d);
    case nrrdTypeULLong: return build64<uint64_t>(name, mod, dims, m, d);
    case nrrdTypeFloat: return build<float>(name, mod, dims, m, d);
    case nrrdTypeDouble: return build<double>(name, mod, dims, m, d);
  }
  fail(ErrorKind::Format, source + ": type", "unsupported");
}

Volume load_nrrd(const std::string& path, const std::string& name, std::optional<Modality> modality) {
  const std::string bytes = read_file(path, volume_memory_limit());
  const std::string dir = fs::path(path).parent_path().string();
  return parse_nrrd(bytes, path, name, dir.empty() ? "." : dir, modality);
}

}  // namespace closeup
