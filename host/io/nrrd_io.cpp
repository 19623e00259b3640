#include "host/io/nrrd_io.h"

#include <bzlib.h>
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <vector>

#include "host/core/error.h"
#include "host/io/volume_io.h"

namespace closeup {

namespace fs = std::filesystem;

namespace {

// A snippet of file text for a message (see printable_snippet).
std::string snippet(const std::string& s, size_t n = 40) { return printable_snippet(s, n); }

// A header is a few KB even with long DWI gradient lists; a file without a
// blank line in its first MiB is not a NRRD header.
constexpr size_t kMaxHeaderBytes = size_t(1) << 20;

enum class Scalar { I8, U8, I16, U16, I32, U32, I64, U64, F32, F64 };

size_t scalar_size(Scalar s) {
  switch (s) {
    case Scalar::I8: case Scalar::U8: return 1;
    case Scalar::I16: case Scalar::U16: return 2;
    case Scalar::I32: case Scalar::U32: case Scalar::F32: return 4;
    case Scalar::I64: case Scalar::U64: case Scalar::F64: return 8;
  }
  return 1;
}

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower((unsigned char)c));
  return s;
}

std::string trim(std::string_view s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace((unsigned char)s[a])) ++a;
  while (b > a && std::isspace((unsigned char)s[b - 1])) --b;
  return std::string(s.substr(a, b - a));
}

std::vector<std::string> split_ws(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  std::string t;
  while (in >> t) out.push_back(t);
  return out;
}

std::optional<Scalar> parse_type(const std::string& t) {
  static const std::map<std::string, Scalar> names = {
      {"signed char", Scalar::I8}, {"int8", Scalar::I8}, {"int8_t", Scalar::I8},
      {"uchar", Scalar::U8}, {"unsigned char", Scalar::U8}, {"uint8", Scalar::U8}, {"uint8_t", Scalar::U8},
      {"short", Scalar::I16}, {"short int", Scalar::I16}, {"signed short", Scalar::I16},
      {"signed short int", Scalar::I16}, {"int16", Scalar::I16}, {"int16_t", Scalar::I16},
      {"ushort", Scalar::U16}, {"unsigned short", Scalar::U16}, {"unsigned short int", Scalar::U16},
      {"uint16", Scalar::U16}, {"uint16_t", Scalar::U16},
      {"int", Scalar::I32}, {"signed int", Scalar::I32}, {"int32", Scalar::I32}, {"int32_t", Scalar::I32},
      {"uint", Scalar::U32}, {"unsigned int", Scalar::U32}, {"uint32", Scalar::U32}, {"uint32_t", Scalar::U32},
      {"longlong", Scalar::I64}, {"long long", Scalar::I64}, {"long long int", Scalar::I64},
      {"signed long long", Scalar::I64}, {"signed long long int", Scalar::I64}, {"int64", Scalar::I64},
      {"int64_t", Scalar::I64},
      {"ulonglong", Scalar::U64}, {"unsigned long long", Scalar::U64}, {"unsigned long long int", Scalar::U64},
      {"uint64", Scalar::U64}, {"uint64_t", Scalar::U64},
      {"float", Scalar::F32}, {"double", Scalar::F64}};
  // Collapse runs of blanks so "unsigned  short" matches too.
  std::string key;
  for (const std::string& w : split_ws(lower(t))) key += (key.empty() ? "" : " ") + w;
  const auto it = names.find(key);
  if (it == names.end()) return std::nullopt;
  return it->second;
}

struct Header {
  std::string source;
  int dimension = 0;
  std::vector<int64_t> sizes;
  std::optional<Scalar> type;
  std::string type_text, encoding;
  int endian = 0;  // 0 not given, 1 little, 2 big
  std::string space;
  int space_dim = 0;
  bool has_dirs = false;
  std::vector<std::optional<std::vector<double>>> dirs;  // per axis; nullopt = "none"
  std::optional<std::vector<double>> origin;
  std::vector<double> spacings, axis_mins;
  std::vector<std::string> kinds;
  std::string space_units;
  std::string data_file;
  int64_t line_skip = 0, byte_skip = 0;

  [[noreturn]] void fail(const std::string& field, const std::string& why) const {
    throw Error(source + ": " + field + ": " + why);
  }
};

