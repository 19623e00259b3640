// The image that compressed pixel data says it holds, read from the
// codestream's own header: JPEG (ITU-T T.81 frame header SOFn), JPEG-LS
// (T.87 SOF55), JPEG 2000 (T.800 SIZ, bare or in a JP2 file) and RLE
// (DICOM PS3.5 Annex G header). GDCM's decoders size some of their buffers
// from the DICOM header but fill them from the codestream: the Debian 3.0.21
// JPEG 2000 decoder writes columns x rows x precision of the codestream
// into a buffer of the DICOM header's size (a heap overflow when the
// codestream is larger), and the JPEG-LS
// path aborts on an assertion when the codestream is smaller. So every
// compressed slice's own header is read here and must agree with the DICOM
// header before GDCM sees it.
#pragma once

#include <string>
#include <string_view>

namespace closeup::dicom {

struct CodestreamImage {
  int columns = 0, rows = 0;
  int components = 0;
  int precision = 0;  // bits per sample as the codestream stores them
  int sample_bytes = 0;  // bytes per sample that the decoder writes (1, 2 or 4)
};

enum class Codec { Jpeg, JpegLs, Jpeg2000, Rle };

// Throws Error "<codec> <what>: <why>" when the header is missing, broken or
// describes something the decoders cannot write safely (a colour palette).
CodestreamImage jpeg_image(std::string_view data);
CodestreamImage jpeg_ls_image(std::string_view data);
CodestreamImage jpeg2000_image(std::string_view data);
// RLE has no image size: `components` is its segment count, one per byte of
// a sample, and every segment offset must lie inside the data.
CodestreamImage rle_image(std::string_view data);

// The codestream's image against the DICOM header's (columns, rows,
// BitsAllocated, one sample per pixel); throws Error "<why>" on any mismatch.
void check_codestream(Codec codec, std::string_view data, int columns, int rows, int bits_allocated);

}  // namespace closeup::dicom
