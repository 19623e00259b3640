#include "host/io/nrrd_teem_guards.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <sstream>

#include "host/core/error.h"

namespace closeup::teem {

namespace {

std::string snippet(const std::string& s, size_t n = 40) { return printable_snippet(s, n); }

// What teem must not see in a header, checked in its text before teem
// parses it (the header ends at the first empty line):
// - a field line over kMaxFieldLine characters: teem 1.12 parses field
//   values through fixed-size stack buffers of about 1 KiB, and a longer
//   "type", "encoding", "kinds" or "centers" value overflows them ("stack
//   smashing detected"). Comments, "key:=value" pairs and "content" are
//   copied to the heap and may be longer.
// - "sizes" past 2^64: teem reads them with sscanf, which wraps around
//   silently (2^64 + 1 becomes 1).
// - control characters (a NUL, a form feed, ...): a NRRD header is text.
// - a comment or "content" whose text is not empty but holds no printable
//   ASCII character (only bytes >= 0x80): teem's airOneLinify deletes the
//   unprintable bytes and then reads (and may write) the byte before its
//   empty string, outside the heap block (airOneLinify from
//   nrrdCommentAdd; a NUL ends teem's copy of the text early, so a comment
//   "#\x02\0..." counts too).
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

// Whether an empty line ends the header (else it runs to the end).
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
      fail(ErrorKind::Format, source + ": " + snippet(field, 24),
           "a header line of " + std::to_string(line.size()) + " characters (at most " + std::to_string(kMaxFieldLine) +
               ")");
    }
    ++line_number;
    for (unsigned char c : line)
      if (is_control(c)) {
        char hex[8];
        std::snprintf(hex, sizeof hex, "0x%02x", c);
        fail(ErrorKind::Format, source + ": header",
             "line " + std::to_string(line_number) + " holds a control character (byte " + hex +
                 "): a NRRD header is text");
      }
    const size_t text_at = line[0] == '#' ? 1 : line.rfind("content:", 0) == 0 ? 8 : std::string_view::npos;
    if (text_at != std::string_view::npos) {
      std::string_view text = line.substr(text_at);
      while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
      if (only_unprintable(text))
        fail(ErrorKind::Format, source + ": header",
             "line " + std::to_string(line_number) +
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
        fail(ErrorKind::Format, source + ": sizes",
             std::string(1, '\'').append(snippet(t, 40)).append("' is not an integer"));
      if (v > std::numeric_limits<int32_t>::max())
        fail(ErrorKind::Format, source + ": sizes", "size " + std::to_string(v) + " is too large");
    }
  }
  return false;
}

}  // namespace

std::string_view check_header(std::string_view bytes, const std::string& source, std::string& terminated) {
  if (bytes.size() < 8 || bytes.substr(0, 7) != "NRRD000" || bytes[7] < '1' || bytes[7] > '9')
    fail(ErrorKind::Format, source + ": magic", "not a NRRD file (it does not start with NRRD0001..NRRD0005)");
  // The magic is a line of its own; teem refuses anything else too, but
  // leaks its line buffer doing so.
  if (bytes.size() > 8 && bytes[8] != '\n' && bytes.substr(8, 2) != "\r\n")
    fail(ErrorKind::Format, source + ": magic",
         "not a NRRD file (the first line is more than NRRD000" + std::string(1, bytes[7]) + ")");
  // teem 1.12 cuts a last line that has no newline at its line buffer's
  // size (the rest is lost, and a cut comment can be nothing but unprintable
  // bytes, which airOneLinify then reads before). A header that runs to the end of the bytes holds no attached
  // data, so teem reads a copy with the newline added.
  if (!check_header_text(bytes, source) && bytes.back() != '\n') {
    terminated.reserve(bytes.size() + 1);
    terminated.append(bytes).push_back('\n');
    return terminated;
  }
  return bytes;
}

namespace {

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

}  // namespace

// teem passes data that is not gzip through as if it were raw (zlib's
// transparent mode): refuse it, as the encoding promised gzip.
void check_gzip_magic(std::string_view data, const NrrdIoState* nio, const std::string& source) {
  data = skipped(data, nio);
  if (data.size() < 2 || (unsigned char)data[0] != 0x1f || (unsigned char)data[1] != 0x8b)
    fail(ErrorKind::Format, source + ": data", "gzip data is corrupt (it does not start with the gzip magic bytes)");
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
      fail(ErrorKind::Format, source + ": data",
           "ascii value " + snippet(token, 40) + " does not fit type '" + airEnumStr(nrrdType, type) + "'");
  }
}

}  // namespace closeup::teem
