// The file I/O every reader and writer shares: one whole-file read with a
// size limit, one atomic write (docs/design.md: nothing is written over an
// existing file except by writing a temporary file and renaming it) and one
// bounded decompression (a header or a file may claim anything; a zip bomb
// must not make us allocate it). Errors are closeup::Error with a kind
// (File, Format, Limit) and the path as location.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>

namespace closeup {

// A read-only descriptor of the regular file at `path` (the caller closes
// it). Refuses a missing path ("no such file or directory") and anything but
// a regular file ("<what> is not a regular file (a folder|a device|a FIFO|a
// socket)") before opening it: opening a FIFO would wait for a writer, a
// device can have effects or never end. Checked again on the open
// descriptor, so a path swapped in between is refused too.
int open_regular_file(const std::string& path, const std::string& what = "file");

// The whole file at `path` (opened by open_regular_file). Refuses a file
// larger than `limit` bytes before reading it.
std::string read_file(const std::string& path, size_t limit, const std::string& what = "file");

// Writes `bytes` to a temporary file in the folder of `path`, flushes it and
// renames it over `path`: a reader sees the old file or the new one, never a
// part. On any failure the old file is left as it was and the temporary is
// removed.
void write_file_atomic(const std::string& path, std::string_view bytes);

// For writers that open a path themselves (OpenImageIO, zlib's gzopen): a
// temporary path next to `path` with the same extension (writers pick the
// format from it). commit() renames it over `path`; without a commit the
// destructor removes it, so a failed write leaves nothing behind.
class AtomicPath {
 public:
  explicit AtomicPath(std::string path);
  ~AtomicPath();
  AtomicPath(const AtomicPath&) = delete;
  AtomicPath& operator=(const AtomicPath&) = delete;

  const std::string& temp() const { return temp_; }
  void commit();

 private:
  std::string path_, temp_;
  bool committed_ = false;
};

// Inflates deflate data until its stream ends: `raw` deflate (DICOM's
// deflated transfer syntax) or gzip/zlib (recognised by their header;
// concatenated gzip members too). Throws Error (Limit) as soon as the output
// would exceed `limit` bytes, and (Format) for corrupt or truncated data;
// `what` names the data in messages.
enum class Deflate { Raw, GzipOrZlib };
std::string inflate_bounded(std::string_view in, size_t limit, Deflate format, const std::string& what);

// The same inflation piece by piece, as a reader asks for the bytes: a
// reader that checks a header before its data inflates no more than it
// asks for, whatever the stream holds. Bytes after a gzip member are
// another member; `trailing` says what other bytes there are: corrupt data
// (inflate_bounded), or the end of the data, ignored (as zlib's gzread
// reads a file). Callers word their own errors from state().
class Inflater {
 public:
  enum class Trailing { Corrupt, Ignored };
  enum class State { Open, Ended, Truncated, Corrupt };
  Inflater(std::string_view in, Deflate format, Trailing trailing = Trailing::Corrupt);
  ~Inflater();
  Inflater(const Inflater&) = delete;
  Inflater& operator=(const Inflater&) = delete;
  // Up to n bytes into dst; fewer only where the data stops, state() says
  // why: Ended (its end), Truncated (the input ends inside a stream) or
  // Corrupt (problem() has zlib's message).
  size_t read(void* dst, size_t n);
  State state() const { return state_; }
  const std::string& problem() const { return problem_; }

 private:
  void member_ended();
  struct Stream;  // zlib's z_stream
  std::unique_ptr<Stream> zs_;
  std::string_view in_;
  size_t pos_ = 0;
  Deflate format_;
  Trailing trailing_;
  State state_ = State::Open;
  std::string problem_;
};

}  // namespace closeup
