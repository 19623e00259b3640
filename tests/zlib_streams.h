// Compressed test data made by zlib's own compressor, so the readers are
// checked against the reference implementation of the formats.
#pragma once

#include <string>

#include <gtest/gtest.h>
#include <zlib.h>

namespace closeup {

// `in` deflated in the format deflateInit2's windowBits names: -15 raw
// deflate, 15 zlib, 15 + 16 gzip.
inline std::string zlib_compress(const std::string& in, int window_bits) {
  z_stream zs{};
  EXPECT_EQ(deflateInit2(&zs, 6, Z_DEFLATED, window_bits, 8, Z_DEFAULT_STRATEGY), Z_OK);
  std::string out(deflateBound(&zs, uLong(in.size())) + 64, '\0');
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
  zs.avail_in = uInt(in.size());
  zs.next_out = reinterpret_cast<Bytef*>(out.data());
  zs.avail_out = uInt(out.size());
  EXPECT_EQ(deflate(&zs, Z_FINISH), Z_STREAM_END);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  return out;
}

inline std::string gzip(const std::string& in) { return zlib_compress(in, 15 + 16); }

}  // namespace closeup
