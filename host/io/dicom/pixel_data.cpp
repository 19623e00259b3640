#include "host/io/dicom/pixel_data.h"

#include <gdcmDataElement.h>
#include <gdcmFragment.h>
#include <gdcmImage.h>
#include <gdcmPhotometricInterpretation.h>
#include <gdcmPixelFormat.h>
#include <gdcmSequenceOfFragments.h>
#include <gdcmTrace.h>
#include <gdcmTransferSyntax.h>

#include <algorithm>
#include <cstring>
#include <mutex>
#include <optional>

#include "host/core/error.h"
#include "host/io/dicom/codestream.h"

namespace closeup::dicom {

void quiet_gdcm() {
  static std::once_flag once;
  std::call_once(once, [] {
    gdcm::Trace::SetDebug(false);
    gdcm::Trace::SetWarning(false);
    gdcm::Trace::SetError(false);
  });
}

namespace {

// The codec whose header GDCM's decoder for `ts` reads; nullopt for the
// encapsulated syntaxes that are not images we decode (MPEG, JPIP).
std::optional<Codec> codec_of(gdcm::TransferSyntax::TSType ts) {
  using T = gdcm::TransferSyntax;
  switch (ts) {
    case T::JPEGBaselineProcess1:
    case T::JPEGExtendedProcess2_4:
    case T::JPEGExtendedProcess3_5:
    case T::JPEGSpectralSelectionProcess6_8:
    case T::JPEGFullProgressionProcess10_12:
    case T::JPEGLosslessProcess14:
    case T::JPEGLosslessProcess14_1: return Codec::Jpeg;
    case T::JPEGLSLossless:
    case T::JPEGLSNearLossless: return Codec::JpegLs;
    case T::JPEG2000Lossless:
    case T::JPEG2000:
    case T::JPEG2000Part2Lossless:
    case T::JPEG2000Part2: return Codec::Jpeg2000;
    case T::RLELossless: return Codec::Rle;
    default: return std::nullopt;
  }
}

}  // namespace

std::string pixel_problem(const DicomFile& f, const PixelDescription& p) {
  if (!f.pixel_problem.empty()) return f.pixel_problem;
  if (p.bits_stored < 1 || p.bits_stored > p.bits_allocated || p.high_bit < p.bits_stored - 1 ||
      p.high_bit >= p.bits_allocated)
    return "BitsStored/HighBit (0028,0101/0102): " + std::to_string(p.bits_stored) + "/" + std::to_string(p.high_bit) +
           " do not fit BitsAllocated " + std::to_string(p.bits_allocated);
  if (p.pixel_representation != 0 && p.pixel_representation != 1)
    return "PixelRepresentation (0028,0103): " + std::to_string(p.pixel_representation);
  if (!p.photometric.empty() && p.photometric != "MONOCHROME1" && p.photometric != "MONOCHROME2")
    return "PhotometricInterpretation (0028,0004): '" + p.photometric.substr(0, 20) + "' (colour images are not volumes)";
  const size_t need = size_t(p.rows) * size_t(p.columns) * size_t(std::max(0, p.bits_allocated / 8));
  if (!f.encapsulated && f.pixel_length < need)
    return "PixelData (7FE0,0010): holds " + std::to_string(f.pixel_length) + " bytes, a " + std::to_string(p.columns) +
           "x" + std::to_string(p.rows) + " image needs " + std::to_string(need);
  return "";
}

DecodedSlice decode_pixels(const DicomFile& f, const PixelDescription& p, const std::string& source) {
  const std::string problem = pixel_problem(f, p);
  if (!problem.empty()) throw Error(source + ": " + problem);
  const std::string px = "PixelData (7FE0,0010): ";
  DecodedSlice d;
  d.pixel_size = p.bits_allocated / 8;
  d.bits_stored = p.bits_stored;
  d.high_bit = p.high_bit;
  d.is_signed = p.pixel_representation == 1;
  const size_t need = size_t(p.rows) * size_t(p.columns) * size_t(d.pixel_size);
  if (!f.encapsulated) {
    d.buffer.assign(f.bytes.begin() + long(f.pixel_offset), f.bytes.begin() + long(f.pixel_offset + need));
    if (!f.little && d.pixel_size > 1)
      for (size_t i = 0; i < need; i += size_t(d.pixel_size)) std::reverse(&d.buffer[i], &d.buffer[i] + d.pixel_size);
    return d;
  }
  // Compressed: GDCM decodes the fragments of a bitmap built here from the
  // checked header, so none of the file's structure reaches GDCM's parser.
  quiet_gdcm();
  const gdcm::TransferSyntax::TSType ts = gdcm::TransferSyntax::GetTSType(f.transfer_syntax.c_str());
  if (ts == gdcm::TransferSyntax::TS_END || !gdcm::TransferSyntax(ts).IsEncapsulated() || !codec_of(ts))
    throw Error(source + ": TransferSyntaxUID (0002,0010): '" + f.transfer_syntax.substr(0, 64) +
                "' is not a compressed transfer syntax we decode (JPEG, JPEG-LS, JPEG 2000, RLE)");
  if (f.fragments.empty()) throw Error(source + ": " + px + "no compressed data");
  // GDCM's decoders see the fragments joined; their own header must describe
  // the image our header does (host/io/dicom/codestream.h says why).
  std::string joined;
  for (const Fragment& fr : f.fragments) joined.append(f.bytes, fr.offset, fr.length);
  try {
    check_codestream(*codec_of(ts), joined, p.columns, p.rows, p.bits_allocated);
  } catch (const Error& e) {
    throw Error(source + ": " + px + e.what());
  }
  try {
    gdcm::Image img;
    img.SetNumberOfDimensions(2);
    img.SetDimension(0, unsigned(p.columns));
    img.SetDimension(1, unsigned(p.rows));
    img.SetPixelFormat(gdcm::PixelFormat(1, uint16_t(p.bits_allocated), uint16_t(p.bits_stored),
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
      throw Error(source + ": " + px + "unsupported pixel format for " + std::to_string(p.bits_allocated) + " bits");
    d.buffer.resize(need);
    if (!img.GetBuffer(d.buffer.data()))
      throw Error(source + ": " + px + "GDCM cannot decode it (transfer syntax " + f.transfer_syntax + ")");
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(source + ": " + px + e.what());
  }
  return d;
}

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

}  // namespace closeup::dicom
