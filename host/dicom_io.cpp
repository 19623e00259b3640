#include "host/dicom_io.h"

#include <gdcmDataSet.h>
#include <gdcmImage.h>
#include <gdcmImageReader.h>
#include <gdcmReader.h>
#include <gdcmSequenceOfItems.h>
#include <gdcmTrace.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <streambuf>
#include <tuple>
#include <string_view>

#include "host/error.h"
#include "host/volume_io.h"

namespace closeup {

namespace fs = std::filesystem;

namespace {

constexpr int kMaxScanDepth = 8;
constexpr size_t kMaxScanFiles = 100000;

// ---------------------------------------------------------------------------
// Sources: a file on disk or bytes in memory, read whole into memory so the
// structure check below sees every byte GDCM will.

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

// A read-only istream over memory without copying it; GDCM seeks.
class MemoryBuf : public std::streambuf {
 public:
  MemoryBuf(const char* p, size_t n) {
    char* b = const_cast<char*>(p);
    setg(b, b, b + n);
  }

 protected:
  pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode which) override {
    if (!(which & std::ios_base::in)) return pos_type(off_type(-1));
    off_type base = dir == std::ios_base::beg ? 0 : dir == std::ios_base::cur ? gptr() - eback() : egptr() - eback();
    const off_type target = base + off;
    if (target < 0 || target > egptr() - eback()) return pos_type(off_type(-1));
    setg(eback(), eback() + target, egptr());
    return pos_type(target);
  }
  pos_type seekpos(pos_type pos, std::ios_base::openmode which) override {
    return seekoff(off_type(pos), std::ios_base::beg, which);
  }
};

// ---------------------------------------------------------------------------
// Structure check. GDCM allocates every element at the length its header
// claims before reading it, and recurses into nested sequences without a
// limit. Walking the element headers first (lengths within the bytes that
// remain, nesting at most 32 deep) bounds what GDCM can allocate by the file
// size. Deflated data sets cannot be walked without inflating and are
// passed on as they are.

class Walker {
 public:
  explicit Walker(std::string_view b) : b_(b) {}

  // Empty when fine, else why not. With header_only, the walk stops at the
  // top-level PixelData element (what gdcm::Reader::ReadUpToTag reads).
  std::string check(bool header_only) {
    try {
      size_t pos = 0;
      if (b_.size() >= 132 && b_.substr(128, 4) == "DICM") pos = 132;
      // File meta group 0002: always explicit VR little endian.
      std::string ts;
      bool meta = false;
      little_ = true;
      explicit_ = true;
      size_t meta_end = 0;  // from the group length (0002,0000), when given
      while (pos + 8 <= b_.size() && u16(pos) == 0x0002) {
        meta = true;
        const size_t start = pos;
        const uint16_t elem = u16(pos + 2);
        pos = element(pos, b_.size(), 0, false);
        if (elem == 0x0000 && pos - start == 12) meta_end = pos + u32(start + 8);
        if (meta_end != 0 && pos > meta_end) fail("file meta group is longer than its group length", start);
        if (elem == 0x0010) {
          const size_t hdr = is_long_vr(b_.substr(start + 4, 2)) ? 12 : 8;
          ts = std::string(b_.substr(start + hdr, pos - start - hdr));
          while (!ts.empty() && (ts.back() == '\0' || ts.back() == ' ')) ts.pop_back();
        }
      }
      if (meta_end != 0 && pos != meta_end) fail("file meta group length does not match its elements", pos);
      if (meta) {
        if (ts == "1.2.840.10008.1.2.1.99") {
          // Deflated: walk what GDCM will inflate (zlib gives GDCM the same
          // bytes), capped like every volume allocation.
          const std::string inflated = inflate_raw(b_.substr(pos));
          Walker inner(inflated);
          inner.explicit_ = true;
          inner.little_ = true;
          size_t p = 0;
          while (p < inflated.size()) {
            if (header_only && inner.pixel_data_at(p)) return "";
            p = inner.element(p, inflated.size(), 0, false);
          }
          return "";
        }
        explicit_ = ts != "1.2.840.10008.1.2";
        little_ = ts != "1.2.840.10008.1.2.2";
      } else {
        // No meta: guess as GDCM does, from the first element.
        if (pos + 8 > b_.size()) return "file is too short for a DICOM data set";
        const uint16_t g = u16(pos);
        const uint16_t swapped = uint16_t((g >> 8) | (g << 8));
        if (g > 0x00ff && swapped <= 0x00ff) little_ = false;
        explicit_ = is_vr(b_.substr(pos + 4, 2));
      }
      while (pos < b_.size()) {
        if (header_only && pixel_data_at(pos)) break;
        pos = element(pos, b_.size(), 0, false);
      }
      return "";
    } catch (const std::string& why) {
      return why;
    }
  }

