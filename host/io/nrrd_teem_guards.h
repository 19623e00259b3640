// teem 1.12's NRRD reader and what it must not be given: every check the
// NRRD reader (host/io/nrrd_io.cpp) makes because teem would overflow a
// buffer, read outside one, or silently misread the file, in one place.
// Each check throws closeup's Error naming the file and the field. The
// defects:
// - a header field line over 512 characters overflows teem's fixed-size
//   stack buffers of about 1 KiB ("stack smashing detected");
// - "sizes" past 2^64 wrap around in teem's sscanf (2^64 + 1 becomes 1);
// - control characters in a header, and a comment or "content" of only
//   non-ASCII bytes, which airOneLinify reads (and may write) outside its
//   heap block;
// - a last header line without a newline, which teem cuts at its line
//   buffer's size;
// - a first line longer than the magic, on which teem leaks its buffer;
// - data under "encoding: gzip" that is not gzip, which teem reads as raw;
// - ascii integers outside their type, which teem wraps.
// Private to the NRRD reader: it includes teem's own header.
#pragma once

#include <teem/nrrd.h>

#include <string>
#include <string_view>

namespace closeup::teem {

// Checks the magic line and the header's text; returns the bytes teem may
// read: `bytes` itself, or a copy in `terminated` with the newline that a
// header running to the end of the bytes lacks.
std::string_view check_header(std::string_view bytes, const std::string& source, std::string& terminated);

// Under "encoding: gzip": the data (after line and byte skips) must start
// with the gzip magic.
void check_gzip_magic(std::string_view data, const NrrdIoState* nio, const std::string& source);

// Under "encoding: ascii": every integer value must fit `type` (an nrrdType).
void check_ascii_range(std::string_view data, const NrrdIoState* nio, int type, const std::string& source);

}  // namespace closeup::teem
