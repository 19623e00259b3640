// A DICOM file's data set, read by our own parser rather than GDCM's: the
// Debian GDCM is built with assertions and has fallback parsers for broken
// files that abort or allocate whatever length a header claims. This parser
// checks every length against the bytes that remain, nests sequences at most
// 32 deep, inflates a deflated data set only up to the memory limit, and
// records only the elements the loader reads (the top level, the first
// radiopharmaceutical item, and where the pixel data lies).
// Explicit and implicit VR, little and big endian, files without file meta.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace closeup::dicom {

constexpr uint32_t tag(uint16_t group, uint16_t element) { return (uint32_t(group) << 16) | element; }

struct Element {
  std::string vr;      // two letters; empty in implicit VR
  size_t offset = 0;   // of the value in DicomFile::bytes
  size_t length = 0;
};
using ElementMap = std::map<uint32_t, Element>;

// One fragment of encapsulated (compressed) pixel data.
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

// Parses a whole file. Throws Error "<why> at byte N" (no file name: the
// caller knows it) when the structure is broken before the pixel data.
DicomFile parse_data_set(std::string bytes);

// A string value without padding; "" when absent.
std::string value_string(const DicomFile& f, const ElementMap& m, uint32_t t);
// An US value; nullopt when absent.
std::optional<int> value_us(const DicomFile& f, const ElementMap& m, uint32_t t);
// "Name (GGGG,EEEE)" for messages.
std::string tag_name(uint32_t t, const char* name);
// Decimal strings "a\b\c" of the top level. nullopt when absent; throws
// Error "<tag name>: '<text>' is not <count> numbers" when present but wrong.
std::optional<std::vector<double>> value_ds(const DicomFile& f, uint32_t t, const char* name, size_t count);

}  // namespace closeup::dicom
