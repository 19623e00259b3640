#include "host/io/dicom_io.h"

#include <gdcmDataElement.h>
#include <gdcmFragment.h>
#include <gdcmImage.h>
#include <gdcmPhotometricInterpretation.h>
#include <gdcmPixelFormat.h>
#include <gdcmSequenceOfFragments.h>
#include <gdcmTrace.h>
#include <gdcmTransferSyntax.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <string_view>
#include <tuple>

#include "host/core/error.h"
#include "host/io/volume_io.h"

namespace closeup {

namespace fs = std::filesystem;

namespace {

constexpr int kMaxScanDepth = 8;
constexpr size_t kMaxScanFiles = 100000;
constexpr int kMaxNesting = 32;

// ---------------------------------------------------------------------------
// Sources: a file on disk or bytes in memory.

struct Source {
  std::string name;             // for messages
  std::string path;             // empty for memory sources
  const std::string* memory = nullptr;
};

std::string read_file(const std::string& path) {
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec) throw Error(path + ": cannot read its size (" + ec.message() + ")");
  if (double(size) > double(volume_memory_limit()))
    throw Error(path + ": " + std::to_string(size >> 20) + " MiB, more than the memory limit");
  std::ifstream f(path, std::ios::binary);
  if (!f) throw Error(path + ": cannot open");
  std::string bytes(size_t(size), '\0');
  if (size > 0 && !f.read(bytes.data(), std::streamsize(size))) throw Error(path + ": cannot read");
  return bytes;
}

// ---------------------------------------------------------------------------
// Parsing. The data set structure is read here, not by GDCM: the Debian GDCM
// is built with assertions and has fallback parsers for broken files that
// abort or allocate whatever length a header claims. This reader checks
// every length against the bytes that remain, nests at most 32 deep, and
// records only the elements the loader reads. GDCM is used for what it is
// good at: decoding compressed pixel data (JPEG, JPEG-LS, JPEG 2000, RLE).

constexpr uint32_t tag(uint16_t g, uint16_t e) { return (uint32_t(g) << 16) | e; }

struct Element {
  std::string vr;      // two letters; empty in implicit VR
  size_t offset = 0;   // of the value in DicomFile::bytes
  size_t length = 0;
};
using ElementMap = std::map<uint32_t, Element>;

struct Fragment {
  size_t offset = 0, length = 0;
};

struct DicomFile {
  std::string bytes;             // the file; a deflated data set is replaced by its inflated bytes
  std::string transfer_syntax;   // (0002,0010); empty without file meta
  bool little = true, explicit_vr = true;
  ElementMap top;                // the top-level data set
  ElementMap radiopharmaceutical;  // first item of (0054,0016)
  bool has_pixels = false, encapsulated = false;
  size_t pixel_offset = 0, pixel_length = 0;  // native PixelData
  std::vector<Fragment> fragments;            // encapsulated, after the basic offset table
  std::string pixel_problem;     // a broken PixelData element: an Error when the slice is decoded
};

std::string hex4(uint16_t v) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04X", v);
  return buf;
}

// Inflates a deflated data set (raw deflate, PS3.5 A.5), refusing to grow past
// the memory limit.
std::string inflate_raw(std::string_view in) {
  z_stream zs{};
  if (inflateInit2(&zs, -15) != Z_OK) throw std::string("cannot inflate the deflated data set");
  const size_t cap = volume_memory_limit();
  std::string out(std::min<size_t>(cap, std::max<size_t>(in.size() * 4, 4096)), '\0');
  size_t in_pos = 0, out_pos = 0;
  std::string problem;
  while (true) {
    if (out_pos == out.size()) {
      if (out.size() >= cap) {
        problem = "the deflated data set inflates past the memory limit";
        break;
      }
      out.resize(std::min(cap, out.size() * 2));
    }
    const uInt in_chunk = uInt(std::min<size_t>(in.size() - in_pos, 1u << 30));
    const uInt out_chunk = uInt(std::min<size_t>(out.size() - out_pos, 1u << 30));
    zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data() + in_pos));
    zs.avail_in = in_chunk;
    zs.next_out = reinterpret_cast<Bytef*>(out.data() + out_pos);
    zs.avail_out = out_chunk;
    const int ret = inflate(&zs, Z_NO_FLUSH);
    in_pos += in_chunk - zs.avail_in;
    out_pos += out_chunk - zs.avail_out;
    if (ret == Z_STREAM_END) break;
    if (ret != Z_OK && ret != Z_BUF_ERROR) {
      problem = "the deflated data set is corrupt";
      break;
    }
    if (in_chunk - zs.avail_in == 0 && out_chunk - zs.avail_out == 0) {
      problem = "the deflated data set is truncated";
      break;
    }
  }
  inflateEnd(&zs);
  if (!problem.empty()) throw problem;
  out.resize(out_pos);
  return out;
}

class Parser {
 public:
  explicit Parser(DicomFile& f) : f_(f) {}

  // Throws a message (std::string) when the structure is broken.
  void parse() {
    size_t pos = 0;
    const std::string_view b = f_.bytes;
    if (b.size() >= 132 && b.substr(128, 4) == "DICM") pos = 132;
    // File meta group 0002: explicit VR little endian, whatever follows.
    bool meta = false;
    size_t meta_end = 0;
    Ctx mctx{true, true, nullptr};
    while (pos + 8 <= b.size() && u16(pos, true) == 0x0002) {
      meta = true;
      const size_t start = pos;
      const uint16_t e = u16(pos + 2, true);
      Element el;
      pos = element(pos, b.size(), 0, mctx, &el);
      if (e == 0x0000 && el.length == 4) meta_end = pos + u32(el.offset, true);
      if (e == 0x0010) f_.transfer_syntax = trimmed(el);
      if (meta_end != 0 && pos > meta_end) fail("file meta group is longer than its group length", start);
    }
    if (meta_end != 0 && pos != meta_end) fail("file meta group length does not match its elements", pos);
    const std::string& ts = f_.transfer_syntax;
    if (meta) {
      f_.explicit_vr = ts != "1.2.840.10008.1.2";
      f_.little = ts != "1.2.840.10008.1.2.2";
      if (ts == "1.2.840.10008.1.2.1.99") {
        f_.bytes = f_.bytes.substr(0, pos) + inflate_raw(std::string_view(f_.bytes).substr(pos));
      }
    } else {
      // No file meta (ACR-NEMA style): the byte order from the first group
      // number, explicit VR when a VR follows the tag.
      if (b.size() - pos < 8) fail("too short for a DICOM data set", pos);
      const uint16_t le = u16(pos, true), be = u16(pos, false);
      if (le <= 0x0010) f_.little = true;
      else if (be <= 0x0010) f_.little = false;
      else fail("not a DICOM file", pos);
      f_.explicit_vr = is_vr(std::string_view(f_.bytes).substr(pos + 4, 2));
    }
    Ctx top{f_.little, f_.explicit_vr, &f_.top};
    const size_t end = f_.bytes.size();
    while (pos < end) {
      pos = element(pos, end, 0, top, nullptr);
      if (f_.has_pixels) break;  // what follows the pixels (padding, signatures) is not read
    }
  }