 private:
  std::string_view b_;
  bool little_ = true, explicit_ = true;

  uint16_t u16(size_t p) const {
    const auto a = uint8_t(b_[p]), c = uint8_t(b_[p + 1]);
    return little_ ? uint16_t(a | (c << 8)) : uint16_t((a << 8) | c);
  }
  uint32_t u32(size_t p) const {
    const uint32_t a = uint8_t(b_[p]), c = uint8_t(b_[p + 1]), d = uint8_t(b_[p + 2]), e = uint8_t(b_[p + 3]);
    return little_ ? (a | (c << 8) | (d << 16) | (e << 24)) : ((a << 24) | (c << 16) | (d << 8) | e);
  }
  // The value representations of PS3.5 6.2 (GDCM has fallback parsers with
  // asserts for anything else).
  static bool is_vr(std::string_view v) {
    static const char* const vrs[] = {"AE", "AS", "AT", "CS", "DA", "DS", "DT", "FL", "FD", "IS", "LO",
                                      "LT", "OB", "OD", "OF", "OL", "OV", "OW", "PN", "SH", "SL", "SQ",
                                      "SS", "ST", "SV", "TM", "UC", "UI", "UL", "UN", "UR", "US", "UT", "UV"};
    for (const char* r : vrs)
      if (v == r) return true;
    return false;
  }
  static bool is_long_vr(std::string_view v) {
    static const char* const long_vrs[] = {"OB", "OW", "OF", "SQ", "UT", "UN", "OD", "OL", "UC", "UR", "OV", "SV", "UV"};
    for (const char* l : long_vrs)
      if (v == l) return true;
    return false;
  }
  // True at a top-level PixelData element; its tag, VR and length (which
  // GDCM reads even when it stops there) are checked, its value is not.
  bool pixel_data_at(size_t pos) const {
    if (b_.size() - pos < 4 || u16(pos) != 0x7fe0 || u16(pos + 2) != 0x0010) return false;
    if (b_.size() - pos < 12) fail("truncated element header", pos);
    if (explicit_) {
      if (!is_vr(b_.substr(pos + 4, 2)) || !is_long_vr(b_.substr(pos + 4, 2)))
        fail("malformed value representation", pos + 4);
      if (b_[pos + 6] != 0 || b_[pos + 7] != 0) fail("reserved bytes are not zero", pos + 6);
    }
    return true;
  }