bool parse_int64(const std::string& s, int64_t& out) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (errno != 0 || end != s.c_str() + s.size()) return false;
  out = v;
  return true;
}

bool parse_double(const std::string& s, double& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

// "(a,b,c)" -> {a, b, c}; "none" -> nullopt. Throws through h.fail.
std::optional<std::vector<double>> parse_vector(const Header& h, const std::string& field, const std::string& s) {
  if (lower(s) == "none") return std::nullopt;
  if (s.size() < 2 || s.front() != '(' || s.back() != ')')
    h.fail(field, "expected a vector like (1,0,0), got '" + snippet(s, 40) + "'");
  std::vector<double> v;
  std::string inner = s.substr(1, s.size() - 2);
  size_t start = 0;
  while (true) {
    const size_t comma = inner.find(',', start);
    const std::string part = trim(std::string_view(inner).substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    double d;
    if (!parse_double(part, d)) h.fail(field, "'" + snippet(part, 40) + "' is not a number");
    v.push_back(d);
    if (v.size() > 16) h.fail(field, "vector has too many components");
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return v;
}

// Splits "(1,0,0) (0,1,0) none" into its vectors: parentheses may not contain
// blanks between them, but may contain blanks inside.
std::vector<std::string> split_vectors(const std::string& s) {
  std::vector<std::string> out;
  size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && std::isspace((unsigned char)s[i])) ++i;
    if (i >= s.size()) break;
    size_t j = i;
    if (s[i] == '(') {
      j = s.find(')', i);
      j = (j == std::string::npos) ? s.size() : j + 1;
    } else {
      while (j < s.size() && !std::isspace((unsigned char)s[j])) ++j;
    }
    std::string token = s.substr(i, j - i);
    token.erase(std::remove_if(token.begin(), token.end(), [](char c) { return std::isspace((unsigned char)c); }),
                token.end());
    out.push_back(token);
    i = j;
  }
  return out;
}

std::vector<double> parse_doubles(const Header& h, const std::string& field, const std::string& s) {
  std::vector<double> out;
  for (const std::string& t : split_ws(s)) {
    double d;
    if (!parse_double(t, d)) h.fail(field, "'" + snippet(t, 40) + "' is not a number");
    out.push_back(d);
  }
  return out;
}

// Parses the header lines; returns the offset of the attached data, or npos
// when the header runs to the end of `bytes` (a detached header).
size_t parse_header(std::string_view bytes, Header& h) {
  if (bytes.size() < 8 || bytes.substr(0, 7) != "NRRD000" || bytes[7] < '1' || bytes[7] > '9')
    h.fail("magic", "not a NRRD file (it does not start with NRRD0001..NRRD0005)");
  std::map<std::string, bool> seen;
  size_t pos = bytes.find('\n');
  if (pos == std::string_view::npos) h.fail("header", "ends after the magic line");
  ++pos;
  while (true) {
    if (pos >= bytes.size()) return std::string_view::npos;
    if (pos > kMaxHeaderBytes) h.fail("header", "no blank line within the first 1 MiB");
    size_t eol = bytes.find('\n', pos);
    const bool last = eol == std::string_view::npos;
    std::string_view line = bytes.substr(pos, last ? std::string_view::npos : eol - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const size_t next = last ? bytes.size() : eol + 1;
    if (line.empty()) return last ? std::string_view::npos : next;  // blank line: data follows
    pos = next;
    if (line.front() == '#') continue;
    if (line.find(":=") != std::string_view::npos && line.find(": ") > line.find(":=")) continue;  // key/value
    const size_t colon = line.find(": ");
    if (colon == std::string_view::npos) {
      if (line.size() > 0 && line.back() == ':') continue;  // a field with no value: nothing to use
      h.fail("header", "line '" + snippet(std::string(line), 40) + "' is not 'field: value'");
    }
    std::string field = lower(std::string(line.substr(0, colon)));
    const std::string value = trim(line.substr(colon + 2));
    const std::string key = [&] {
      std::string k;
      for (char c : field)
        if (c != ' ') k += c;
      return k;
    }();
    if (seen[key]) h.fail(field, "given twice");
    seen[key] = true;
    if (key == "dimension") {
      int64_t d;
      if (!parse_int64(value, d) || d < 1 || d > 16) h.fail(field, "'" + value + "' is not in 1..16");
      h.dimension = int(d);
    } else if (key == "sizes") {
      for (const std::string& t : split_ws(value)) {
        int64_t s;
        if (!parse_int64(t, s)) h.fail(field, "'" + snippet(t, 40) + "' is not an integer");
        if (s < 1) h.fail(field, "size " + t + " must be >= 1");
        if (s > std::numeric_limits<int32_t>::max()) h.fail(field, "size " + t + " is too large");
        h.sizes.push_back(s);
        if (h.sizes.size() > 16) h.fail(field, "more than 16 sizes");
      }
    } else if (key == "type") {
      h.type_text = value;
      h.type = parse_type(value);
      if (!h.type) h.fail(field, "unknown data type '" + snippet(value, 40) + "'");
    } else if (key == "encoding") {
      h.encoding = lower(value);
    } else if (key == "endian") {
      const std::string e = lower(value);
      if (e == "little") h.endian = 1;
      else if (e == "big") h.endian = 2;
      else h.fail(field, "'" + snippet(value, 40) + "' is neither little nor big");
    } else if (key == "space") {
      h.space = lower(value);
    } else if (key == "spacedimension") {
      int64_t d;
      if (!parse_int64(value, d) || d < 1 || d > 16) h.fail(field, "'" + value + "' is not in 1..16");
      h.space_dim = int(d);
    } else if (key == "spacedirections") {
      h.has_dirs = true;
      for (const std::string& t : split_vectors(value)) {
        h.dirs.push_back(parse_vector(h, field, t));
        if (h.dirs.size() > 16) h.fail(field, "more than 16 directions");
      }
    } else if (key == "spaceorigin") {
      h.origin = parse_vector(h, field, value);
      if (!h.origin) h.fail(field, "must be a vector");
    } else if (key == "spacings") {
      h.spacings = parse_doubles(h, field, value);
    } else if (key == "axismins") {
      h.axis_mins = parse_doubles(h, field, value);
    } else if (key == "kinds") {
      for (const std::string& t : split_ws(value)) h.kinds.push_back(lower(t));
    } else if (key == "spaceunits") {
      h.space_units = value;
    } else if (key == "datafile") {
      h.data_file = value;
    } else if (key == "lineskip") {
      if (!parse_int64(value, h.line_skip) || h.line_skip < 0) h.fail(field, "'" + value + "' must be >= 0");
    } else if (key == "byteskip") {
      if (!parse_int64(value, h.byte_skip) || h.byte_skip < -1) h.fail(field, "'" + value + "' must be >= -1");
    }
    // Other fields (content, centerings, thicknesses, labels, units, min, max,
    // measurement frame, ...) do not change how the volume is placed or read.
  }
}

// Inflates gzip or zlib data (several concatenated gzip members too) until
// `need` bytes came out; never allocates more than `need`.
std::string inflate_capped(const Header& h, std::string_view in, size_t need) {
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK) h.fail("encoding", "zlib initialisation failed");
  std::string out;
  out.resize(std::min<size_t>(need, size_t(1) << 20));
  size_t in_pos = 0, out_pos = 0;
  std::string error;
  while (out_pos < need) {
    if (out_pos == out.size()) out.resize(std::min(need, out.size() * 2));
    const uInt in_chunk = uInt(std::min<size_t>(in.size() - in_pos, 1u << 30));
    const uInt out_chunk = uInt(std::min<size_t>(out.size() - out_pos, 1u << 30));
    zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data() + in_pos));
    zs.avail_in = in_chunk;
    zs.next_out = reinterpret_cast<Bytef*>(out.data() + out_pos);
    zs.avail_out = out_chunk;
    const int ret = inflate(&zs, Z_NO_FLUSH);
    const size_t used_in = in_chunk - zs.avail_in, made = out_chunk - zs.avail_out;
    in_pos += used_in;
    out_pos += made;
    if (ret == Z_STREAM_END) {
      if (in_pos >= in.size()) break;
      inflateReset(&zs);  // another gzip member follows
      continue;
    }
    if (ret == Z_NEED_DICT || ret == Z_DATA_ERROR || ret == Z_MEM_ERROR || ret == Z_STREAM_ERROR) {
      error = zs.msg ? zs.msg : "corrupt data";
      break;
    }
    if (used_in == 0 && made == 0) break;  // truncated: no input left to make progress
  }
  inflateEnd(&zs);
  if (!error.empty())
    h.fail("data", "gzip data is corrupt after " + std::to_string(out_pos) + " bytes (" + error + ")");
  out.resize(out_pos);
  return out;
}

