#include "host/io/dicom/data_set.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "host/core/error.h"
#include "host/io/file_io.h"
#include "host/io/volume_io.h"

namespace closeup::dicom {

namespace {

constexpr int kMaxNesting = 32;

// Where a parse error is: " at byte N" of the data set.
std::string at_byte(size_t pos) { return " at byte " + std::to_string(pos); }

std::string hex4(uint16_t v) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04X", v);
  return buf;
}

class Parser {
 public:
  explicit Parser(DicomFile& f) : f_(f) {}

  // Throws Error when the structure is broken.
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
      if (meta_end != 0 && pos > meta_end)
        fail(ErrorKind::Format, "", "file meta group is longer than its group length" + at_byte(start));
    }
    if (meta_end != 0 && pos != meta_end)
      fail(ErrorKind::Format, "", "file meta group length does not match its elements" + at_byte(pos));
    const std::string& ts = f_.transfer_syntax;
    if (meta) {
      f_.explicit_vr = ts != "1.2.840.10008.1.2";
      f_.little = ts != "1.2.840.10008.1.2.2";
      if (ts == "1.2.840.10008.1.2.1.99") {
        f_.bytes = f_.bytes.substr(0, pos) + inflate_bounded(std::string_view(f_.bytes).substr(pos), volume_memory_limit(), Deflate::Raw,
                                                          "the deflated data set");
      }
    } else {
      // No file meta (ACR-NEMA style): the byte order from the first group
      // number, explicit VR when a VR follows the tag.
      if (b.size() - pos < 8) fail(ErrorKind::Format, "", "too short for a DICOM data set" + at_byte(pos));
      const uint16_t le = u16(pos, true), be = u16(pos, false);
      if (le <= 0x0010) f_.little = true;
      else if (be <= 0x0010) f_.little = false;
      else
        fail(ErrorKind::Format, "", "not a DICOM file" + at_byte(pos));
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
  // Switches on the two letters rather than string compares: these run for
  // every element, and the fuzzer's comparison tracing makes compares costly.
  static bool is_vr(std::string_view v) {
    if (v.size() != 2) return false;
    switch (v[0]) {
      case 'A': return v[1] == 'E' || v[1] == 'S' || v[1] == 'T';
      case 'C': return v[1] == 'S';
      case 'D': return v[1] == 'A' || v[1] == 'S' || v[1] == 'T';
      case 'F': return v[1] == 'L' || v[1] == 'D';
      case 'I': return v[1] == 'S';
      case 'L': return v[1] == 'O' || v[1] == 'T';
      case 'O': return v[1] == 'B' || v[1] == 'D' || v[1] == 'F' || v[1] == 'L' || v[1] == 'V' || v[1] == 'W';
      case 'P': return v[1] == 'N';
      case 'S': return v[1] == 'H' || v[1] == 'L' || v[1] == 'Q' || v[1] == 'S' || v[1] == 'T' || v[1] == 'V';
      case 'T': return v[1] == 'M';
      case 'U': return v[1] == 'C' || v[1] == 'I' || v[1] == 'L' || v[1] == 'N' || v[1] == 'R' || v[1] == 'S' ||
                       v[1] == 'T' || v[1] == 'V';
      default: return false;
    }
  }
  // The VRs with a 4-byte length after two reserved bytes (PS3.5 7.1.2).
  static bool is_long_vr(std::string_view v) {
    if (v.size() != 2) return false;
    switch (v[0]) {
      case 'O': return v[1] == 'B' || v[1] == 'D' || v[1] == 'F' || v[1] == 'L' || v[1] == 'V' || v[1] == 'W';
      case 'S': return v[1] == 'Q' || v[1] == 'V';
      case 'U': return v[1] == 'C' || v[1] == 'N' || v[1] == 'R' || v[1] == 'T' || v[1] == 'V';
      default: return false;
    }
  }

  // One element at pos within [pos, end); returns the position after it.
  size_t element(size_t pos, size_t end, int depth, const Ctx& ctx, Element* out) {
    if (depth > kMaxNesting) fail(ErrorKind::Format, "", "sequences nested more than 32 deep" + at_byte(pos));
    if (end - pos < 8) fail(ErrorKind::Format, "", "truncated element header" + at_byte(pos));
    const uint16_t group = u16(pos, ctx.little), elem = u16(pos + 2, ctx.little);
    if (group == 0xfffe)
      fail(ErrorKind::Format, "", "item tag (FFFE," + hex4(elem) + ") outside a sequence" + at_byte(pos));
    Element el;
    size_t header = 8;
    uint32_t len;
    if (ctx.expl) {
      el.vr = f_.bytes.substr(pos + 4, 2);
      if (!is_vr(el.vr))
        fail(ErrorKind::Format, "",
             "malformed value representation of (" + hex4(group) + "," + hex4(elem) + ")" + at_byte(pos + 4));
      if (is_long_vr(el.vr)) {
        if (end - pos < 12) fail(ErrorKind::Format, "", "truncated element header" + at_byte(pos));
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
      fail(ErrorKind::Format, "",
           "element (" + hex4(group) + "," + hex4(elem) + ") claims " + std::to_string(len) + " bytes, " +
               std::to_string(end - value) + " remain" + at_byte(pos));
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
    if (depth > kMaxNesting) fail(ErrorKind::Format, "", "sequences nested more than 32 deep" + at_byte(pos));
    bool first = true;
    while (pos < end) {
      if (end - pos < 8) fail(ErrorKind::Format, "", "truncated item header" + at_byte(pos));
      const uint16_t group = u16(pos, ctx.little), elem = u16(pos + 2, ctx.little);
      const uint32_t len = u32(pos + 4, ctx.little);
      if (group != 0xfffe || (elem != 0xe000 && elem != 0xe0dd))
        fail(ErrorKind::Format, "", "expected an item tag" + at_byte(pos));
      if (elem == 0xe0dd) return pos + 8;  // sequence delimiter
      Ctx item = ctx;
      item.record = (keep_first && first) ? &f_.radiopharmaceutical : nullptr;
      first = false;
      size_t value = pos + 8;
      if (len == 0xffffffffu) {
        while (true) {  // elements up to the item delimiter (FFFE,E00D)
          if (end - value < 8) fail(ErrorKind::Format, "", "item without delimiter" + at_byte(value));
          if (u16(value, ctx.little) == 0xfffe && u16(value + 2, ctx.little) == 0xe00d) {
            value += 8;
            break;
          }
          value = element(value, end, depth + 1, item, nullptr);
        }
        pos = value;
      } else {
        if (len > end - value)
          fail(ErrorKind::Format, "", "item claims " + std::to_string(len) + " bytes" + at_byte(pos));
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

}  // namespace

DicomFile parse_data_set(std::string bytes) {
  DicomFile f;
  f.bytes = std::move(bytes);
  Parser(f).parse();
  return f;
}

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
    if (part.empty() || end != part.c_str() + part.size()) throw Error(bad());
    v.push_back(d);
    if (b == std::string::npos) break;
    start = b + 1;
  }
  if (v.size() != count) throw Error(bad());
  return v;
}

}  // namespace closeup::dicom