  static std::string inflate_raw(std::string_view in) {
    z_stream zs{};
    if (inflateInit2(&zs, -15) != Z_OK) fail("cannot inflate the deflated data set", 0);
    const size_t cap = volume_memory_limit();
    std::string out(std::min<size_t>(cap, std::max<size_t>(in.size() * 4, 4096)), '\0');
    size_t in_pos = 0, out_pos = 0;
    int ret = Z_OK;
    while (ret != Z_STREAM_END) {
      if (out_pos == out.size()) {
        if (out.size() >= cap) {
          inflateEnd(&zs);
          fail("deflated data set inflates past the memory limit", 0);
        }
        out.resize(std::min(cap, out.size() * 2));
      }
      const uInt in_chunk = uInt(std::min<size_t>(in.size() - in_pos, 1u << 30));
      const uInt out_chunk = uInt(std::min<size_t>(out.size() - out_pos, 1u << 30));
      zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data() + in_pos));
      zs.avail_in = in_chunk;
      zs.next_out = reinterpret_cast<Bytef*>(out.data() + out_pos);
      zs.avail_out = out_chunk;
      ret = inflate(&zs, Z_NO_FLUSH);
      in_pos += in_chunk - zs.avail_in;
      out_pos += out_chunk - zs.avail_out;
      if (ret != Z_OK && ret != Z_STREAM_END) {
        inflateEnd(&zs);
        fail("deflated data set is corrupt", in_pos);
      }
      if (ret == Z_OK && in_chunk - zs.avail_in == 0 && out_chunk - zs.avail_out == 0) {
        inflateEnd(&zs);
        fail("deflated data set is truncated", in_pos);
      }
    }
    inflateEnd(&zs);
    out.resize(out_pos);
    return out;
  }

  [[noreturn]] static void fail(const std::string& why, size_t pos) {
    throw why + " at byte " + std::to_string(pos);
  }

  // One element at pos (within [pos, end)); returns the position after it.
  size_t element(size_t pos, size_t end, int depth, bool implicit_here) {
    if (depth > 32) fail("sequences nested more than 32 deep", pos);
    if (end - pos < 8) fail("truncated element header", pos);
    const uint16_t group = u16(pos), elem = u16(pos + 2);
    const bool expl = explicit_ && !implicit_here && group != 0xfffe;
    size_t header = 8;
    uint32_t len;
    std::string_view vr;
    if (expl) {
      vr = b_.substr(pos + 4, 2);
      if (!is_vr(vr)) fail("malformed value representation", pos + 4);
      if (is_long_vr(vr)) {
        if (end - pos < 12) fail("truncated element header", pos);
        if (b_[pos + 6] != 0 || b_[pos + 7] != 0) fail("reserved bytes are not zero", pos + 6);
        header = 12;
        len = u32(pos + 8);
      } else {
        len = u16(pos + 6);
      }
    } else {
      len = u32(pos + 4);
    }
    const size_t value = pos + header;
    if (len == 0xffffffffu) {
      // Undefined length: a sequence, or encapsulated pixel data (fragments,
      // not data sets). UN content is implicit VR little endian.
      const bool pixels = group == 0x7fe0 && elem == 0x0010;
      return items(value, end, depth + 1, pixels, implicit_here || vr == "UN");
    }
    if (len > end - value)
      fail("element (" + hex(group) + "," + hex(elem) + ") claims " + std::to_string(len) + " bytes, " +
               std::to_string(end - value) + " remain",
           pos);
    const bool starts_with_item = len >= 8 && u16(value) == 0xfffe && u16(value + 2) == 0xe000;
    if (vr == "SQ" || (!expl && starts_with_item)) items(value, value + len, depth + 1, false, implicit_here);
    return value + len;
  }

  // Items of a sequence from pos up to its delimiter or `end`.
  size_t items(size_t pos, size_t end, int depth, bool fragments, bool implicit_here) {
    if (depth > 32) fail("sequences nested more than 32 deep", pos);
    while (pos < end) {
      if (end - pos < 8) fail("truncated item header", pos);
      const uint16_t group = u16(pos), elem = u16(pos + 2);
      const uint32_t len = u32(pos + 4);
      if (group != 0xfffe) fail("expected an item tag", pos);
      if (elem == 0xe0dd) return pos + 8;  // sequence delimiter
      if (elem != 0xe000) fail("expected an item tag", pos);
      size_t value = pos + 8;
      if (len == 0xffffffffu) {
        if (fragments) fail("pixel data fragment of undefined length", pos);
        // Elements up to the item delimiter (FFFE,E00D).
        while (true) {
          if (end - value < 8) fail("item without delimiter", value);
          if (u16(value) == 0xfffe && u16(value + 2) == 0xe00d) {
            value += 8;
            break;
          }
          value = element(value, end, depth + 1, implicit_here);
        }
        pos = value;
      } else {
        if (len > end - value) fail("item claims " + std::to_string(len) + " bytes", pos);
        if (!fragments) {
          size_t p = value;
          while (p < value + len) p = element(p, value + len, depth + 1, implicit_here);
        }
        pos = value + len;
      }
    }
    return pos;
  }

  static std::string hex(uint16_t v) {
    char buf[8];
    std::snprintf(buf, sizeof buf, "%04x", v);
    return buf;
  }
};