 private:
  struct Ctx {
    bool little, expl;
    ElementMap* record;  // where this level's elements go (nullptr: nowhere)
  };
  DicomFile& f_;

  uint16_t u16(size_t p, bool little) const {
    const auto a = uint8_t(f_.bytes[p]), c = uint8_t(f_.bytes[p + 1]);
    return little ? uint16_t(a | (c << 8)) : uint16_t((a << 8) | c);
  }
  uint32_t u32(size_t p, bool little) const {
    const uint32_t a = uint8_t(f_.bytes[p]), c = uint8_t(f_.bytes[p + 1]), d = uint8_t(f_.bytes[p + 2]),
                   e = uint8_t(f_.bytes[p + 3]);
    return little ? (a | (c << 8) | (d << 16) | (e << 24)) : ((a << 24) | (c << 16) | (d << 8) | e);
  }
  std::string trimmed(const Element& el) const {
    std::string s = f_.bytes.substr(el.offset, el.length);
    while (!s.empty() && (s.back() == '\0' || s.back() == ' ')) s.pop_back();
    return s;
  }
  static bool is_vr(std::string_view v) {
    static const char* const vrs[] = {"AE", "AS", "AT", "CS", "DA", "DS", "DT", "FL", "FD", "IS", "LO",
                                      "LT", "OB", "OD", "OF", "OL", "OV", "OW", "PN", "SH", "SL", "SQ",
                                      "SS", "ST", "SV", "TM", "UC", "UI", "UL", "UN", "UR", "US", "UT", "UV"};
    for (const char* r : vrs)
      if (v == r) return true;
    return false;
  }
  static bool is_long_vr(std::string_view v) {
    static const char* const long_vrs[] = {"OB", "OD", "OF", "OL", "OV", "OW", "SQ", "SV", "UC", "UN", "UR", "UT", "UV"};
    for (const char* l : long_vrs)
      if (v == l) return true;
    return false;
  }
  [[noreturn]] static void fail(const std::string& why, size_t pos) {
    throw why + " at byte " + std::to_string(pos);
  }

  // One element at pos within [pos, end); returns the position after it.
  size_t element(size_t pos, size_t end, int depth, const Ctx& ctx, Element* out) {
    if (depth > kMaxNesting) fail("sequences nested more than 32 deep", pos);
    if (end - pos < 8) fail("truncated element header", pos);
    const uint16_t group = u16(pos, ctx.little), elem = u16(pos + 2, ctx.little);
    if (group == 0xfffe) fail("item tag (FFFE," + hex4(elem) + ") outside a sequence", pos);
    Element el;
    size_t header = 8;
    uint32_t len;
    if (ctx.expl) {
      el.vr = f_.bytes.substr(pos + 4, 2);
      if (!is_vr(el.vr)) fail("malformed value representation of (" + hex4(group) + "," + hex4(elem) + ")", pos + 4);
      if (is_long_vr(el.vr)) {
        if (end - pos < 12) fail("truncated element header", pos);
        header = 12;
        len = u32(pos + 8, ctx.little);
      } else {
        len = u16(pos + 6, ctx.little);
      }
    } else {
      len = u32(pos + 4, ctx.little);
    }
    const size_t value = pos + header;
    const bool top_pixels = ctx.record == &f_.top && group == 0x7fe0 && elem == 0x0010;
    el.offset = value;
    if (len == 0xffffffffu) {
      if (top_pixels) return pixel_fragments(value, end, ctx);
      // A sequence of undefined length; UN content is implicit VR little endian (CP-246).
      Ctx inner{el.vr == "UN" ? true : ctx.little, el.vr == "UN" ? false : ctx.expl, nullptr};
      const size_t after = items(value, end, depth + 1, inner, ctx.record == &f_.top && group == 0x0054 && elem == 0x0016);
      el.length = 0;
      if (ctx.record) ctx.record->emplace(tag(group, elem), el);
      return after;
    }
    if (len > end - value) {
      if (top_pixels) {
        f_.has_pixels = true;
        f_.pixel_problem = "PixelData (7FE0,0010) claims " + std::to_string(len) + " bytes, " +
                           std::to_string(end - value) + " remain";
        return end;
      }
      fail("element (" + hex4(group) + "," + hex4(elem) + ") claims " + std::to_string(len) + " bytes, " +
               std::to_string(end - value) + " remain",
           pos);
    }
    el.length = len;
    if (top_pixels) {
      f_.has_pixels = true;
      f_.pixel_offset = value;
      f_.pixel_length = len;
    } else {
      const bool starts_with_item = len >= 8 && u16(value, ctx.little) == 0xfffe && u16(value + 2, ctx.little) == 0xe000;
      if (el.vr == "SQ" || (!ctx.expl && starts_with_item))
        items(value, value + len, depth + 1, Ctx{ctx.little, ctx.expl, nullptr},
              ctx.record == &f_.top && group == 0x0054 && elem == 0x0016);
    }
    if (ctx.record) ctx.record->emplace(tag(group, elem), el);
    if (out) *out = el;
    return value + len;
  }

