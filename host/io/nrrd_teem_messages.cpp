#include "host/io/nrrd_teem_messages.h"

#include <teem/biff.h>
#include <teem/nrrd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <utility>
#include <vector>

#include "host/core/error.h"

namespace closeup::teem {

namespace {

namespace fs = std::filesystem;

std::string snippet(const std::string& s, size_t n) { return printable_snippet(s, n); }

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

bool has(const std::string& s, const char* part) { return s.find(part) != std::string::npos; }

// One message being reworded: teem's innermost reason, the field it was
// reading and the bytes the header needs.
struct Message {
  std::string field, why;
  size_t need = 0;
};

// teem's messages and ours, in order: the first rule that recognises the
// message rewrites it (and may name another field).
using Rule = bool (*)(Message&);
const Rule kRules[] = {
    [](Message& m) {
      unsigned long long got = 0, size = 0, want = 0;
      if (std::sscanf(m.why.c_str(), "fread got only %llu %llu-sized things, not %llu", &got, &size, &want) != 3)
        return false;
      m.why = "holds " + std::to_string(got * size) + " bytes, the header needs " + std::to_string(want * size);
      return true;
    },
    [](Message& m) {
      unsigned long long got = 0, want = 0;
      if (std::sscanf(m.why.c_str(), "expected %llu bytes but received %llu", &want, &got) != 2) return false;
      m.why = "gzip data holds " + std::to_string(got) + " bytes, the header needs " + std::to_string(want);
      return true;
    },
    [](Message& m) {
      if (!has(m.why, "BZFILE: SEQUENCE_ERROR") && !has(m.why, "UNEXPECTED_EOF")) return false;
      m.why = "bzip2 data holds fewer bytes than the " + std::to_string(m.need) + " the header needs";
      return true;
    },
    [](Message& m) {
      if (!has(m.why, "BZFILE")) return false;
      m.why = "bzip2 data is corrupt (" + snippet(m.why, 60) + ")";
      return true;
    },
    [](Message& m) {
      if (m.field != "data" || !has(m.why, "gz")) return false;
      m.why = "gzip data is corrupt (" + snippet(m.why, 60) + ")";
      return true;
    },
    [](Message& m) {
      unsigned elem = 0, total = 0;
      if (std::sscanf(m.why.c_str(), "couldn't parse element %u of %u", &elem, &total) != 2) return false;
      m.why = has(m.why, "(") ? "ascii value " + std::to_string(elem - 1) + " " +
                                    snippet(m.why.substr(m.why.find('(')), 40) + " is not a number"
                              : "holds " + std::to_string(elem - 1) + " ascii values, the header needs " +
                                    std::to_string(total);
      return true;
    },
    [](Message& m) {
      // A detached data file: say what is wrong with it.
      if (m.why.rfind("couldn't open \"", 0) != 0 || m.why.find('"', 14) == std::string::npos) return false;
      const std::string path = m.why.substr(14, m.why.find('"', 14) - 14);
      std::error_code ec;
      m.field = "data file";
      m.why = path + (!fs::exists(path, ec)            ? ": no such file or directory"
                      : !fs::is_regular_file(path, ec) ? ": is not a regular file"
                                                       : ": cannot be read");
      return true;
    },
    [](Message& m) {
      if (!has(m.why, "no \"data file\" given")) return false;
      m.field = "data";
      m.why = "no blank line ends the header and no data file is named";
      return true;
    },
    [](Message& m) {
      if (!has(m.why, "too large to be represented")) return false;
      m.why = "the voxel count overflows: more than 2^31 voxels";
      return true;
    },
    [](Message& m) {
      if (!has(m.why, "size is zero")) return false;
      m.why = snippet(m.why, 20) + ": every size must be >= 1";
      return true;
    },
    [](Message& m) {
      if (m.field != "spacings" || !has(m.why, "invalid")) return false;
      m.why = snippet(m.why, 40) + ": must be > 0";
      return true;
    },
    [](Message& m) {
      if (!has(m.why, "space vector coefficients must be consistent")) return false;
      m.why = "a vector mixes numbers with NaN or inf: not finite";
      return true;
    },
    [](Message& m) {
      if (m.field != "type") return false;
      m.why = "unknown data type (" + snippet(m.why, 60) + ")";
      return true;
    },
    [](Message& m) {
      if (m.field != "encoding") return false;
      m.why = "unsupported encoding (" + snippet(m.why, 60) + ")";
      return true;
    },
    [](Message& m) {
      if (!has(m.why, "require endian info")) return false;
      m.field = "endian";
      m.why = "missing (" + snippet(m.why, 60) + ")";
      return true;
    },
};

}  // namespace

void fail_from_biff(const std::string& source, size_t need) {
  const std::vector<std::string> lines = take_biff();
  Message m{"header", "teem could not read it", need};
  // The field: the innermost header parser teem names, or what it was reading.
  for (const std::string& l : lines) {
    const auto [fn, msg] = biff_parts(l);
    if (fn.rfind("_nrrdReadNrrdParse_", 0) == 0) {
      m.field = fn.substr(19);
      std::replace(m.field.begin(), m.field.end(), '_', ' ');
    }
    if (msg.rfind("already set field ", 0) == 0) fail(ErrorKind::Format, source + ": " + msg.substr(18), "given twice");
    if (has(msg, "couldn't skip lines")) m.field = "line skip";
    if (has(msg, "couldn't skip bytes")) m.field = "byte skip";
    if (fn.rfind("_nrrdEncoding", 0) == 0) m.field = "data";
  }
  if (!lines.empty()) m.why = biff_parts(lines.back()).second;
  if (std::none_of(std::begin(kRules), std::end(kRules), [&](Rule r) { return r(m); })) m.why = snippet(m.why, 100);
  fail(ErrorKind::Format, source + ": " + m.field, m.why);
}

}  // namespace closeup::teem