// ---------------------------------------------------------------------------
// Tag access.

void quiet_gdcm() {
  static std::once_flag once;
  std::call_once(once, [] {
    // GDCM reports problems on stderr; ours go through Error and warn.
    gdcm::Trace::SetDebug(false);
    gdcm::Trace::SetWarning(false);
    gdcm::Trace::SetError(false);
  });
}

std::string tag_string(const gdcm::DataSet& ds, uint16_t g, uint16_t e) {
  const gdcm::Tag t(g, e);
  if (!ds.FindDataElement(t)) return "";
  const gdcm::DataElement& de = ds.GetDataElement(t);
  const gdcm::ByteValue* bv = de.GetByteValue();
  if (!bv || !bv->GetPointer()) return "";
  std::string s(bv->GetPointer(), bv->GetLength());
  const size_t nul = s.find('\0');
  if (nul != std::string::npos) s.resize(nul);
  while (!s.empty() && std::isspace((unsigned char)s.back())) s.pop_back();
  size_t a = 0;
  while (a < s.size() && std::isspace((unsigned char)s[a])) ++a;
  return s.substr(a);
}

std::optional<int> tag_us(const gdcm::DataSet& ds, uint16_t g, uint16_t e) {
  const gdcm::Tag t(g, e);
  if (!ds.FindDataElement(t)) return std::nullopt;
  const gdcm::ByteValue* bv = ds.GetDataElement(t).GetByteValue();
  if (!bv || !bv->GetPointer() || bv->GetLength() < 2) return std::nullopt;
  uint16_t v;
  std::memcpy(&v, bv->GetPointer(), 2);  // GDCM holds binary values in host order
  return int(v);
}

std::string tag_name(uint16_t g, uint16_t e, const char* name) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%s (%04X,%04X)", name, g, e);
  return buf;
}

// Decimal strings "a\b\c". Empty optional when the tag is absent; throws a
// message when present but malformed.
std::optional<std::vector<double>> tag_ds(const gdcm::DataSet& ds, uint16_t g, uint16_t e, const char* name,
                                          size_t count) {
  const std::string s = tag_string(ds, g, e);
  if (s.empty()) return std::nullopt;
  std::vector<double> v;
  size_t start = 0;
  while (v.size() <= count) {
    const size_t b = s.find('\\', start);
    std::string part = s.substr(start, b == std::string::npos ? std::string::npos : b - start);
    while (!part.empty() && part.back() == ' ') part.pop_back();
    while (!part.empty() && part.front() == ' ') part.erase(part.begin());
    char* end = nullptr;
    const double d = std::strtod(part.c_str(), &end);
    if (part.empty() || end != part.c_str() + part.size())
      throw tag_name(g, e, name) + ": '" + s.substr(0, 60) + "' is not " + std::to_string(count) + " numbers";
    v.push_back(d);
    if (b == std::string::npos) break;
    start = b + 1;
  }
  if (v.size() != count)
    throw tag_name(g, e, name) + ": '" + s.substr(0, 60) + "' is not " + std::to_string(count) + " numbers";
  return v;
}

