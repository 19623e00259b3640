// The pixels of one DICOM slice: native data copied in host byte order, or
// compressed data (RLE, JPEG, JPEG-LS, JPEG 2000) decoded by GDCM from a
// bitmap built from our checked header, so none of the file's structure
// reaches GDCM's parser, and only after the codestream's own header agrees
// with ours (host/io/dicom/codestream.h: GDCM's decoders trust both).
// BitsStored/HighBit are honoured by integer_sample; the rescale is the
// series' (host/io/dicom/series.cpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "host/io/dicom/data_set.h"

namespace closeup::dicom {

// The image pixel module of one slice, as its header states it.
struct PixelDescription {
  int rows = 0, columns = 0, bits_allocated = 0;
  int bits_stored = 0, high_bit = 0, pixel_representation = 0;
  std::string photometric;  // PhotometricInterpretation; "" when absent
};

struct DecodedSlice {
  std::vector<char> buffer;  // rows x columns samples of pixel_size bytes, host byte order
  int pixel_size = 0, bits_stored = 0, high_bit = 0;
  bool is_signed = false;
};

// GDCM reports codec problems on stderr; ours go through Error and warn.
void quiet_gdcm();

// What is wrong with the pixel data of `f` that its headers alone show (a
// broken PixelData element, BitsStored/HighBit, PixelRepresentation, a
// colour image, native data shorter than the image): "<tag>: <why>", or ""
// when nothing is. The series checks it for every slice before it allocates
// the volume, so a header claiming a large image over a few bytes costs
// nothing.
std::string pixel_problem(const DicomFile& f, const PixelDescription& p);

// Decodes the pixel data of `f` (parsed from the file named `source`).
// Throws Error "<source>: <tag>: <why>" for a pixel format we do not read,
// too few bytes or data GDCM cannot decode.
DecodedSlice decode_pixels(const DicomFile& f, const PixelDescription& p, const std::string& source);

// Sample i of a decoded slice as an integer honouring BitsStored: unsigned
// values masked, signed ones sign-extended (from the high bit).
int64_t integer_sample(const DecodedSlice& d, size_t i);

}  // namespace closeup::dicom
