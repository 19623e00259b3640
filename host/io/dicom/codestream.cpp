#include "host/io/dicom/codestream.h"

#include <cstdint>

#include "host/core/error.h"

namespace closeup::dicom {

namespace {

uint32_t be16(std::string_view d, size_t p) { return (uint32_t(uint8_t(d[p])) << 8) | uint8_t(d[p + 1]); }
uint32_t be32(std::string_view d, size_t p) { return (be16(d, p) << 16) | be16(d, p + 2); }
uint32_t le32(std::string_view d, size_t p) {
  return uint32_t(uint8_t(d[p])) | (uint32_t(uint8_t(d[p + 1])) << 8) | (uint32_t(uint8_t(d[p + 2])) << 16) |
         (uint32_t(uint8_t(d[p + 3])) << 24);
}

// The frame header of a JPEG or JPEG-LS stream: the marker segments from SOI
// up to the first frame marker that `is_frame` accepts; scan data (after SOS)
// is never reached because a frame header comes first.
template <typename IsFrame>
CodestreamImage frame_header(std::string_view d, const char* codec, IsFrame is_frame) {
  if (d.size() < 4 || be16(d, 0) != 0xffd8)
    fail(ErrorKind::Format, "", std::string(codec) + " " + "data: no start-of-image marker (FFD8)");
  size_t p = 2;
  while (true) {
    if (p + 2 > d.size()) fail(ErrorKind::Format, "", std::string(codec) + " " + "data: ends before its frame header");
    if (uint8_t(d[p]) != 0xff)
      fail(ErrorKind::Format, "", std::string(codec) + " " + "data: expected a marker at byte " + std::to_string(p));
    const uint8_t m = uint8_t(d[p + 1]);
    if (m == 0xff) {  // fill byte
      ++p;
      continue;
    }
    p += 2;
    if (m == 0x01 || (m >= 0xd0 && m <= 0xd8)) continue;  // TEM, RSTn, SOI: no length
    if (m == 0xd9 || m == 0xda)
      fail(ErrorKind::Format, "", std::string(codec) + " " + "data: no frame header before its scan");
    if (p + 2 > d.size()) fail(ErrorKind::Format, "", std::string(codec) + " " + "data: truncated marker segment");
    const size_t len = be16(d, p);
    if (len < 2 || p + len > d.size())
      fail(ErrorKind::Format, "", std::string(codec) + " " + "data: marker segment runs past the data");
    if (is_frame(m)) {
      if (len < 8) fail(ErrorKind::Format, "", std::string(codec) + " " + "frame header: too short");
      CodestreamImage im;
      im.precision = uint8_t(d[p + 2]);
      im.rows = int(be16(d, p + 3));
      im.columns = int(be16(d, p + 5));
      im.components = uint8_t(d[p + 7]);
      if (im.precision < 2 || im.precision > 16)
        fail(ErrorKind::Format, "",
             std::string(codec) + " " + "frame header: precision " + std::to_string(im.precision) + " bits");
      // IJG's 8-bit decoder writes bytes, its 12- and 16-bit ones and CharLS above 8 bits two bytes.
      im.sample_bytes = im.precision <= 8 ? 1 : 2;
      return im;
    }
    p += len;
  }
}

// The image and tile size segment of a JPEG 2000 codestream (SOC, then SIZ).
CodestreamImage siz(std::string_view d) {
  const char* codec = "JPEG 2000";
  if (d.size() < 4 || be16(d, 0) != 0xff4f || be16(d, 2) != 0xff51)
    fail(ErrorKind::Format, "", std::string(codec) + " " + "codestream: does not start with SOC and SIZ (FF4F FF51)");
  const size_t p = 4;  // Lsiz
  if (d.size() < p + 38) fail(ErrorKind::Format, "", std::string(codec) + " " + "SIZ: truncated");
  const size_t len = be16(d, p);
  const uint32_t x1 = be32(d, p + 4), y1 = be32(d, p + 8), x0 = be32(d, p + 12), y0 = be32(d, p + 16);
  const uint32_t csiz = be16(d, p + 36);
  if (csiz < 1 || len != 38 + 3 * csiz || d.size() < p + len)
    fail(ErrorKind::Format, "", std::string(codec) + " " + "SIZ: length does not match its components");
  if (x0 >= x1 || y0 >= y1) fail(ErrorKind::Format, "", std::string(codec) + " " + "SIZ: empty image area");
  CodestreamImage im;
  im.components = int(csiz);
  for (uint32_t c = 0; c < csiz; ++c) {
    const size_t q = p + 38 + 3 * c;
    const int prec = (uint8_t(d[q]) & 0x7f) + 1;
    const uint32_t dx = uint8_t(d[q + 1]), dy = uint8_t(d[q + 2]);
    if (dx == 0 || dy == 0) fail(ErrorKind::Format, "", std::string(codec) + " " + "SIZ: component subsampling of 0");
    // A component's size on the reference grid (T.800 B.2): ceil(x1/dx) - ceil(x0/dx).
    const auto ceil_div = [](uint32_t a, uint32_t b) { return uint32_t((uint64_t(a) + b - 1) / b); };
    const int w = int(ceil_div(x1, dx) - ceil_div(x0, dx)), h = int(ceil_div(y1, dy) - ceil_div(y0, dy));
    if (c == 0) {
      im.columns = w;
      im.rows = h;
      im.precision = prec;
    } else if (w != im.columns || h != im.rows || prec != im.precision) {
      fail(ErrorKind::Format, "", std::string(codec) + " " + "SIZ: components of different sizes or precisions");
    }
  }
  if (im.precision > 32)
    fail(ErrorKind::Format, "", std::string(codec) + " " + "SIZ: precision " + std::to_string(im.precision) + " bits");
  // GDCM writes each sample as 8, 16 or 32 bits by the codestream's precision.
  im.sample_bytes = im.precision <= 8 ? 1 : im.precision <= 16 ? 2 : 4;
  return im;
}

}  // namespace

CodestreamImage jpeg_image(std::string_view data) {
  // SOF0-3, 5-7, 9-11, 13-15 (C4 is DHT, C8 JPG, CC DAC).
  return frame_header(data, "JPEG", [](uint8_t m) { return m >= 0xc0 && m <= 0xcf && m != 0xc4 && m != 0xc8 && m != 0xcc; });
}

CodestreamImage jpeg_ls_image(std::string_view data) {
  return frame_header(data, "JPEG-LS", [](uint8_t m) { return m == 0xf7; });
}

CodestreamImage jpeg2000_image(std::string_view data) {
  static constexpr std::string_view jp2_signature("\x00\x00\x00\x0cjP  \x0d\x0a\x87\x0a", 12);
  if (data.substr(0, 12) != jp2_signature) return siz(data);
  // A JP2 file (not DICOM's bare codestream, but GDCM reads it): its boxes up
  // to the contiguous codestream box. A palette box would turn one component
  // into several, so it is refused.
  size_t p = 0;
  while (p + 8 <= data.size()) {
    uint64_t len = be32(data, p);
    const std::string_view type = data.substr(p + 4, 4);
    size_t header = 8;
    if (len == 1) {
      if (p + 16 > data.size()) break;
      len = (uint64_t(be32(data, p + 8)) << 32) | be32(data, p + 12);
      header = 16;
    } else if (len == 0) {
      len = data.size() - p;
    }
    if (len < header || len > data.size() - p)
      fail(ErrorKind::Format, "", "JPEG 2000 JP2 file: box '" + std::string(type) + "' runs past the data");
    if (type == "jp2c") return siz(data.substr(p + header, len - header));
    if (type == "jp2h" && data.substr(p + header, len - header).find("pclr") != std::string_view::npos)
      fail(ErrorKind::Format, "", "JPEG 2000 JP2 file: a colour palette (pclr) is not a volume");
    p += len;
  }
  fail(ErrorKind::Format, "", "JPEG 2000 JP2 file: no codestream box (jp2c)");
}

CodestreamImage rle_image(std::string_view data) {
  if (data.size() < 64) fail(ErrorKind::Format, "", "RLE header: fewer than 64 bytes");
  const uint32_t n = le32(data, 0);
  if (n < 1 || n > 15) fail(ErrorKind::Format, "", "RLE header: " + std::to_string(n) + " segments");
  uint32_t last = 0;
  for (uint32_t i = 0; i < n; ++i) {
    const uint32_t off = le32(data, 4 + 4 * i);
    if (off < 64 || off <= last || off >= data.size())
      fail(ErrorKind::Format, "",
           "RLE header: segment " + std::to_string(i + 1) + " starts at byte " + std::to_string(off) + " of " +
               std::to_string(data.size()));
    last = off;
  }
  CodestreamImage im;
  im.components = int(n);  // segments: one per byte of a sample (one sample per pixel)
  im.sample_bytes = int(n);
  return im;
}

void check_codestream(Codec codec, std::string_view data, int columns, int rows, int bits_allocated) {
  const int bytes = bits_allocated / 8;
  if (codec == Codec::Rle) {
    const CodestreamImage im = rle_image(data);
    if (im.components != bytes)
      throw Error("RLE header: " + std::to_string(im.components) + " segments, BitsAllocated " +
                  std::to_string(bits_allocated) + " with one sample per pixel needs " + std::to_string(bytes));
    // RLE states no image size, but each segment must decode to one byte per
    // pixel: GDCM stops at the size our header gives, so a segment of a
    // larger image would silently become a wrong one.
    const size_t pixels = size_t(columns) * size_t(rows);
    for (int i = 0; i < im.components; ++i) {
      const size_t begin = le32(data, 4 + 4 * size_t(i));
      const size_t end = i + 1 < im.components ? le32(data, 8 + 4 * size_t(i)) : data.size();
      size_t out = 0, q = begin;
      while (q < end && out < pixels) {  // PS3.5 G.3.2
        const int n = int8_t(data[q++]);
        if (n >= 0) {
          out += size_t(n) + 1;
          q += size_t(n) + 1;
        } else if (n != -128) {
          out += size_t(1 - n);
          ++q;
        }
      }
      // GDCM accepts up to two bytes of padding after a segment.
      if (out != pixels || (q < end && end - q > 2))
        throw Error("RLE segment " + std::to_string(i + 1) + " holds " + (out < pixels ? "fewer" : "more") +
                    " than the " + std::to_string(pixels) + " bytes of a " + std::to_string(columns) + "x" +
                    std::to_string(rows) + " image");
    }
    return;
  }
  const char* name = codec == Codec::Jpeg ? "JPEG" : codec == Codec::JpegLs ? "JPEG-LS" : "JPEG 2000";
  if (codec == Codec::Jpeg2000) {
    // GDCM cuts the data after its last D9 byte and asserts there is one.
    const size_t eoc = data.find_last_of('\xd9');
    if (eoc == std::string_view::npos || eoc == 0 || uint8_t(data[eoc - 1]) != 0xff)
      throw Error("JPEG 2000 codestream: no end-of-codestream marker (FFD9)");
  }
  const CodestreamImage im = codec == Codec::Jpeg     ? jpeg_image(data)
                             : codec == Codec::JpegLs ? jpeg_ls_image(data)
                                                      : jpeg2000_image(data);
  if (im.columns != columns || im.rows != rows || im.components != 1 || im.sample_bytes != bytes)
    throw Error(std::string(name) + " codestream holds " + std::to_string(im.columns) + "x" + std::to_string(im.rows) +
                ", " + std::to_string(im.components) + " component(s) of " + std::to_string(im.precision) +
                " bits; the DICOM header says " + std::to_string(columns) + "x" + std::to_string(rows) +
                ", 1 sample of " + std::to_string(bits_allocated) + " bits allocated");
}

}  // namespace closeup::dicom
