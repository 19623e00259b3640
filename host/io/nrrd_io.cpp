#include "host/io/nrrd_io.h"

#include <teem/biff.h>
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
#include "host/io/volume_io.h"

namespace closeup {

namespace fs = std::filesystem;

namespace {

std::string snippet(const std::string& s, size_t n = 40) { return printable_snippet(s, n); }

[[noreturn]] void fail(const std::string& source, const std::string& field, const std::string& why) {
  throw Error(source + ": " + field + ": " + why);
}

// teem keeps its error messages in biff, a process-wide table, and has other
// global state: one read at a time.
std::mutex& teem_mutex() {
  static std::mutex m;
  return m;
}

// The lines biff collected for NRRD, "[nrrd] function: message" each, from
// the outermost call to the innermost; biff's copy is freed.
std::vector<std::string> take_biff() {
  char* text = biffGetDone(NRRD);
  std::vector<std::string> lines;
  if (!text) return lines;
  std::istringstream in(text);
  free(text);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) lines.push_back(line);
  return lines;
}

// "[nrrd] _nrrdReadNrrdParse_sizes: trouble" -> function and message.
std::pair<std::string, std::string> biff_parts(const std::string& line) {
  std::string s = line.rfind("[nrrd] ", 0) == 0 ? line.substr(7) : line;
  const size_t colon = s.find(':');
  if (colon == std::string::npos) return {"", s};
  size_t b = colon + 1;
  while (b < s.size() && s[b] == ' ') ++b;
  return {s.substr(0, colon), s.substr(b)};
}

// Turns teem's chain of messages into our one line "<file>: <field>: <why>":
// the field is the header field teem was parsing (or what it was reading),
// the reason teem's innermost message, reworded where ours said it better.
[[noreturn]] void fail_from_teem(const std::string& source, size_t need) {
  const std::vector<std::string> lines = take_biff();
  std::string field = "header", why = "teem could not read it";
  for (const std::string& l : lines) {
    const auto [fn, msg] = biff_parts(l);
    if (fn.rfind("_nrrdReadNrrdParse_", 0) == 0) {
      field = fn.substr(19);
      std::replace(field.begin(), field.end(), '_', ' ');
    }
    if (msg.rfind("already set field ", 0) == 0) fail(source, msg.substr(18), "given twice");
    if (msg.find("couldn't skip lines") != std::string::npos) field = "line skip";
    if (msg.find("couldn't skip bytes") != std::string::npos) field = "byte skip";
    if (fn.rfind("_nrrdEncoding", 0) == 0) field = "data";
  }
  if (!lines.empty()) why = biff_parts(lines.back()).second;
  unsigned long long got = 0, size = 0, want = 0;
  unsigned elem = 0, total = 0;
  if (std::sscanf(why.c_str(), "fread got only %llu %llu-sized things, not %llu", &got, &size, &want) == 3)
    why = "holds " + std::to_string(got * size) + " bytes, the header needs " + std::to_string(want * size);
  else if (std::sscanf(why.c_str(), "expected %llu bytes but received %llu", &want, &got) == 2)
    why = "gzip data holds " + std::to_string(got) + " bytes, the header needs " + std::to_string(want);
  else if (why.find("BZFILE: SEQUENCE_ERROR") != std::string::npos || why.find("UNEXPECTED_EOF") != std::string::npos)
    why = "bzip2 data holds fewer bytes than the " + std::to_string(need) + " the header needs";
  else if (why.find("BZFILE") != std::string::npos)
    why = "bzip2 data is corrupt (" + snippet(why, 60) + ")";
  else if (field == "data" && why.find("gz") != std::string::npos)
    why = "gzip data is corrupt (" + snippet(why, 60) + ")";
  else if (std::sscanf(why.c_str(), "couldn't parse element %u of %u", &elem, &total) == 2)
    why = why.find('(') != std::string::npos
              ? "ascii value " + std::to_string(elem - 1) + " " + snippet(why.substr(why.find('(')), 40) + " is not a number"
              : "holds " + std::to_string(elem - 1) + " ascii values, the header needs " + std::to_string(total);
  else if (why.rfind("couldn't open \"", 0) == 0 && why.find('"', 14) != std::string::npos) {
    // A detached data file: say what is wrong with it.
    const std::string path = why.substr(14, why.find('"', 14) - 14);
    std::error_code ec;
    field = "data file";
    why = path + (!fs::exists(path, ec)          ? ": no such file or directory"
                  : !fs::is_regular_file(path, ec) ? ": is not a regular file"
                                                  : ": cannot be read");
  } else if (why.find("no \"data file\" given") != std::string::npos)
    field = "data", why = "no blank line ends the header and no data file is named";
  else if (why.find("too large to be represented") != std::string::npos)
    why = "the voxel count overflows: more than 2^31 voxels";
  else if (why.find("size is zero") != std::string::npos)
    why = snippet(why, 20) + ": every size must be >= 1";
  else if (field == "spacings" && why.find("invalid") != std::string::npos)
    why = snippet(why, 40) + ": must be > 0";
  else if (why.find("space vector coefficients must be consistent") != std::string::npos)
    why = "a vector mixes numbers with NaN or inf: not finite";
  else if (field == "type")
    why = "unknown data type (" + snippet(why, 60) + ")";
  else if (field == "encoding")
    why = "unsupported encoding (" + snippet(why, 60) + ")";
  else if (why.find("require endian info") != std::string::npos)
    field = "endian", why = "missing (" + snippet(why, 60) + ")";
  else
    why = snippet(why, 100);
  fail(source, field, why);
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
  if (!f) throw Error(source + ": cannot open it in memory");
  const int bad = nrrdRead(t.nrrd, f, t.nio);
  const long end = std::ftell(f);
  std::fclose(f);
  if (bad) fail_from_teem(source, need);
  return end;
}

// What teem must not see, checked in the header's text before teem parses
// it (the header ends at the first empty line):
// - a field line over kMaxFieldLine characters: teem 1.12 parses field
//   values through fixed-size stack buffers of about 1 KiB, and a longer
//   "type", "encoding", "kinds" or "centers" value overflows them (found by
//   nrrd_fuzz: "stack smashing detected"; a 3000-character "encoding" value
//   aborted `closeup render`). Comments, "key:=value" pairs and "content"
//   are copied to the heap and may be longer.
// - "sizes" past 2^64: teem reads them with sscanf, which wraps around
//   silently (2^64 + 1 becomes 1).
// - control characters (a NUL, a form feed, ...): a NRRD header is text.
// - a comment or "content" whose text is not empty but holds no printable
//   ASCII character (only bytes >= 0x80): teem's airOneLinify deletes the
//   unprintable bytes and then reads (and may write) the byte before its
//   empty string, outside the heap block (found by valgrind over
//   nrrd_fuzz's corpus: "Invalid read of size 1" in airOneLinify from
//   nrrdCommentAdd; a NUL ends teem's copy of the text early, so a comment
//   "#\x02\0..." did it too).
constexpr size_t kMaxFieldLine = 512;

bool is_control(unsigned char c) { return (c < 0x20 && c != '\t') || c == 0x7f; }

// Text that teem's airOneLinify would delete entirely: something, but no
// printable ASCII character or space among it.
bool only_unprintable(std::string_view text) {
  if (text.empty()) return false;
  for (unsigned char c : text)
    if (c < 0x80) return false;
  return true;
}

// Returns whether an empty line ends the header (else it runs to the end).
bool check_header_text(std::string_view bytes, const std::string& source) {
  int line_number = 0;
  for (size_t pos = 0; pos < bytes.size();) {
    size_t eol = bytes.find('\n', pos);
    if (eol == std::string_view::npos) eol = bytes.size();
    std::string_view line = bytes.substr(pos, eol - pos);
    pos = eol + 1;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    // An empty line ends the header; a lone "\r" at the very end does not.
    if (line.empty()) return pos <= bytes.size();
    const bool free_text = line[0] == '#' || line.find(":=") != std::string_view::npos || line.rfind("content:", 0) == 0;
    if (!free_text && line.size() > kMaxFieldLine) {
      const std::string field(line.substr(0, std::min(line.find(':'), size_t(24))));
      fail(source, snippet(field, 24), "a header line of " + std::to_string(line.size()) +
                                           " characters (at most " + std::to_string(kMaxFieldLine) + ")");
    }
    ++line_number;
    for (unsigned char c : line)
      if (is_control(c)) {
        char hex[8];
        std::snprintf(hex, sizeof hex, "0x%02x", c);
        fail(source, "header", "line " + std::to_string(line_number) + " holds a control character (byte " + hex +
                                   "): a NRRD header is text");
      }
    const size_t text_at = line[0] == '#' ? 1 : line.rfind("content:", 0) == 0 ? 8 : std::string_view::npos;
    if (text_at != std::string_view::npos) {
      std::string_view text = line.substr(text_at);
      while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
      if (only_unprintable(text))
        fail(source, "header", "line " + std::to_string(line_number) +
                                   " is a comment or content of only non-ASCII bytes, which teem 1.12 mis-reads");
    }
    if (line.rfind("sizes:", 0) != 0) continue;
    std::istringstream in{std::string(line.substr(6))};
    for (std::string t; in >> t;) {
      if (t[0] == '-') continue;  // teem refuses these itself
      errno = 0;
      char* end = nullptr;
      const long long v = std::strtoll(t.c_str(), &end, 10);
      if (errno != 0 || end != t.c_str() + t.size())
        fail(source, "sizes", std::string(1, '\'').append(snippet(t, 40)).append("' is not an integer"));
      if (v > std::numeric_limits<int32_t>::max())
        fail(source, "sizes", "size " + std::to_string(v) + " is too large");
    }
  }
  return false;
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
      fail(source, "space", std::string("'") + airEnumStr(nrrdSpace, n->space) +
                                "' has a time axis; only 3D spaces are supported");
    default:
      fail(source, "space", std::string("'") + airEnumStr(nrrdSpace, n->space) + "' is not a 3D patient space");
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
    else fail(source, "space units", "unknown unit '" + snippet(n->spaceUnits[c], 20) + "'");
    if (scale != 0.0 && s != scale) fail(source, "space units", "axes have different units");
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
        fail(source, "spacings", "axis " + std::to_string(spatial[s]) + " spacing " + std::to_string(sp) + " must be > 0");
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
        fail(source, "space directions", "axis " + std::to_string(spatial[s]) + " is not finite");
    if (glm::length(cols[s]) <= 0.0)
      fail(source, "space directions", "axis " + std::to_string(spatial[s]) + " has zero spacing");
  }
  for (int c = 0; c < 3; ++c)
    if (!std::isfinite(origin[c])) fail(source, "space origin", "is not finite");
  if (spatial.size() == 2) {
    // A 2D image: the third axis is the unit normal times the smaller spacing.
    const glm::dvec3 nrm = glm::cross(cols[0], cols[1]);
    const double ln = glm::length(nrm);
    if (!(ln > 1e-12 * glm::length(cols[0]) * glm::length(cols[1])))
      fail(source, "space directions", "the two axes are parallel");
    cols[2] = nrm / ln * std::min(glm::length(cols[0]), glm::length(cols[1]));
  }
  glm::dmat4 m(1.0);
  for (int c = 0; c < 3; ++c) m[c] = glm::dvec4(cols[c], 0.0);
  m[3] = glm::dvec4(origin, 1.0);
  return m;
}