// One slice's header, plus a problem (the first malformed tag) that only
// matters when this slice's series is loaded.
struct ParsedSlice {
  SliceHeader h;
  std::string problem;
  size_t source_index = 0;
};

std::optional<ParsedSlice> parse_slice(const gdcm::DataSet& ds, const std::string& source) {
  ParsedSlice p;
  SliceHeader& h = p.h;
  h.source = source;
  h.series_uid = tag_string(ds, 0x0020, 0x000e);
  const auto rows = tag_us(ds, 0x0028, 0x0010), cols = tag_us(ds, 0x0028, 0x0011);
  if (h.series_uid.empty() || !rows || !cols) return std::nullopt;  // not an image (DICOMDIR, SR, ...)
  h.rows = *rows;
  h.columns = *cols;
  h.modality = tag_string(ds, 0x0008, 0x0060);
  h.description = tag_string(ds, 0x0008, 0x103e);
  h.bits_allocated = tag_us(ds, 0x0028, 0x0100).value_or(0);
  h.samples_per_pixel = tag_us(ds, 0x0028, 0x0002).value_or(1);
  try {
    const std::string frames = tag_string(ds, 0x0028, 0x0008);
    if (!frames.empty()) {
      char* end = nullptr;
      const long f = std::strtol(frames.c_str(), &end, 10);
      if (end != frames.c_str() + frames.size() || f < 1 || f > (1 << 20))
        throw tag_name(0x0028, 0x0008, "NumberOfFrames") + ": '" + frames.substr(0, 20) + "' is not a frame count";
      h.frames = int(f);
    }
    if (const auto v = tag_ds(ds, 0x0020, 0x0032, "ImagePositionPatient", 3)) {
      h.has_position = true;
      h.position = {(*v)[0], (*v)[1], (*v)[2]};
    }
    if (const auto v = tag_ds(ds, 0x0020, 0x0037, "ImageOrientationPatient", 6)) {
      h.has_orientation = true;
      h.row_dir = {(*v)[0], (*v)[1], (*v)[2]};
      h.col_dir = {(*v)[3], (*v)[4], (*v)[5]};
    }
    if (const auto v = tag_ds(ds, 0x0028, 0x0030, "PixelSpacing", 2)) {
      h.has_spacing = true;
      h.pixel_spacing = {(*v)[0], (*v)[1]};
    }
    if (const auto v = tag_ds(ds, 0x0018, 0x0050, "SliceThickness", 1)) h.slice_thickness = (*v)[0];
    if (const auto v = tag_ds(ds, 0x0018, 0x0088, "SpacingBetweenSlices", 1)) h.spacing_between_slices = (*v)[0];
    if (const auto v = tag_ds(ds, 0x0028, 0x1053, "RescaleSlope", 1)) h.slope = (*v)[0];
    if (const auto v = tag_ds(ds, 0x0028, 0x1052, "RescaleIntercept", 1)) h.intercept = (*v)[0];
  } catch (const std::string& why) {
    p.problem = why;
  }
  PetTags& pet = h.pet;
  pet.units = tag_string(ds, 0x0054, 0x1001);
  pet.corrected_image = tag_string(ds, 0x0028, 0x0051);
  pet.decay_correction = tag_string(ds, 0x0054, 0x1102);
  pet.patient_weight = tag_string(ds, 0x0010, 0x1030);
  pet.series_date = tag_string(ds, 0x0008, 0x0021);
  pet.series_time = tag_string(ds, 0x0008, 0x0031);
  pet.acquisition_date = tag_string(ds, 0x0008, 0x0022);
  pet.acquisition_time = tag_string(ds, 0x0008, 0x0032);
  if (h.modality == "PT") {
    const gdcm::Tag seq_tag(0x0054, 0x0016);
    if (ds.FindDataElement(seq_tag)) {
      const gdcm::SmartPointer<gdcm::SequenceOfItems> sq = ds.GetDataElement(seq_tag).GetValueAsSQ();
      if (sq && sq->GetNumberOfItems() > 0) {
        const gdcm::DataSet& item = sq->GetItem(1).GetNestedDataSet();
        pet.total_dose = tag_string(item, 0x0018, 0x1074);
        pet.half_life = tag_string(item, 0x0018, 0x1075);
        pet.injection_datetime = tag_string(item, 0x0018, 0x1078);
        pet.injection_time = tag_string(item, 0x0018, 0x1072);
      }
    }
  }
  return p;
}