  // The items of a sequence from pos to its delimiter (undefined length) or
  // to `end`. With `keep_first`, the first item's elements are recorded as the
  // radiopharmaceutical item.
  size_t items(size_t pos, size_t end, int depth, Ctx ctx, bool keep_first) {
    if (depth > kMaxNesting) fail("sequences nested more than 32 deep", pos);
    bool first = true;
    while (pos < end) {
      if (end - pos < 8) fail("truncated item header", pos);
      const uint16_t group = u16(pos, ctx.little), elem = u16(pos + 2, ctx.little);
      const uint32_t len = u32(pos + 4, ctx.little);
      if (group != 0xfffe || (elem != 0xe000 && elem != 0xe0dd)) fail("expected an item tag", pos);
      if (elem == 0xe0dd) return pos + 8;  // sequence delimiter
      Ctx item = ctx;
      item.record = (keep_first && first) ? &f_.radiopharmaceutical : nullptr;
      first = false;
      size_t value = pos + 8;
      if (len == 0xffffffffu) {
        while (true) {  // elements up to the item delimiter (FFFE,E00D)
          if (end - value < 8) fail("item without delimiter", value);
          if (u16(value, ctx.little) == 0xfffe && u16(value + 2, ctx.little) == 0xe00d) {
            value += 8;
            break;
          }
          value = element(value, end, depth + 1, item, nullptr);
        }
        pos = value;
      } else {
        if (len > end - value) fail("item claims " + std::to_string(len) + " bytes", pos);
        size_t p = value;
        while (p < value + len) p = element(p, value + len, depth + 1, item, nullptr);
        pos = value + len;
      }
    }
    return pos;
  }

  // Encapsulated PixelData: the basic offset table item, then one item per
  // fragment, then the sequence delimiter. A broken structure here is the
  // pixel data's problem, not the header's.
  size_t pixel_fragments(size_t pos, size_t end, const Ctx& ctx) {
    f_.has_pixels = true;
    f_.encapsulated = true;
    bool offset_table = true;
    while (true) {
      if (end - pos < 8) {
        f_.pixel_problem = "PixelData (7FE0,0010) fragments end without a sequence delimiter";
        return end;
      }
      const uint16_t group = u16(pos, ctx.little), elem = u16(pos + 2, ctx.little);
      const uint32_t len = u32(pos + 4, ctx.little);
      if (group == 0xfffe && elem == 0xe0dd) return pos + 8;
      if (group != 0xfffe || elem != 0xe000) {
        f_.pixel_problem = "PixelData (7FE0,0010): expected a fragment item at byte " + std::to_string(pos);
        return end;
      }
      if (len > end - pos - 8) {
        f_.pixel_problem = "PixelData (7FE0,0010) fragment claims " + std::to_string(len) + " bytes, " +
                           std::to_string(end - pos - 8) + " remain";
        return end;
      }
      if (!offset_table) f_.fragments.push_back(Fragment{pos + 8, len});
      if (f_.fragments.size() > 1000000) {
        f_.pixel_problem = "PixelData (7FE0,0010) has more than a million fragments";
        return end;
      }
      offset_table = false;
      pos += 8 + len;
    }
  }
};

// Value access on a parsed file.
std::string value_string(const DicomFile& f, const ElementMap& m, uint32_t t) {
  const auto it = m.find(t);
  if (it == m.end()) return "";
  std::string s = f.bytes.substr(it->second.offset, it->second.length);
  const size_t nul = s.find('\0');
  if (nul != std::string::npos) s.resize(nul);
  while (!s.empty() && std::isspace((unsigned char)s.back())) s.pop_back();
  size_t a = 0;
  while (a < s.size() && std::isspace((unsigned char)s[a])) ++a;
  return s.substr(a);
}

std::optional<int> value_us(const DicomFile& f, const ElementMap& m, uint32_t t) {
  const auto it = m.find(t);
  if (it == m.end() || it->second.length < 2) return std::nullopt;
  const auto a = uint8_t(f.bytes[it->second.offset]), b = uint8_t(f.bytes[it->second.offset + 1]);
  return f.little ? int(a | (b << 8)) : int((a << 8) | b);
}

std::string tag_name(uint32_t t, const char* name) {
  return std::string(name) + " (" + hex4(uint16_t(t >> 16)) + "," + hex4(uint16_t(t & 0xffff)) + ")";
}

// Decimal strings "a\b\c". Empty optional when absent; throws a message when
// present but not `count` numbers.
std::optional<std::vector<double>> value_ds(const DicomFile& f, uint32_t t, const char* name, size_t count) {
  const std::string s = value_string(f, f.top, t);
  if (s.empty()) return std::nullopt;
  std::vector<double> v;
  size_t start = 0;
  auto bad = [&] {
    std::string shown = s.substr(0, 60);
    for (char& c : shown)
      if ((unsigned char)c < 0x20 || (unsigned char)c > 0x7e) c = '?';
    return tag_name(t, name) + ": '" + shown + "' is not " + std::to_string(count) + " numbers";
  };
  while (v.size() <= count) {
    const size_t b = s.find('\\', start);
    std::string part = s.substr(start, b == std::string::npos ? std::string::npos : b - start);
    while (!part.empty() && part.back() == ' ') part.pop_back();
    while (!part.empty() && part.front() == ' ') part.erase(part.begin());
    char* end = nullptr;
    const double d = std::strtod(part.c_str(), &end);
    if (part.empty() || end != part.c_str() + part.size()) throw bad();
    v.push_back(d);
    if (b == std::string::npos) break;
    start = b + 1;
  }
  if (v.size() != count) throw bad();
  return v;
}

// One slice's header, plus a problem (the first malformed tag) that only
// matters when this slice's series is loaded.
struct ParsedSlice {
  SliceHeader h;
  std::string problem;
  size_t source_index = 0;
  int bits_stored = 0, high_bit = 0, pixel_representation = 0;
  std::string photometric;
};