std::string bunzip_capped(const Header& h, std::string_view in, size_t need) {
  bz_stream bz{};
  if (BZ2_bzDecompressInit(&bz, 0, 0) != BZ_OK) h.fail("encoding", "bzip2 initialisation failed");
  std::string out;
  out.resize(std::min<size_t>(need, size_t(1) << 20));
  size_t in_pos = 0, out_pos = 0;
  int error = BZ_OK;
  while (out_pos < need) {
    if (out_pos == out.size()) out.resize(std::min(need, out.size() * 2));
    const unsigned in_chunk = unsigned(std::min<size_t>(in.size() - in_pos, 1u << 30));
    const unsigned out_chunk = unsigned(std::min<size_t>(out.size() - out_pos, 1u << 30));
    bz.next_in = const_cast<char*>(in.data() + in_pos);
    bz.avail_in = in_chunk;
    bz.next_out = out.data() + out_pos;
    bz.avail_out = out_chunk;
    const int ret = BZ2_bzDecompress(&bz);
    const size_t used_in = in_chunk - bz.avail_in, made = out_chunk - bz.avail_out;
    in_pos += used_in;
    out_pos += made;
    if (ret == BZ_STREAM_END) {
      if (in_pos >= in.size()) break;
      BZ2_bzDecompressEnd(&bz);  // another bzip2 stream follows
      bz = bz_stream{};
      if (BZ2_bzDecompressInit(&bz, 0, 0) != BZ_OK) {
        error = BZ_MEM_ERROR;
        break;
      }
      continue;
    }
    if (ret != BZ_OK) {
      error = ret;
      break;
    }
    if (used_in == 0 && made == 0) break;
  }
  BZ2_bzDecompressEnd(&bz);
  if (error != BZ_OK)
    h.fail("data", "bzip2 data is corrupt after " + std::to_string(out_pos) + " bytes (code " +
                       std::to_string(error) + ")");
  out.resize(out_pos);
  return out;
}