// Reads a source's header (up to the pixel data). nullopt: not a DICOM image.
// `unreadable` is set when the file claims to be DICOM ("DICM") but is broken.
std::optional<ParsedSlice> read_header(const Source& s, std::string& unreadable) {
  std::string owned;
  const std::string* bytes = s.memory;
  if (!bytes) {
    owned = read_file(s.path);
    bytes = &owned;
  }
  const bool claims_dicom = bytes->size() >= 132 && bytes->compare(128, 4, "DICM") == 0;
  const std::string bad = Walker(*bytes).check(true);
  if (!bad.empty()) {
    if (claims_dicom) unreadable = bad;
    return std::nullopt;
  }
  try {
    MemoryBuf buf(bytes->data(), bytes->size());
    std::istream in(&buf);
    gdcm::Reader reader;
    reader.SetStream(in);
    // PixelData in the skip set: GDCM stops at its header without reading
    // (and allocating) the pixels.
    const gdcm::Tag pixel_data(0x7fe0, 0x0010);
    if (!reader.ReadUpToTag(pixel_data, {pixel_data})) {
      if (claims_dicom) unreadable = "GDCM cannot parse its header";
      return std::nullopt;
    }
    return parse_slice(reader.GetFile().GetDataSet(), s.name);
  } catch (const std::exception& e) {
    if (claims_dicom) unreadable = std::string("GDCM cannot parse its header (") + e.what() + ")";
    return std::nullopt;
  }
}

// ---------------------------------------------------------------------------
// Pixel data.

struct DecodedSlice {
  std::vector<char> buffer;
  gdcm::PixelFormat::ScalarType type = gdcm::PixelFormat::UNKNOWN;
  int pixel_size = 0, bits_stored = 0, high_bit = 0;
  bool is_signed = false;
};

DecodedSlice decode_slice(const Source& s, const SliceHeader& h) {
  std::string owned;
  const std::string* bytes = s.memory;
  if (!bytes) {
    owned = read_file(s.path);
    bytes = &owned;
  }
  const std::string bad = Walker(*bytes).check(false);
  if (!bad.empty()) throw Error(s.name + ": " + bad);
  DecodedSlice d;
  try {
    MemoryBuf buf(bytes->data(), bytes->size());
    std::istream in(&buf);
    gdcm::ImageReader reader;
    reader.SetStream(in);
    if (!reader.Read()) throw Error(s.name + ": PixelData (7FE0,0010): GDCM cannot read the image");
    const gdcm::Image& img = reader.GetImage();
    const gdcm::PixelFormat& pf = img.GetPixelFormat();
    if (pf.GetSamplesPerPixel() != 1)
      throw Error(s.name + ": SamplesPerPixel (0028,0002): " + std::to_string(pf.GetSamplesPerPixel()) +
                  " (colour images are not volumes)");
    const unsigned ndim = img.GetNumberOfDimensions();
    const unsigned cols = img.GetDimension(0), rows = img.GetDimension(1);
    const unsigned frames = ndim > 2 ? img.GetDimension(2) : 1;
    if (int(cols) != h.columns || int(rows) != h.rows || frames != 1)
      throw Error(s.name + ": PixelData (7FE0,0010): image is " + std::to_string(cols) + "x" + std::to_string(rows) +
                  "x" + std::to_string(frames) + ", the header says " + std::to_string(h.columns) + "x" +
                  std::to_string(h.rows) + "x1");
    d.type = pf.GetScalarType();
    d.pixel_size = pf.GetPixelSize();
    d.bits_stored = pf.GetBitsStored();
    d.high_bit = pf.GetHighBit();
    d.is_signed = pf.GetPixelRepresentation() == 1;
    const size_t expected = size_t(cols) * rows * size_t(std::max(d.pixel_size, 0));
    const unsigned long len = img.GetBufferLength();
    if (d.pixel_size < 1 || len != expected)
      throw Error(s.name + ": PixelData (7FE0,0010): unsupported pixel format " +
                  std::string(pf.GetScalarTypeAsString() ? pf.GetScalarTypeAsString() : "?"));
    d.buffer.resize(len);
    if (!img.GetBuffer(d.buffer.data()))
      throw Error(s.name + ": PixelData (7FE0,0010): GDCM cannot decode it (transfer syntax " +
                  std::string(img.GetTransferSyntax().GetString() ? img.GetTransferSyntax().GetString() : "?") + ")");
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(s.name + ": PixelData (7FE0,0010): " + e.what());
  }
  return d;
}

