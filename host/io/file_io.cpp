#include "host/io/file_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "host/core/error.h"

namespace closeup {

namespace fs = std::filesystem;

namespace {

// A name no other process or writer in this process uses: the pid and a
// counter, hidden, in the target's folder so that the rename stays on one
// file system (and is atomic).
std::string temp_path_for(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  const fs::path p(path);
  std::string name(1, '.');
  name.append(p.stem().string()).append(".tmp-").append(std::to_string(::getpid())).append("-");
  name.append(std::to_string(counter++)).append(p.extension().string());
  return (p.parent_path() / name).string();
}

void rename_into_place(const std::string& temp, const std::string& path) {
  std::error_code ec;
  fs::rename(temp, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temp, ignored);
    fail(ErrorKind::File, path, "cannot rename the temporary file into place: " + ec.message());
  }
}

}  // namespace

int open_regular_file(const std::string& path, const std::string& what) {
  // lstat's target (stat): a link to a regular file is fine, a link to a FIFO is not.
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT || errno == ENOTDIR) fail(ErrorKind::File, path, "no such file or directory");
    fail(ErrorKind::File, path, "cannot read " + what + ": " + std::strerror(errno));
  }
  auto refuse_special = [&](mode_t mode) {
    const char* kind = S_ISDIR(mode)                    ? "a folder"
                       : S_ISCHR(mode) || S_ISBLK(mode) ? "a device"
                       : S_ISFIFO(mode)                 ? "a FIFO"
                       : S_ISSOCK(mode)                 ? "a socket"
                                                        : "a special file";
    fail(ErrorKind::File, path, what + " is not a regular file (" + kind + ")");
  };
  if (!S_ISREG(st.st_mode)) refuse_special(st.st_mode);
  // O_NONBLOCK: should the path have become a FIFO since the stat, opening it
  // returns at once instead of waiting for a writer; fstat then refuses it.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) fail(ErrorKind::File, path, "cannot open " + what + ": " + std::strerror(errno));
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    const mode_t mode = st.st_mode;
    ::close(fd);
    refuse_special(mode);
  }
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags >= 0) ::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
  return fd;
}

std::string read_file(const std::string& path, size_t limit, const std::string& what) {
  const int fd = open_regular_file(path, what);
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) fail(ErrorKind::File, path, "cannot read its size (" + std::string(std::strerror(errno)) + ")");
  const auto size = uint64_t(st.st_size);
  if (size > limit)
    fail(ErrorKind::Limit, path, what + " is " + std::to_string(size >> 20) + " MiB, more than the limit of " +
                                     std::to_string(limit >> 20) + " MiB");
  std::string bytes(size_t(size), '\0');
  size_t got = 0;
  while (got < bytes.size()) {
    const ssize_t r = ::read(fd, bytes.data() + got, bytes.size() - got);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) fail(ErrorKind::File, path, "cannot read " + what + ": " + std::strerror(errno));
    if (r == 0) fail(ErrorKind::File, path, what + " shrank while it was read");
    got += size_t(r);
  }
  return bytes;
}

void write_file_atomic(const std::string& path, std::string_view bytes) {
  AtomicPath out(path);
  {
    std::FILE* f = std::fopen(out.temp().c_str(), "wb");
    if (!f) fail(ErrorKind::File, path, "cannot write " + out.temp() + ": " + std::strerror(errno));
    const bool written = bytes.empty() || std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
    // fflush + fsync: the data is on disk before the rename makes it the file.
    const bool flushed = std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
    const bool closed = std::fclose(f) == 0;
    if (!written || !flushed || !closed) fail(ErrorKind::File, path, std::string("write failed: ") + std::strerror(errno));
  }
  out.commit();
}

AtomicPath::AtomicPath(std::string path) : path_(std::move(path)), temp_(temp_path_for(path_)) {}

AtomicPath::~AtomicPath() {
  if (committed_) return;
  std::error_code ignored;
  fs::remove(temp_, ignored);
}

void AtomicPath::commit() {
  rename_into_place(temp_, path_);
  committed_ = true;
}

struct Inflater::Stream {
  z_stream z{};
};

Inflater::Inflater(std::string_view in, Deflate format, Trailing trailing)
    : zs_(std::make_unique<Stream>()), in_(in), format_(format), trailing_(trailing) {
  // -15: raw deflate; 15 + 32: zlib or gzip, told apart by their header.
  if (inflateInit2(&zs_->z, format == Deflate::Raw ? -15 : 15 + 32) != Z_OK)
    fail(ErrorKind::Other, "", "zlib initialisation failed");
}

Inflater::~Inflater() { inflateEnd(&zs_->z); }

// A stream ended: the data ends too unless another gzip member follows.
void Inflater::member_ended() {
  const size_t left = in_.size() - pos_;
  const bool magic = left >= 2 && uint8_t(in_[pos_]) == 0x1f && uint8_t(in_[pos_ + 1]) == 0x8b;
  if (format_ == Deflate::Raw || left == 0 || (trailing_ == Trailing::Ignored && !magic)) {
    state_ = State::Ended;
  } else if (inflateReset(&zs_->z) != Z_OK) {
    state_ = State::Corrupt;
    problem_ = "cannot restart after a gzip member";
  }
}

size_t Inflater::read(void* dst, size_t n) {
  z_stream& zs = zs_->z;
  auto* out = static_cast<Bytef*>(dst);
  size_t got = 0;
  while (got < n && state_ == State::Open) {
    // zlib counts in unsigned int: at most 1 GiB a call each way.
    const uInt in_chunk = uInt(std::min<size_t>(in_.size() - pos_, 1u << 30));
    const uInt out_chunk = uInt(std::min<size_t>(n - got, 1u << 30));
    zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in_.data() + pos_));
    zs.avail_in = in_chunk;
    zs.next_out = out + got;
    zs.avail_out = out_chunk;
    const int ret = inflate(&zs, Z_NO_FLUSH);
    const size_t used = in_chunk - zs.avail_in, made = out_chunk - zs.avail_out;
    pos_ += used;
    got += made;
    if (ret == Z_STREAM_END) {
      member_ended();
    } else if (ret != Z_OK && ret != Z_BUF_ERROR) {
      state_ = State::Corrupt;
      problem_ = zs.msg ? zs.msg : "zlib error " + std::to_string(ret);
    } else if (used == 0 && made == 0) {
      state_ = State::Truncated;  // no progress with room to write: the input ends inside the stream
    }
  }
  return got;
}

std::string inflate_bounded(std::string_view in, size_t limit, Deflate format, const std::string& what) {
  Inflater z(in, format);
  std::string out;
  while (z.state() == Inflater::State::Open) {
    if (out.size() >= limit) {
      // Full: the stream may still end here, which is not an overflow.
      char probe;
      if (z.read(&probe, 1) > 0)
        fail(ErrorKind::Limit, "", what + " inflates to more than the limit of " + std::to_string(limit) + " bytes");
      break;
    }
    const size_t have = out.size();
    out.resize(std::min(limit, std::max({have * 2, in.size() * 4, size_t(4096)})));
    out.resize(have + z.read(out.data() + have, out.size() - have));
  }
  if (z.state() == Inflater::State::Truncated) fail(ErrorKind::Format, "", what + " is truncated");
  if (z.state() == Inflater::State::Corrupt) fail(ErrorKind::Format, "", what + " is corrupt (" + z.problem() + ")");
  return out;
}

}  // namespace closeup