// The data as stored, after "line skip" lines and "byte skip" bytes: what
// the gzip and ascii checks below look at.
std::string_view skipped(std::string_view data, const NrrdIoState* nio) {
  for (unsigned l = 0; l < nio->lineSkip; ++l) {
    const size_t eol = data.find('\n');
    if (eol == std::string_view::npos) return {};
    data.remove_prefix(eol + 1);
  }
  return data;
}

// teem passes data that is not gzip through as if it were raw (zlib's
// transparent mode): refuse it, as the encoding promised gzip.
void check_gzip_magic(std::string_view data, const NrrdIoState* nio, const std::string& source) {
  data = skipped(data, nio);
  if (data.size() < 2 || (unsigned char)data[0] != 0x1f || (unsigned char)data[1] != 0x8b)
    fail(source, "data", "gzip data is corrupt (it does not start with the gzip magic bytes)");
}

// teem wraps ascii integers that do not fit the type: refuse them instead.
void check_ascii_range(std::string_view data, const NrrdIoState* nio, int type, const std::string& source) {
  double lo, hi;
  switch (type) {
    case nrrdTypeChar: lo = INT8_MIN, hi = INT8_MAX; break;
    case nrrdTypeUChar: lo = 0, hi = UINT8_MAX; break;
    case nrrdTypeShort: lo = INT16_MIN, hi = INT16_MAX; break;
    case nrrdTypeUShort: lo = 0, hi = UINT16_MAX; break;
    case nrrdTypeInt: lo = INT32_MIN, hi = INT32_MAX; break;
    case nrrdTypeUInt: lo = 0, hi = UINT32_MAX; break;
    default: return;  // floats saturate; 64-bit integers go through double
  }
  data = skipped(data, nio);
  if (nio->byteSkip > 0) data.remove_prefix(std::min(data.size(), size_t(nio->byteSkip)));
  std::string token;
  size_t i = 0;
  while (i < data.size()) {
    while (i < data.size() && (std::isspace((unsigned char)data[i]) || data[i] == ',')) ++i;
    size_t j = i;
    while (j < data.size() && !std::isspace((unsigned char)data[j]) && data[j] != ',') ++j;
    if (j == i) break;
    token.assign(data.substr(i, j - i));
    i = j;
    char* end = nullptr;
    const double d = std::strtod(token.c_str(), &end);
    if (end == token.c_str()) return;  // teem reports what is not a number
    if (!(d >= lo && d <= hi))
      fail(source, "data", "ascii value " + snippet(token, 40) + " does not fit type '" +
                               airEnumStr(nrrdType, type) + "'");
  }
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
  if (bytes.size() < 8 || bytes.substr(0, 7) != "NRRD000" || bytes[7] < '1' || bytes[7] > '9')
    fail(source, "magic", "not a NRRD file (it does not start with NRRD0001..NRRD0005)");
  // The magic is a line of its own; teem refuses anything else too, but
  // leaks its line buffer doing so.
  if (bytes.size() > 8 && bytes[8] != '\n' && bytes.substr(8, 2) != "\r\n")
    fail(source, "magic", "not a NRRD file (the first line is more than NRRD000" + std::string(1, bytes[7]) + ")");
  // teem 1.12 cuts a last line that has no newline at its line buffer's
  // size (the rest is lost, and a cut comment can be nothing but unprintable
  // bytes, which airOneLinify then reads before: valgrind over nrrd_fuzz's
  // corpus). A header that runs to the end of the bytes holds no attached
  // data, so teem reads a copy with the newline added.
  std::string terminated;
  if (!check_header_text(bytes, source) && bytes.back() != '\n') {
    terminated.reserve(bytes.size() + 1);
    terminated.append(bytes).push_back('\n');
    bytes = terminated;
  }
  std::lock_guard<std::mutex> lock(teem_mutex());
  nrrdStateVerboseIO = 0;  // teem's progress notes would go to stderr

  // The header alone first: nothing is allocated for the data yet.
  TeemNrrd head(base_dir, true);
  const long data_offset = teem_read(bytes, head, source);
  const Nrrd* n = head.nrrd;
  const NrrdIoState* nio = head.nio;
  const size_t tsize = type_size(n->type);
  if (tsize == 0) fail(source, "type", std::string("unsupported data type '") + airEnumStr(nrrdType, n->type) + "'");
  for (unsigned a = 0; a < n->dim; ++a)
    if (n->axis[a].size > size_t(std::numeric_limits<int32_t>::max()))
      fail(source, "sizes", "size " + std::to_string(n->axis[a].size) + " is too large");

  // Space and the spatial axes.
  bool has_dirs = false;
  for (unsigned a = 0; a < n->dim && n->spaceDim > 0; ++a) has_dirs = has_dirs || has_direction(n->axis[a]);
  if (n->spaceDim != 0 && n->spaceDim != 2 && n->spaceDim != 3)
    fail(source, "space dimension", std::to_string(n->spaceDim) + " is not 2 or 3");
  const std::vector<unsigned> spatial = spatial_axes(n, has_dirs);
  for (unsigned a = 0; a < n->dim; ++a)
    if (std::find(spatial.begin(), spatial.end(), a) == spatial.end() && n->axis[a].size != 1)
      fail(source, "sizes", "axis " + std::to_string(a) + " is not spatial and has size " +
                                std::to_string(n->axis[a].size) +
                                " (vector, colour or time data): only scalar volumes are supported");
  if (spatial.size() > 3)
    fail(source, "sizes", std::to_string(spatial.size()) +
                              " axes of size > 1: only scalar 2D and 3D volumes are supported (vector, colour or time data?)");
  if (spatial.size() < 2) fail(source, "dimension", "a 1D array is not a volume");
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
    if (files != 1 || nio->dataFNFormat) fail(source, "data file", "lists of data files are not supported");
    if (base_dir.empty()) fail(source, "data file", "detached data is not allowed here");
    fs::path p(nio->dataFN[0]);
    if (p.is_relative()) p = fs::path(base_dir) / p;
    detached = read_file(p.string(), volume_memory_limit(), "data file");
    data = detached;
  } else {
    const bool blank_line = bytes.find("\n\n") != std::string_view::npos || bytes.find("\n\r\n") != std::string_view::npos;
    if (!blank_line) fail(source, "data", "no blank line ends the header and no data file is named");
    data = bytes.substr(std::min(bytes.size(), size_t(std::max(0L, data_offset))));
  }
  if (nio->encoding == nrrdEncodingGzip) check_gzip_magic(data, nio, source);
  if (nio->encoding == nrrdEncodingAscii) check_ascii_range(data, nio, n->type, source);
  detached.clear();
  detached.shrink_to_fit();

  // Then the data, read by teem into an array it allocates for the header's size.
  TeemNrrd full(base_dir, false);
  teem_read(bytes, full, source, size_t(dims.x) * dims.y * dims.z * tsize);
  if (!full.nrrd->data || nrrdElementNumber(full.nrrd) != size_t(dims.x) * dims.y * dims.z)
    fail(source, "data", "teem read no data");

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
  fail(source, "type", "unsupported");
}

Volume load_nrrd(const std::string& path, const std::string& name, std::optional<Modality> modality) {
  const std::string bytes = read_file(path, volume_memory_limit());
  const std::string dir = fs::path(path).parent_path().string();
  return parse_nrrd(bytes, path, name, dir.empty() ? "." : dir, modality);
}

}  // namespace closeup