std::optional<ParsedSlice> parse_slice(const DicomFile& f, const std::string& source) {
  ParsedSlice p;
  SliceHeader& h = p.h;
  h.source = source;
  h.series_uid = value_string(f, f.top, tag(0x0020, 0x000e));
  const auto rows = value_us(f, f.top, tag(0x0028, 0x0010)), cols = value_us(f, f.top, tag(0x0028, 0x0011));
  if (h.series_uid.empty() || !rows || !cols || !f.has_pixels) return std::nullopt;  // not an image
  h.rows = *rows;
  h.columns = *cols;
  h.modality = value_string(f, f.top, tag(0x0008, 0x0060));
  h.description = value_string(f, f.top, tag(0x0008, 0x103e));
  h.bits_allocated = value_us(f, f.top, tag(0x0028, 0x0100)).value_or(0);
  h.samples_per_pixel = value_us(f, f.top, tag(0x0028, 0x0002)).value_or(1);
  p.bits_stored = value_us(f, f.top, tag(0x0028, 0x0101)).value_or(h.bits_allocated);
  p.high_bit = value_us(f, f.top, tag(0x0028, 0x0102)).value_or(p.bits_stored - 1);
  p.pixel_representation = value_us(f, f.top, tag(0x0028, 0x0103)).value_or(0);
  p.photometric = value_string(f, f.top, tag(0x0028, 0x0004));
  try {
    const std::string frames = value_string(f, f.top, tag(0x0028, 0x0008));
    if (!frames.empty()) {
      char* end = nullptr;
      const long n = std::strtol(frames.c_str(), &end, 10);
      if (end != frames.c_str() + frames.size() || n < 1 || n > (1 << 20))
        throw tag_name(tag(0x0028, 0x0008), "NumberOfFrames") + ": not a frame count";
      h.frames = int(n);
    }
    if (const auto v = value_ds(f, tag(0x0020, 0x0032), "ImagePositionPatient", 3)) {
      h.has_position = true;
      h.position = {(*v)[0], (*v)[1], (*v)[2]};
    }
    if (const auto v = value_ds(f, tag(0x0020, 0x0037), "ImageOrientationPatient", 6)) {
      h.has_orientation = true;
      h.row_dir = {(*v)[0], (*v)[1], (*v)[2]};
      h.col_dir = {(*v)[3], (*v)[4], (*v)[5]};
    }
    if (const auto v = value_ds(f, tag(0x0028, 0x0030), "PixelSpacing", 2)) {
      h.has_spacing = true;
      h.pixel_spacing = {(*v)[0], (*v)[1]};
    }
    if (const auto v = value_ds(f, tag(0x0018, 0x0050), "SliceThickness", 1)) h.slice_thickness = (*v)[0];
    if (const auto v = value_ds(f, tag(0x0018, 0x0088), "SpacingBetweenSlices", 1)) h.spacing_between_slices = (*v)[0];
    if (const auto v = value_ds(f, tag(0x0028, 0x1053), "RescaleSlope", 1)) h.slope = (*v)[0];
    if (const auto v = value_ds(f, tag(0x0028, 0x1052), "RescaleIntercept", 1)) h.intercept = (*v)[0];
  } catch (const std::string& why) {
    p.problem = why;
  }
  PetTags& pet = h.pet;
  pet.units = value_string(f, f.top, tag(0x0054, 0x1001));
  pet.corrected_image = value_string(f, f.top, tag(0x0028, 0x0051));
  pet.decay_correction = value_string(f, f.top, tag(0x0054, 0x1102));
  pet.patient_weight = value_string(f, f.top, tag(0x0010, 0x1030));
  pet.series_date = value_string(f, f.top, tag(0x0008, 0x0021));
  pet.series_time = value_string(f, f.top, tag(0x0008, 0x0031));
  pet.acquisition_date = value_string(f, f.top, tag(0x0008, 0x0022));
  pet.acquisition_time = value_string(f, f.top, tag(0x0008, 0x0032));
  const ElementMap& rp = f.radiopharmaceutical;
  pet.total_dose = value_string(f, rp, tag(0x0018, 0x1074));
  pet.half_life = value_string(f, rp, tag(0x0018, 0x1075));
  pet.injection_datetime = value_string(f, rp, tag(0x0018, 0x1078));
  pet.injection_time = value_string(f, rp, tag(0x0018, 0x1072));
  return p;
}

// Reads and parses a source. nullopt for a file that is not DICOM or is
// broken before its pixel data; `unreadable` says why when the file claims
// to be DICOM ("DICM" at byte 128).
std::optional<DicomFile> read_dicom(const Source& s, std::string& unreadable) {
  DicomFile f;
  f.bytes = s.memory ? *s.memory : read_file(s.path);
  const bool claims_dicom = f.bytes.size() >= 132 && f.bytes.compare(128, 4, "DICM") == 0;
  try {
    Parser(f).parse();
  } catch (const std::string& why) {
    if (claims_dicom) unreadable = why;
    return std::nullopt;
  }
  return f;
}

std::optional<ParsedSlice> read_header(const Source& s, std::string& unreadable) {
  const std::optional<DicomFile> f = read_dicom(s, unreadable);
  if (!f) return std::nullopt;
  return parse_slice(*f, s.name);
}

// ---------------------------------------------------------------------------
// Pixel data.

void quiet_gdcm() {
  static std::once_flag once;
  std::call_once(once, [] {
    // GDCM reports codec problems on stderr; ours go through Error and warn.
    gdcm::Trace::SetDebug(false);
    gdcm::Trace::SetWarning(false);
    gdcm::Trace::SetError(false);
  });
}

struct DecodedSlice {
  std::vector<char> buffer;  // rows x columns samples of pixel_size bytes, host byte order
  int pixel_size = 0, bits_stored = 0, high_bit = 0;
  bool is_signed = false;
};