std::string read_whole_file(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error(path + ": no such file or directory");
  if (!fs::is_regular_file(path, ec)) throw Error(path + ": " + what + " is not a regular file");
  const auto size = fs::file_size(path, ec);
  if (ec) throw Error(path + ": cannot read its size (" + ec.message() + ")");
  if (double(size) > double(volume_memory_limit()))
    throw Error(path + ": " + what + " is " + std::to_string(size >> 20) + " MiB, more than the memory limit");
  std::ifstream f(path, std::ios::binary);
  if (!f) throw Error(path + ": cannot open " + what);
  std::string bytes(size_t(size), '\0');
  if (size > 0 && !f.read(bytes.data(), std::streamsize(size))) throw Error(path + ": cannot read " + what);
  return bytes;
}

template <class T>
T byteswapped(T v) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  std::reverse(b, b + sizeof(T));
  std::memcpy(&v, b, sizeof(T));
  return v;
}

template <class T, class Out = T>
std::vector<Out> decode_binary(const char* p, size_t n, bool swap) {
  std::vector<Out> out(n);
  for (size_t i = 0; i < n; ++i) {
    T v;
    std::memcpy(&v, p + i * sizeof(T), sizeof(T));
    if (swap && sizeof(T) > 1) v = byteswapped(v);
    out[i] = Out(v);
  }
  return out;
}

