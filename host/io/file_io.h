// The file I/O every reader and writer shares: one whole-file read with a
// size limit, one atomic write (docs/design.md: nothing is written over an
// existing file except by writing a temporary file and renaming it) and one
// bounded decompression (a header or a file may claim anything; a zip bomb
// must not make us allocate it). Errors are closeup::Error with a kind
// (File, Format, Limit) and the path as location.
#pragma once

#include <cstddef>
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

}  // namespace closeup