DecodedSlice decode_slice(const Source& s, const ParsedSlice& p) {
  std::string unreadable;
  const std::optional<DicomFile> parsed = read_dicom(s, unreadable);
  if (!parsed) throw Error(s.name + ": " + (unreadable.empty() ? "not a DICOM file" : unreadable));
  const DicomFile& f = *parsed;
  const SliceHeader& h = p.h;
  if (!f.pixel_problem.empty()) throw Error(s.name + ": " + f.pixel_problem);
  const std::string px = "PixelData (7FE0,0010): ";
  if (p.bits_stored < 1 || p.bits_stored > h.bits_allocated || p.high_bit < p.bits_stored - 1 ||
      p.high_bit >= h.bits_allocated)
    throw Error(s.name + ": BitsStored/HighBit (0028,0101/0102): " + std::to_string(p.bits_stored) + "/" +
                std::to_string(p.high_bit) + " do not fit BitsAllocated " + std::to_string(h.bits_allocated));
  if (p.pixel_representation != 0 && p.pixel_representation != 1)
    throw Error(s.name + ": PixelRepresentation (0028,0103): " + std::to_string(p.pixel_representation));
  if (!p.photometric.empty() && p.photometric != "MONOCHROME1" && p.photometric != "MONOCHROME2")
    throw Error(s.name + ": PhotometricInterpretation (0028,0004): '" + p.photometric.substr(0, 20) +
                "' (colour images are not volumes)");
  DecodedSlice d;
  d.pixel_size = h.bits_allocated / 8;
  d.bits_stored = p.bits_stored;
  d.high_bit = p.high_bit;
  d.is_signed = p.pixel_representation == 1;
  const size_t need = size_t(h.rows) * size_t(h.columns) * size_t(d.pixel_size);
  if (!f.encapsulated) {
    if (f.pixel_length < need)
      throw Error(s.name + ": " + px + "holds " + std::to_string(f.pixel_length) + " bytes, a " +
                  std::to_string(h.columns) + "x" + std::to_string(h.rows) + " image needs " + std::to_string(need));
    d.buffer.assign(f.bytes.begin() + long(f.pixel_offset), f.bytes.begin() + long(f.pixel_offset + need));
    if (!f.little && d.pixel_size > 1)
      for (size_t i = 0; i < need; i += size_t(d.pixel_size)) std::reverse(&d.buffer[i], &d.buffer[i] + d.pixel_size);
    return d;
  }
  // Compressed: GDCM decodes the fragments of a bitmap built here from the
  // checked header, so none of the file's structure reaches GDCM's parser.
  quiet_gdcm();
  const gdcm::TransferSyntax::TSType ts = gdcm::TransferSyntax::GetTSType(f.transfer_syntax.c_str());
  if (ts == gdcm::TransferSyntax::TS_END || !gdcm::TransferSyntax(ts).IsEncapsulated())
    throw Error(s.name + ": TransferSyntaxUID (0002,0010): '" + f.transfer_syntax.substr(0, 64) +
                "' is not a compressed transfer syntax GDCM decodes");
  if (f.fragments.empty()) throw Error(s.name + ": " + px + "no compressed data");
  try {
    gdcm::Image img;
    img.SetNumberOfDimensions(2);
    img.SetDimension(0, unsigned(h.columns));
    img.SetDimension(1, unsigned(h.rows));
    img.SetPixelFormat(gdcm::PixelFormat(1, uint16_t(h.bits_allocated), uint16_t(p.bits_stored),
                                         uint16_t(p.high_bit), uint16_t(p.pixel_representation)));
    img.SetPhotometricInterpretation(p.photometric == "MONOCHROME1" ? gdcm::PhotometricInterpretation::MONOCHROME1
                                                                    : gdcm::PhotometricInterpretation::MONOCHROME2);
    img.SetTransferSyntax(gdcm::TransferSyntax(ts));
    gdcm::SmartPointer<gdcm::SequenceOfFragments> sq = new gdcm::SequenceOfFragments;
    for (const Fragment& fr : f.fragments) {
      gdcm::Fragment frag;
      frag.SetByteValue(f.bytes.data() + fr.offset, uint32_t(fr.length));
      sq->AddFragment(frag);
    }
    gdcm::DataElement pixel(gdcm::Tag(0x7fe0, 0x0010));
    pixel.SetVR(gdcm::VR::OB);
    pixel.SetValue(*sq);
    img.SetDataElement(pixel);
    if (img.GetBufferLength() != need)
      throw Error(s.name + ": " + px + "unsupported pixel format for " + std::to_string(h.bits_allocated) + " bits");
    d.buffer.resize(need);
    if (!img.GetBuffer(d.buffer.data()))
      throw Error(s.name + ": " + px + "GDCM cannot decode it (transfer syntax " + f.transfer_syntax + ")");
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(s.name + ": " + px + e.what());
  }
  return d;
}

// Sample i of a decoded slice as an integer honouring BitsStored: unsigned
// values masked, signed ones sign-extended (from the high bit).
int64_t integer_sample(const DecodedSlice& d, size_t i) {
  const char* p = d.buffer.data() + i * size_t(d.pixel_size);
  uint64_t u = 0;
  switch (d.pixel_size) {
    case 1: u = uint8_t(p[0]); break;
    case 2: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      u = v;
      break;
    }
    default: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      u = v;
    }
  }
  // Bits above the high bit may hold overlays; bits below the stored ones are unused.
  const int shift = d.high_bit + 1 - d.bits_stored;
  u >>= shift;
  const uint64_t mask = (uint64_t(1) << d.bits_stored) - 1;
  u &= mask;
  if (d.is_signed && ((u >> (d.bits_stored - 1)) & 1)) return int64_t(u) - int64_t(mask) - 1;
  return int64_t(u);
}

Modality modality_of(const std::string& m) {
  if (m == "CT") return Modality::CT;
  if (m == "PT") return Modality::PT;
  if (m == "MR") return Modality::MR;
  return Modality::Other;
}

std::string fmt(double v, int prec = 3) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", prec, v);
  return buf;
}

// ---------------------------------------------------------------------------
// Building the volume of one series.