// Parses n ASCII numbers into T, refusing values that T cannot hold.
template <class T>
std::vector<T> decode_ascii(const Header& h, std::string_view text, size_t n) {
  std::vector<T> out;
  out.reserve(std::min<size_t>(n, text.size() / 2 + 1));
  size_t i = 0;
  std::string token;
  while (out.size() < n) {
    while (i < text.size() && (std::isspace((unsigned char)text[i]) || text[i] == ',')) ++i;
    if (i >= text.size()) break;
    size_t j = i;
    while (j < text.size() && !std::isspace((unsigned char)text[j]) && text[j] != ',') ++j;
    token.assign(text.substr(i, j - i));
    i = j;
    double d;
    if (!parse_double(token, d)) h.fail("data", "ascii value " + std::to_string(out.size()) + " '" + snippet(token, 40) + "' is not a number");
    if constexpr (std::is_integral_v<T>) {
      if (!(d >= double(std::numeric_limits<T>::lowest()) && d <= double(std::numeric_limits<T>::max())))
        h.fail("data", "ascii value " + snippet(token, 40) + " does not fit type '" + h.type_text + "'");
      out.push_back(T(d));
    } else {
      // Out-of-range doubles become +-Inf (a double -> float overflow is UB).
      if (std::isfinite(d) && std::fabs(d) > double(std::numeric_limits<T>::max()))
        d = std::copysign(std::numeric_limits<double>::infinity(), d);
      out.push_back(T(d));
    }
  }
  if (out.size() < n)
    h.fail("data", "holds " + std::to_string(out.size()) + " ascii values, the header needs " + std::to_string(n));
  return out;
}

std::string decode_hex(const Header& h, std::string_view text, size_t need) {
  std::string out;
  out.reserve(std::min(need, text.size() / 2 + 1));
  int hi = -1;
  for (char c : text) {
    if (out.size() >= need) break;
    if (std::isspace((unsigned char)c)) continue;
    int v;
    if (c >= '0' && c <= '9') v = c - '0';
    else if (c >= 'a' && c <= 'f') v = c - 'a' + 10;
    else if (c >= 'A' && c <= 'F') v = c - 'A' + 10;
    else h.fail("data", "hex data holds the character '" + std::string(1, c) + "'");
    if (hi < 0) {
      hi = v;
    } else {
      out.push_back(char(hi * 16 + v));
      hi = -1;
    }
  }
  if (out.size() < need)
    h.fail("data", "holds " + std::to_string(out.size()) + " hex bytes, the header needs " + std::to_string(need));
  return out;
}

// Frame conversion to RAS: the sign of x and y in the file's space.
glm::dvec3 frame_signs(Header& h) {
  const std::string& s = h.space;
  if (s.empty()) return {1, 1, 1};
  if (s == "right-anterior-superior" || s == "ras") return {1, 1, 1};
  if (s == "left-anterior-superior" || s == "las") return {-1, 1, 1};
  if (s == "left-posterior-superior" || s == "lps") return {-1, -1, 1};
  if (s == "scanner-xyz" || s == "3d-right-handed" || s == "3d-left-handed") {
    warn(h.source + ": space '" + s + "' has no patient orientation; taken as RAS");
    return {1, 1, 1};
  }
  if (s == "right-anterior-superior-time" || s == "rast" || s == "left-anterior-superior-time" || s == "last" ||
      s == "left-posterior-superior-time" || s == "lpst" || s == "scanner-xyz-time" || s == "3d-right-handed-time" ||
      s == "3d-left-handed-time")
    h.fail("space", "'" + s + "' has a time axis; only 3D spaces are supported");
  h.fail("space", "unknown space '" + s + "'");
}

bool spatial_kind(const std::string& k) {
  return k == "domain" || k == "space" || k == "???" || k == "none";
}

double units_to_mm(const Header& h) {
  if (h.space_units.empty()) return 1.0;
  // "space units" lists one quoted unit per space axis; all must agree.
  std::vector<std::string> units;
  std::string cur;
  bool in_quote = false;
  for (char c : h.space_units) {
    if (c == '"') {
      if (in_quote) units.push_back(cur);
      cur.clear();
      in_quote = !in_quote;
    } else if (in_quote) {
      cur += c;
    }
  }
  if (units.empty()) units = split_ws(h.space_units);
  double scale = 0.0;
  for (const std::string& u0 : units) {
    const std::string u = lower(u0);
    double s;
    if (u == "mm" || u == "millimeter" || u == "millimeters" || u.empty() || u == "???") s = 1.0;
    else if (u == "cm") s = 10.0;
    else if (u == "m" || u == "meter" || u == "meters") s = 1000.0;
    else if (u == "um" || u == "micron" || u == "microns") s = 0.001;
    else h.fail("space units", "unknown unit '" + snippet(u0, 20) + "'");
    if (scale != 0.0 && s != scale) h.fail("space units", "axes have different units");
    scale = s;
  }
  return scale == 0.0 ? 1.0 : scale;
}

}  // namespace