// Sample i of a decoded slice as an integer (integer types) honouring
// BitsStored: unsigned values masked, signed ones sign-extended.
int64_t integer_sample(const DecodedSlice& d, size_t i) {
  const char* p = d.buffer.data() + i * size_t(d.pixel_size);
  int64_t v = 0;
  switch (d.pixel_size) {
    case 1: v = d.is_signed ? int64_t(int8_t(p[0])) : int64_t(uint8_t(p[0])); break;
    case 2: {
      uint16_t u;
      std::memcpy(&u, p, 2);
      v = d.is_signed ? int64_t(int16_t(u)) : int64_t(u);
      break;
    }
    case 4: {
      uint32_t u;
      std::memcpy(&u, p, 4);
      v = d.is_signed ? int64_t(int32_t(u)) : int64_t(u);
      break;
    }
    default: {
      uint64_t u = 0;
      std::memcpy(&u, p, std::min<size_t>(8, size_t(d.pixel_size)));
      v = int64_t(u);
    }
  }
  const int bits = d.pixel_size * 8;
  if (d.bits_stored > 0 && d.bits_stored < bits && d.bits_stored < 63 && d.high_bit == d.bits_stored - 1) {
    const uint64_t mask = (uint64_t(1) << d.bits_stored) - 1;
    uint64_t u = uint64_t(v) & mask;
    if (d.is_signed && (u >> (d.bits_stored - 1)) & 1) u |= ~mask;
    v = int64_t(u);
  }
  return v;
}

bool is_float_type(gdcm::PixelFormat::ScalarType t) {
  return t == gdcm::PixelFormat::FLOAT32 || t == gdcm::PixelFormat::FLOAT64 || t == gdcm::PixelFormat::FLOAT16;
}

double float_sample(const DecodedSlice& d, size_t i) {
  const char* p = d.buffer.data() + i * size_t(d.pixel_size);
  if (d.type == gdcm::PixelFormat::FLOAT32 && d.pixel_size == 4) {
    float f;
    std::memcpy(&f, p, 4);
    return f;
  }
  if (d.type == gdcm::PixelFormat::FLOAT64 && d.pixel_size == 8) {
    double f;
    std::memcpy(&f, p, 8);
    return f;
  }
  return double(integer_sample(d, i));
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
    const DecodedSlice d = decode_slice(sources[p.source_index], p.h);
    if (integer_path && is_float_type(d.type))
      throw Error(p.h.source + ": PixelData (7FE0,0010): float pixels in an integer series");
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
        const double v = float_sample(d, i) * p.h.slope + p.h.intercept;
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