Volume build_series(const std::vector<Source>& sources, std::vector<ParsedSlice> slices, const std::string& source,
                    const std::string& name) {
  for (const ParsedSlice& p : slices)
    if (!p.problem.empty()) throw Error(p.h.source + ": " + p.problem);
  std::vector<SliceHeader> headers;
  headers.reserve(slices.size());
  for (const ParsedSlice& p : slices) headers.push_back(p.h);
  const SeriesGeometry g = assemble_series(headers, source);

  const SliceHeader& first = headers[g.order.front()];
  const glm::ivec3 dims(first.columns, first.rows, g.nz);
  const size_t per_slice = size_t(dims.x) * size_t(dims.y);

  // Integer data with one rescale for every slice is stored exactly; per-slice
  // rescales (PET) or float data go through float physical values.
  bool same_rescale = true;
  for (const SliceHeader& h : headers) {
    if (!std::isfinite(h.slope) || !std::isfinite(h.intercept))
      throw Error(h.source + ": RescaleSlope/RescaleIntercept (0028,1053/1052): not finite");
    same_rescale = same_rescale && h.slope == first.slope && h.intercept == first.intercept;
  }
  const int bytes_alloc = std::max(1, first.bits_allocated / 8);
  const bool integer_path = same_rescale && bytes_alloc <= 2;
  check_volume_memory(source, dims, 4.0);  // int32 or float per voxel

  const Modality modality = modality_of(first.modality);
  std::vector<int32_t> ints;
  std::vector<float> floats;
  if (integer_path) ints.resize(per_slice * size_t(dims.z));
  else floats.resize(per_slice * size_t(dims.z));
  std::vector<bool> filled(size_t(dims.z), false);
  int64_t int_min = std::numeric_limits<int64_t>::max();
  float float_min = std::numeric_limits<float>::infinity();
  for (size_t k = 0; k < g.order.size(); ++k) {
    const ParsedSlice& p = slices[g.order[k]];
    const size_t z = g.slot[k];
    filled[z] = true;
    const DecodedSlice d = decode_slice(sources[p.source_index], p);
    const size_t base = z * per_slice;
    if (integer_path) {
      for (size_t i = 0; i < per_slice; ++i) {
        const int64_t v = std::clamp<int64_t>(integer_sample(d, i), std::numeric_limits<int32_t>::min(),
                                              std::numeric_limits<int32_t>::max());
        ints[base + i] = int32_t(v);
        int_min = std::min(int_min, v);
      }
    } else {
      for (size_t i = 0; i < per_slice; ++i) {
        const double v = double(integer_sample(d, i)) * p.h.slope + p.h.intercept;
        const bool ok = std::isfinite(v) && std::fabs(v) <= std::numeric_limits<float>::max();
        floats[base + i] = ok ? float(v) : std::numeric_limits<float>::quiet_NaN();
        if (ok) float_min = std::min(float_min, float(v));
      }
    }
  }
  // Missing slices hold the series minimum.
  for (size_t z = 0; z < filled.size(); ++z) {
    if (filled[z]) continue;
    if (integer_path) std::fill_n(ints.begin() + z * per_slice, per_slice, int32_t(int_min));
    else std::fill_n(floats.begin() + z * per_slice, per_slice, std::isfinite(float_min) ? float_min : 0.0f);
  }
  Volume v = integer_path
                 ? make_volume<int32_t>(name, modality, dims, g.index_to_world, ints.data(), first.slope, first.intercept)
                 : make_volume<float>(name, modality, dims, g.index_to_world, floats.data());

  if (modality == Modality::CT) {
    v.units = "HU";
  } else if (modality == Modality::PT) {
    PetTags tags = first.pet;
    // The earliest acquisition time of the series is its scan start.
    std::optional<double> earliest;
    for (const SliceHeader& h : headers) {
      const auto d = dicom_date_seconds(h.pet.acquisition_date);
      const auto t = dicom_time_seconds(h.pet.acquisition_time);
      if (d && t && (!earliest || *d + *t < *earliest)) {
        earliest = *d + *t;
        tags.acquisition_date = h.pet.acquisition_date;
        tags.acquisition_time = h.pet.acquisition_time;
      }
    }
    const SuvFactor suv = body_weight_suv_factor(tags);
    if (tags.units == "GML") {
      v.units = "SUVbw";
      v.suv_factor = 1.0;
    } else {
      v.units = tags.units == "BQML" ? "Bq/ml" : "";
      v.suv_factor = suv.factor;
      if (suv.factor == 0.0) warn(source + ": no SUV for PET series '" + name + "': " + suv.problem);
    }
  }
  return v;
}

struct Scan {
  std::vector<Source> sources;
  std::vector<ParsedSlice> slices;
  size_t unreadable = 0;
  std::string first_unreadable;
};

void scan_sources(Scan& scan) {
  for (size_t i = 0; i < scan.sources.size(); ++i) {
    std::string bad;
    std::optional<ParsedSlice> p = read_header(scan.sources[i], bad);
    if (!bad.empty()) {
      if (scan.unreadable++ == 0) scan.first_unreadable = scan.sources[i].name + ": " + bad;
    }
    if (!p) continue;
    p->source_index = i;
    scan.slices.push_back(std::move(*p));
  }
}

Scan scan_folder(const std::string& dir) {
  quiet_gdcm();
  Scan scan;
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw Error(dir + ": no such file or directory");
  if (fs::is_regular_file(dir, ec)) {
    scan.sources.push_back(Source{dir, dir, nullptr});
  } else {
    if (!fs::is_directory(dir, ec)) throw Error(dir + ": neither a folder nor a file");
    std::vector<std::string> files;
    fs::recursive_directory_iterator it(dir, fs::directory_options::skip_permission_denied, ec), end;
    if (ec) throw Error(dir + ": cannot list (" + ec.message() + ")");
    for (; it != end; it.increment(ec)) {
      if (ec) break;
      if (it.depth() >= kMaxScanDepth) it.disable_recursion_pending();
      if (!it->is_regular_file(ec)) continue;
      files.push_back(it->path().string());
      if (files.size() > kMaxScanFiles)
        throw Error(dir + ": more than " + std::to_string(kMaxScanFiles) + " files; name a smaller folder");
    }
    std::sort(files.begin(), files.end());
    for (const std::string& f : files) scan.sources.push_back(Source{f, f, nullptr});
  }
  scan_sources(scan);
  return scan;
}

std::map<std::string, std::vector<ParsedSlice>> group_by_series(const std::vector<ParsedSlice>& slices) {
  std::map<std::string, std::vector<ParsedSlice>> g;
  for (const ParsedSlice& p : slices) g[p.h.series_uid].push_back(p);
  return g;
}

Volume pick_and_build(const Scan& scan, const std::string& uid, const std::string& source, const std::string& name) {
  auto groups = group_by_series(scan.slices);
  if (groups.empty()) {
    if (scan.unreadable > 0) throw Error(scan.first_unreadable);
    throw Error(source + ": no DICOM image series found");
  }
  std::string chosen = uid;
  if (chosen.empty()) {
    if (groups.size() > 1) {
      std::string list;
      for (const auto& [u, s] : groups) {
        list += (list.empty() ? "" : ", ") + u + " (" + s.front().h.modality + ", " + std::to_string(s.size()) + " files)";
        if (list.size() > 400) {
          list += ", ...";
          break;
        }
      }
      throw Error(source + ": holds " + std::to_string(groups.size()) +
                  " series; name one as DIR#SeriesInstanceUID (see `closeup series DIR`): " + list);
    }
    chosen = groups.begin()->first;
  }
  const auto it = groups.find(chosen);
  if (it == groups.end()) throw Error(source + ": no series with SeriesInstanceUID " + chosen);
  if (scan.unreadable > 0)
    warn(source + ": " + std::to_string(scan.unreadable) + " broken DICOM file(s) skipped (" +
         scan.first_unreadable + ")");
  return build_series(scan.sources, it->second, source, name);
}

}  // namespace