Volume parse_nrrd(std::string_view bytes, const std::string& source, const std::string& name,
                  const std::string& base_dir, std::optional<Modality> modality) {
  Header h;
  h.source = source;
  const size_t data_offset = parse_header(bytes, h);

  // Required fields.
  if (h.dimension == 0) h.fail("dimension", "missing");
  if (!h.type) h.fail("type", "missing");
  if (h.encoding.empty()) h.fail("encoding", "missing");
  if (h.sizes.size() != size_t(h.dimension))
    h.fail("sizes", "gives " + std::to_string(h.sizes.size()) + " sizes for dimension " + std::to_string(h.dimension));
  const Scalar type = *h.type;
  const size_t tsize = scalar_size(type);

  // Space and the spatial axes.
  const glm::dvec3 signs = frame_signs(h);
  int space_dim = h.space_dim;
  if (!h.space.empty()) {
    if (h.space_dim != 0 && h.space_dim != 3) h.fail("space dimension", "must be 3 with space '" + h.space + "'");
    space_dim = 3;
  }
  std::vector<int> spatial;  // axes that map to space, in order
  if (h.has_dirs) {
    if (space_dim == 0) h.fail("space directions", "given without space or space dimension");
    if (h.dirs.size() != size_t(h.dimension))
      h.fail("space directions", "gives " + std::to_string(h.dirs.size()) + " entries for dimension " +
                                     std::to_string(h.dimension));
    for (int a = 0; a < h.dimension; ++a) {
      if (!h.dirs[a]) continue;
      if (h.dirs[a]->size() != size_t(space_dim))
        h.fail("space directions", "axis " + std::to_string(a) + " has " + std::to_string(h.dirs[a]->size()) +
                                       " components, space dimension is " + std::to_string(space_dim));
      spatial.push_back(a);
    }
  } else {
    if (!h.kinds.empty() && h.kinds.size() != size_t(h.dimension))
      h.fail("kinds", "gives " + std::to_string(h.kinds.size()) + " kinds for dimension " + std::to_string(h.dimension));
    for (int a = 0; a < h.dimension; ++a)
      if (h.kinds.empty() || spatial_kind(h.kinds[a])) spatial.push_back(a);
    // Drop surplus size-1 axes from the end: a 1 x nx x ny x nz scalar file.
    for (int a = int(spatial.size()) - 1; spatial.size() > 3 && a >= 0; --a)
      if (h.sizes[spatial[a]] == 1) spatial.erase(spatial.begin() + a);
  }
  if (space_dim != 0 && space_dim != 2 && space_dim != 3)
    h.fail("space dimension", std::to_string(space_dim) + " is not 2 or 3");
  for (int a = 0; a < h.dimension; ++a)
    if (std::find(spatial.begin(), spatial.end(), a) == spatial.end() && h.sizes[a] != 1)
      h.fail("sizes", "axis " + std::to_string(a) + " is not spatial and has size " + std::to_string(h.sizes[a]) +
                          " (vector, colour or time data): only scalar volumes are supported");
  if (spatial.size() > 3)
    h.fail("sizes", std::to_string(spatial.size()) +
                        " axes of size > 1: only scalar 2D and 3D volumes are supported (vector, colour or time data?)");
  if (spatial.size() < 2) h.fail("dimension", "a 1D array is not a volume");

  glm::ivec3 dims(1);
  for (size_t s = 0; s < spatial.size(); ++s) dims[int(s)] = int(h.sizes[spatial[s]]);

  // Geometry.
  const double mm = units_to_mm(h);
  glm::dmat4 m(1.0);
  glm::dvec3 cols[3] = {glm::dvec3(0.0), glm::dvec3(0.0), glm::dvec3(0.0)};
  glm::dvec3 origin(0.0);
  if (h.has_dirs) {
    for (size_t s = 0; s < spatial.size(); ++s) {
      const std::vector<double>& d = *h.dirs[spatial[s]];
      for (int c = 0; c < space_dim; ++c) cols[s][c] = d[c] * mm * signs[c];
    }
  } else {
    if (!h.spacings.empty() && h.spacings.size() != size_t(h.dimension))
      h.fail("spacings", "gives " + std::to_string(h.spacings.size()) + " values for dimension " +
                             std::to_string(h.dimension));
    if (!h.axis_mins.empty() && h.axis_mins.size() != size_t(h.dimension))
      h.fail("axis mins", "gives " + std::to_string(h.axis_mins.size()) + " values for dimension " +
                              std::to_string(h.dimension));
    for (size_t s = 0; s < spatial.size(); ++s) {
      double sp = 1.0;
      if (!h.spacings.empty()) {
        sp = h.spacings[spatial[s]];
        if (std::isnan(sp)) sp = 1.0;  // NaN: spacing unknown
        else if (!(sp > 0.0) || !std::isfinite(sp))
          h.fail("spacings", "axis " + std::to_string(spatial[s]) + " spacing " + std::to_string(sp) + " must be > 0");
      }
      cols[s][int(s)] = sp * mm * signs[int(s)];
      if (!h.axis_mins.empty() && std::isfinite(h.axis_mins[spatial[s]]))
        origin[int(s)] = h.axis_mins[spatial[s]] * mm * signs[int(s)];
    }
  }
  if (h.origin) {
    if (space_dim == 0) h.fail("space origin", "given without space or space dimension");
    if (h.origin->size() != size_t(space_dim))
      h.fail("space origin", "has " + std::to_string(h.origin->size()) + " components, space dimension is " +
                                 std::to_string(space_dim));
    origin = glm::dvec3(0.0);
    for (int c = 0; c < space_dim; ++c) origin[c] = (*h.origin)[c] * mm * signs[c];
  }
  for (size_t s = 0; s < spatial.size(); ++s) {
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(cols[s][c])) h.fail("space directions", "axis " + std::to_string(spatial[s]) + " is not finite");
    if (glm::length(cols[s]) <= 0.0)
      h.fail("space directions", "axis " + std::to_string(spatial[s]) + " has zero spacing");
  }
  for (int c = 0; c < 3; ++c)
    if (!std::isfinite(origin[c])) h.fail("space origin", "is not finite");
  if (spatial.size() == 2) {
    const glm::dvec3 n = glm::cross(cols[0], cols[1]);
    const double ln = glm::length(n);
    if (!(ln > 1e-12 * glm::length(cols[0]) * glm::length(cols[1])))
      h.fail("space directions", "the two axes are parallel");
    cols[2] = n / ln * std::min(glm::length(cols[0]), glm::length(cols[1]));
  }
  for (int c = 0; c < 3; ++c) m[c] = glm::dvec4(cols[c], 0.0);
  m[3] = glm::dvec4(origin, 1.0);
  validate_geometry(source + ": space directions", dims, m);

  // Data: where it is, how much of it, in which byte order.
  const size_t n = size_t(dims.x) * size_t(dims.y) * size_t(dims.z);
  const size_t need = n * tsize;
  check_volume_memory(source, dims, 2.0 * double(tsize));
  const bool text = h.encoding == "ascii" || h.encoding == "text" || h.encoding == "txt";
  const bool hex = h.encoding == "hex";
  const bool gz = h.encoding == "gzip" || h.encoding == "gz";
  const bool bz = h.encoding == "bzip2" || h.encoding == "bz2";
  const bool raw = h.encoding == "raw";
  if (!text && !hex && !gz && !bz && !raw) h.fail("encoding", "unsupported encoding '" + snippet(h.encoding, 40) + "'");
  if (tsize > 1 && !text && h.endian == 0) h.fail("endian", "missing (needed for " + h.type_text + " data)");
  if (h.byte_skip == -1 && !raw) h.fail("byte skip", "-1 is only allowed with raw encoding");
  const bool swap = tsize > 1 && !text && (h.endian == 2) != (std::endian::native == std::endian::big);

  std::string detached;
  std::string_view data;
  if (!h.data_file.empty()) {
    if (h.data_file == "LIST" || h.data_file.find(' ') != std::string::npos)
      h.fail("data file", "lists of data files are not supported");
    if (base_dir.empty()) h.fail("data file", "detached data is not allowed here");
    fs::path p(h.data_file);
    if (p.is_relative()) p = fs::path(base_dir) / p;
    detached = read_whole_file(p.string(), "data file");
    data = detached;
  } else {
    if (data_offset == std::string_view::npos) h.fail("data", "no blank line ends the header and no data file is named");
    data = bytes.substr(data_offset);
  }
  for (int64_t l = 0; l < h.line_skip; ++l) {
    const size_t eol = data.find('\n');
    if (eol == std::string_view::npos)
      h.fail("line skip", "the data ends after " + std::to_string(l) + " of " + std::to_string(h.line_skip) + " lines");
    data.remove_prefix(eol + 1);
  }
  const size_t skip = h.byte_skip > 0 ? size_t(h.byte_skip) : 0;
  // Skipped bytes of compressed data are decompressed too: bound them like the data.
  if (double(skip) + double(need) > double(volume_memory_limit()))
    h.fail("byte skip", std::to_string(h.byte_skip) + " is larger than the memory limit allows");

  std::string decoded;  // decompressed or hex-decoded bytes
  const char* p = nullptr;
  if (raw) {
    if (h.byte_skip == -1) {
      if (data.size() < need)
        h.fail("data", "holds " + std::to_string(data.size()) + " bytes, the header needs " + std::to_string(need));
      data.remove_prefix(data.size() - need);
    } else {
      if (data.size() < skip || data.size() - skip < need)
        h.fail("data", "holds " + std::to_string(data.size() > skip ? data.size() - skip : 0) +
                           " bytes after the byte skip, the header needs " + std::to_string(need));
      data.remove_prefix(skip);
    }
    p = data.data();
  } else if (gz || bz) {
    decoded = gz ? inflate_capped(h, data, skip + need) : bunzip_capped(h, data, skip + need);
    if (decoded.size() < skip + need)
      h.fail("data", std::string(gz ? "gzip" : "bzip2") + " data holds " + std::to_string(decoded.size()) +
                         " bytes, the header needs " + std::to_string(skip + need));
    p = decoded.data() + skip;
  } else if (hex) {
    if (data.size() < skip) h.fail("byte skip", "is past the end of the data");
    data.remove_prefix(skip);
    decoded = decode_hex(h, data, need);
    p = decoded.data();
  } else {  // ascii
    if (data.size() < skip) h.fail("byte skip", "is past the end of the data");
    data.remove_prefix(skip);
  }

  const Modality mod = modality.value_or(Modality::Other);
  auto build = [&](auto tag) -> Volume {
    using T = decltype(tag);
    std::vector<T> values = text ? decode_ascii<T>(h, data, n) : decode_binary<T>(p, n, swap);
    decoded.clear();
    decoded.shrink_to_fit();
    return make_volume<T>(name, mod, dims, m, values.data());
  };
  auto build64 = [&](auto tag) -> Volume {
    // make_volume has no 64-bit integer storage: values that all fit in 32
    // bits go through int32 (stored exactly), others through double (exact
    // to 2^53, then quantised like any wide range).
    using T = decltype(tag);
    std::vector<double> values = text ? decode_ascii<double>(h, data, n) : decode_binary<T, double>(p, n, swap);
    const bool fits = std::all_of(values.begin(), values.end(), [](double x) {
      return x >= double(std::numeric_limits<int32_t>::min()) && x <= double(std::numeric_limits<int32_t>::max());
    });
    if (fits) {
      std::vector<int32_t> narrow(values.begin(), values.end());
      values.clear();
      values.shrink_to_fit();
      return make_volume<int32_t>(name, mod, dims, m, narrow.data());
    }
    return make_volume<double>(name, mod, dims, m, values.data());
  };
  switch (type) {
    case Scalar::I8: return build(int8_t{});
    case Scalar::U8: return build(uint8_t{});
    case Scalar::I16: return build(int16_t{});
    case Scalar::U16: return build(uint16_t{});
    case Scalar::I32: return build(int32_t{});
    case Scalar::U32: return build(uint32_t{});
    case Scalar::I64: return build64(int64_t{});
    case Scalar::U64: return build64(uint64_t{});
    case Scalar::F32: return build(float{});
    case Scalar::F64: return build(double{});
  }
  h.fail("type", "unsupported");
}

Volume load_nrrd(const std::string& path, const std::string& name, std::optional<Modality> modality) {
  const std::string bytes = read_whole_file(path, "file");
  const std::string dir = fs::path(path).parent_path().string();
  return parse_nrrd(bytes, path, name, dir.empty() ? "." : dir, modality);
}

}  // namespace closeup