// ---------------------------------------------------------------------------

SeriesGeometry assemble_series(const std::vector<SliceHeader>& slices, const std::string& source) {
  if (slices.empty()) throw Error(source + ": series holds no slices");
  const SliceHeader& a = slices.front();
  auto fail = [&](const SliceHeader& s, const std::string& why) { throw Error(s.source + ": " + why); };

  // Every slice must look like the first.
  for (const SliceHeader& s : slices) {
    if (s.rows < 1 || s.columns < 1) fail(s, "Rows/Columns (0028,0010/0011): image is empty");
    if (s.frames != 1)
      fail(s, "NumberOfFrames (0028,0008): " + std::to_string(s.frames) +
                  " frames; multi-frame files are not supported (export single-frame slices)");
    if (s.samples_per_pixel != 1)
      fail(s, "SamplesPerPixel (0028,0002): " + std::to_string(s.samples_per_pixel) + " (colour images are not volumes)");
    if (s.bits_allocated != 8 && s.bits_allocated != 16 && s.bits_allocated != 32)
      fail(s, "BitsAllocated (0028,0100): " + std::to_string(s.bits_allocated) + " is not 8, 16 or 32");
    if (s.rows != a.rows || s.columns != a.columns)
      fail(s, "mixed sizes in one series: " + std::to_string(s.columns) + "x" + std::to_string(s.rows) + " here, " +
                  std::to_string(a.columns) + "x" + std::to_string(a.rows) + " in " + a.source);
    if (s.bits_allocated != a.bits_allocated)
      fail(s, "mixed BitsAllocated in one series: " + std::to_string(s.bits_allocated) + " here, " +
                  std::to_string(a.bits_allocated) + " in " + a.source);
    if (!s.has_position) fail(s, "ImagePositionPatient (0020,0032) missing (not a cross-sectional image)");
    if (!s.has_orientation) fail(s, "ImageOrientationPatient (0020,0037) missing (not a cross-sectional image)");
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(s.position[c])) fail(s, "ImagePositionPatient (0020,0032): not finite");
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(s.row_dir[c]) || !std::isfinite(s.col_dir[c]))
        fail(s, "ImageOrientationPatient (0020,0037): not finite");
    if (s.has_spacing && !(s.pixel_spacing.x > 0 && s.pixel_spacing.y > 0 && std::isfinite(s.pixel_spacing.x) &&
                           std::isfinite(s.pixel_spacing.y)))
      fail(s, "PixelSpacing (0028,0030): " + fmt(s.pixel_spacing.x, 6) + "\\" + fmt(s.pixel_spacing.y, 6) +
                  " must be > 0");
  }
  const double rl = glm::length(a.row_dir), cl = glm::length(a.col_dir);
  if (!(rl > 1e-6 && cl > 1e-6)) fail(a, "ImageOrientationPatient (0020,0037): zero direction");
  const glm::dvec3 r = a.row_dir / rl, c = a.col_dir / cl;
  if (std::fabs(glm::dot(r, c)) > 1e-3)
    fail(a, "ImageOrientationPatient (0020,0037): row and column directions are not orthogonal");
  const glm::dvec3 n = glm::normalize(glm::cross(r, c));
  glm::dvec2 ps = a.has_spacing ? a.pixel_spacing : glm::dvec2(1.0);
  if (!a.has_spacing) warn(a.source + ": PixelSpacing (0028,0030) missing; 1 mm assumed");
  for (const SliceHeader& s : slices) {
    const double sr = glm::length(s.row_dir), sc = glm::length(s.col_dir);
    if (!(sr > 1e-6 && sc > 1e-6)) fail(s, "ImageOrientationPatient (0020,0037): zero direction");
    if (glm::length(s.row_dir / sr - r) > 1e-4 || glm::length(s.col_dir / sc - c) > 1e-4)
      fail(s, "mixed orientations in one series: ImageOrientationPatient (0020,0037) differs from " + a.source);
    const glm::dvec2 sps = s.has_spacing ? s.pixel_spacing : glm::dvec2(1.0);
    if (std::fabs(sps.x - ps.x) > 1e-4 * ps.x || std::fabs(sps.y - ps.y) > 1e-4 * ps.y)
      fail(s, "mixed pixel spacings in one series: PixelSpacing (0028,0030) differs from " + a.source);
  }

  // Sort along the normal.
  SeriesGeometry g;
  const size_t count = slices.size();
  std::vector<double> d(count);
  for (size_t i = 0; i < count; ++i) d[i] = glm::dot(n, slices[i].position);
  g.order.resize(count);
  for (size_t i = 0; i < count; ++i) g.order[i] = i;
  std::stable_sort(g.order.begin(), g.order.end(), [&](size_t x, size_t y) { return d[x] < d[y]; });

  const glm::dvec3 col_x = r * ps.y, col_y = c * ps.x;  // PixelSpacing = (row spacing, column spacing)
  glm::dvec3 step;
  const SliceHeader& s0 = slices[g.order.front()];
  if (count == 1) {
    double t = s0.spacing_between_slices > 0 ? s0.spacing_between_slices
             : s0.slice_thickness > 0       ? s0.slice_thickness
                                            : std::min(ps.x, ps.y);
    if (!std::isfinite(t) || t <= 0) t = std::min(ps.x, ps.y);
    step = n * t;
    g.spacing = t;
    g.slot = {0};
    g.nz = 1;
  } else {
    std::vector<double> gaps(count - 1);
    for (size_t i = 0; i + 1 < count; ++i) {
      gaps[i] = d[g.order[i + 1]] - d[g.order[i]];
      if (!(gaps[i] > 1e-3))
        throw Error(slices[g.order[i + 1]].source + ": ImagePositionPatient (0020,0032): at the same position as " +
                    slices[g.order[i]].source + " (several images per position: echoes or time points?)");
    }
    std::vector<double> sorted = gaps;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double median = sorted[sorted.size() / 2];
    const double span = d[g.order.back()] - d[g.order.front()];
    if (!std::isfinite(span) || !(span > 0)) throw Error(source + ": ImagePositionPatient (0020,0032): no extent");
    // Missing slices: a gap of about twice the median or more. When every gap
    // is close to a whole number of median steps, the slices keep their true
    // positions and the missing ones are filled with the series minimum (so
    // a MIP ignores them); otherwise the mean spacing is used.
    size_t missing = 0;
    bool multiples = true;
    std::string first_gap;
    std::vector<double> steps(count - 1, 1.0);  // median steps per gap
    for (size_t i = 0; i + 1 < count; ++i) {
      const double k = std::round(gaps[i] / median);
      steps[i] = std::clamp(k, 1.0, 1e9);
      multiples = multiples && std::fabs(gaps[i] / median - k) < 0.2;
      if (gaps[i] > 1.5 * median) {
        missing += size_t(steps[i]) - 1;
        if (first_gap.empty())
          first_gap = "a gap of " + fmt(gaps[i]) + " mm between " + slices[g.order[i]].source + " and " +
                      slices[g.order[i + 1]].source;
      }
    }
    const bool fill = missing > 0 && multiples && missing <= 4 * count + 16;
    g.slot.assign(count, 0);
    for (size_t i = 1; i < count; ++i) g.slot[i] = g.slot[i - 1] + (fill ? size_t(steps[i - 1]) : 1);
    g.nz = int(g.slot.back() + 1);
    const double mean = span / double(g.nz - 1);
    if (missing > 0)
      warn(source + ": about " + std::to_string(missing) + " missing slice(s) (" + first_gap + ", median spacing " +
           fmt(median) + " mm); " +
           (fill ? "filled with the series minimum, the other slices keep their positions"
                 : "the mean spacing " + fmt(mean) + " mm is used, so slices in between are misplaced"));
    // Uneven spacing: steps that differ from their place on the regular grid.
    double worst = 0.0;
    for (size_t i = 0; i + 1 < count; ++i)
      worst = std::max(worst, std::fabs(gaps[i] - double(g.slot[i + 1] - g.slot[i]) * mean));
    const double tol = std::max(0.01, 0.01 * mean);
    if (worst > tol && (missing == 0 || fill))
      warn(source + ": uneven slice spacing (steps differ from the mean " + fmt(mean) + " mm by up to " + fmt(worst) +
           " mm); the mean is used");
    // Gantry tilt: the step between slices leaves the normal.
    const glm::dvec3 total = slices[g.order.back()].position - s0.position;
    const double along = glm::dot(total, n);
    const glm::dvec3 inplane = total - n * along;
    const double tilt = std::atan2(glm::length(inplane), along) * 180.0 / 3.14159265358979323846;
    if (std::fabs(tilt) > 0.05) {
      warn(source + ": gantry tilt of " + fmt(tilt, 2) +
           " degrees; the volume is sheared so every slice stays at its position");
      step = total / double(g.nz - 1);
    } else {
      step = n * mean;
    }
    // Every slice must lie on the line through the first along the step.
    const double tol_inplane = 0.5 * std::min(ps.x, ps.y);
    for (size_t i = 0; i < count; ++i) {
      const SliceHeader& s = slices[g.order[i]];
      const glm::dvec3 rel = s.position - s0.position;
      const double t = glm::dot(rel, n) / glm::dot(step, n);
      const glm::dvec3 off = rel - step * t;
      if (glm::length(off) > tol_inplane)
        throw Error(s.source + ": ImagePositionPatient (0020,0032): " + fmt(glm::length(off)) +
                    " mm off the line of the other slices (not one stack)");
    }
    g.spacing = mean;
  }

  // LPS -> RAS: negate x and y.
  const glm::dvec3 flip(-1, -1, 1);
  glm::dmat4 m(1.0);
  m[0] = glm::dvec4(col_x * flip, 0.0);
  m[1] = glm::dvec4(col_y * flip, 0.0);
  m[2] = glm::dvec4(step * flip, 0.0);
  m[3] = glm::dvec4(s0.position * flip, 1.0);
  validate_geometry(source, glm::ivec3(a.columns, a.rows, g.nz), m);
  g.index_to_world = m;
  return g;
}

std::vector<SeriesInfo> list_series(const std::string& dir) {
  const Scan scan = scan_folder(dir);
  std::vector<SeriesInfo> out;
  for (const auto& [uid, slices] : group_by_series(scan.slices)) {
    SeriesInfo s;
    const SliceHeader& h = slices.front().h;
    s.uid = uid;
    s.modality = h.modality;
    s.description = h.description;
    s.folder = fs::path(h.source).parent_path().string();
    s.files = int(slices.size());
    s.dims = glm::ivec3(h.columns, h.rows, s.files);
    out.push_back(s);
  }
  std::sort(out.begin(), out.end(), [](const SeriesInfo& x, const SeriesInfo& y) {
    return std::tie(x.folder, x.description, x.uid) < std::tie(y.folder, y.description, y.uid);
  });
  return out;
}

std::string format_series_table(const std::string& dir, const std::vector<SeriesInfo>& series) {
  std::ostringstream o;
  if (series.empty()) {
    o << dir << ": no DICOM image series\n";
    return o.str();
  }
  o << "modality  dims          files  description / --volume spec\n";
  for (const SeriesInfo& s : series) {
    char line[64];
    std::snprintf(line, sizeof line, "%-8s  %4dx%4dx%-4d %5d  ", s.modality.substr(0, 8).c_str(), s.dims.x, s.dims.y,
                  s.dims.z, s.files);
    o << line << (s.description.empty() ? "(no description)" : s.description) << "\n"
      << "          " << dir << "#" << s.uid << "\n";
  }
  return o.str();
}

Volume load_dicom_series(const std::string& spec, const std::string& name) {
  std::string dir = spec, uid;
  std::error_code ec;
  const size_t hash = spec.rfind('#');
  if (!fs::exists(spec, ec) && hash != std::string::npos) {
    dir = spec.substr(0, hash);
    uid = spec.substr(hash + 1);
  }
  const Scan scan = scan_folder(dir);
  return pick_and_build(scan, uid, dir, name);
}

Volume load_dicom_memory(const std::vector<std::string>& files, const std::string& series_uid,
                         const std::string& source, const std::string& name) {
  quiet_gdcm();
  Scan scan;
  for (size_t i = 0; i < files.size(); ++i)
    scan.sources.push_back(Source{source + "[" + std::to_string(i) + "]", "", &files[i]});
  scan_sources(scan);
  return pick_and_build(scan, series_uid, source, name);
}

}  // namespace closeup
