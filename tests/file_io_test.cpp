// The I/O core (host/io/file_io.h) on real files in a temporary folder: the
// atomic write keeps the old file when a write fails and leaves no temporary
// behind, the whole-file read keeps to its limit, and the bounded inflate
// refuses output past its bound and corrupt or truncated input.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdio>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "host/core/error.h"
#include "host/io/file_io.h"
#include "host/io/volume_io.h"
#include "tests/zlib_streams.h"
#include "tests/error_of.h"

namespace fs = std::filesystem;
using namespace closeup;

namespace {

// A fresh folder per test, removed afterwards.
struct TempDir {
  fs::path dir;
  TempDir() {
    dir = fs::temp_directory_path() /
          ("closeup_file_io_" + std::to_string(::getpid()) + "_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  ~TempDir() {
    std::error_code ec;
    fs::permissions(dir, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(dir, ec);
  }
  std::vector<std::string> entries() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
    return names;
  }
};

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

void put(const fs::path& p, const std::string& bytes) {
  std::ofstream f(p, std::ios::binary);
  f << bytes;
}

}  // namespace

TEST(FileIo, AtomicWriteReplacesTheFileAndLeavesNoTemporary) {
  TempDir t;
  const fs::path p = t.dir / "out.txt";
  put(p, "old contents");
  write_file_atomic(p.string(), "new contents");
  EXPECT_EQ(slurp(p), "new contents");
  EXPECT_EQ(t.entries(), std::vector<std::string>{"out.txt"});
  write_file_atomic((t.dir / "empty.txt").string(), "");
  EXPECT_TRUE(fs::exists(t.dir / "empty.txt"));
  EXPECT_EQ(fs::file_size(t.dir / "empty.txt"), 0u);
}

TEST(FileIo, FailedAtomicWriteKeepsTheOldFile) {
  TempDir t;
  // A folder where the target should go: the temporary is written, the
  // rename over a non-empty folder fails.
  const fs::path target = t.dir / "report.csv";
  fs::create_directories(target);
  put(target / "keep.txt", "inside");
  const std::string e = error_of([&] { write_file_atomic(target.string(), "a,b\n"); });
  EXPECT_NE(e.find(target.string() + ": cannot rename the temporary file into place"), std::string::npos) << e;
  EXPECT_EQ(slurp(target / "keep.txt"), "inside");
  EXPECT_EQ(t.entries(), std::vector<std::string>{"report.csv"}) << "temporary left behind";
}

TEST(FileIo, AtomicWriteIntoAReadOnlyFolderKeepsTheOldFile) {
  TempDir t;
  const fs::path locked = t.dir / "locked";
  fs::create_directories(locked);
  put(locked / "session.json", "{\"old\": true}");
  fs::permissions(locked, fs::perms::owner_read | fs::perms::owner_exec);
  if (::access(locked.c_str(), W_OK) == 0) GTEST_SKIP() << "running as root: permissions are not enforced";
  const std::string e2 = error_of([&] { write_file_atomic((locked / "session.json").string(), "{}"); });
  fs::permissions(locked, fs::perms::owner_all);
  EXPECT_NE(e2.find("cannot write"), std::string::npos) << e2;
  EXPECT_EQ(slurp(locked / "session.json"), "{\"old\": true}");
  std::vector<std::string> left;
  for (const auto& f : fs::directory_iterator(locked)) left.push_back(f.path().filename().string());
  EXPECT_EQ(left, std::vector<std::string>{"session.json"});
}

TEST(FileIo, AtomicPathCommitsOrRemovesItsTemporary) {
  TempDir t;
  const fs::path target = t.dir / "image.png";
  put(target, "old image");
  {
    AtomicPath out(target.string());
    EXPECT_EQ(fs::path(out.temp()).extension(), ".png");  // writers pick the format from it
    EXPECT_EQ(fs::path(out.temp()).parent_path(), t.dir);  // same folder: the rename is atomic
    put(out.temp(), "half an ima");
    // no commit: a failed writer
  }
  EXPECT_EQ(slurp(target), "old image");
  EXPECT_EQ(t.entries(), std::vector<std::string>{"image.png"});
  {
    AtomicPath out(target.string());
    put(out.temp(), "new image");
    out.commit();
  }
  EXPECT_EQ(slurp(target), "new image");
  EXPECT_EQ(t.entries(), std::vector<std::string>{"image.png"});
}

TEST(FileIo, ReadFileKeepsToItsLimit) {
  TempDir t;
  const fs::path p = t.dir / "data.bin";
  const std::string bytes(3u << 20, 'x');
  put(p, bytes);
  EXPECT_EQ(read_file(p.string(), bytes.size()), bytes);  // exactly at the limit
  const std::string e = error_of([&] { read_file(p.string(), (2u << 20), "volume"); });
  EXPECT_EQ(e, p.string() + ": volume is 3 MiB, more than the limit of 2 MiB");
  try {
    read_file(p.string(), 1);
  } catch (const Error& err) {
    EXPECT_EQ(err.kind(), ErrorKind::Limit);
    EXPECT_EQ(err.location(), p.string());
  }
  EXPECT_EQ(error_of([&] { read_file((t.dir / "none").string(), 100); }),
            (t.dir / "none").string() + ": no such file or directory");
  EXPECT_EQ(error_of([&] { read_file(t.dir.string(), 100, "data file"); }),
            t.dir.string() + ": data file is not a regular file (a folder)");
}

// A FIFO would block the reader until some writer came, a device may never
// end (or have effects), a socket cannot be read as a file: each is refused
// by name before it is opened, and the volume loaders go through the same check.
TEST(FileIo, DevicesFifosAndSocketsAreRefusedBeforeOpening) {
  TempDir t;
  const std::string fifo = (t.dir / "pipe.nii").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(error_of([&] { read_file(fifo, 100, "volume"); }), fifo + ": volume is not a regular file (a FIFO)");
  EXPECT_EQ(error_of([&] { ::close(open_regular_file(fifo)); }), fifo + ": file is not a regular file (a FIFO)");
  EXPECT_EQ(error_of([&] { read_file("/dev/zero", 100); }), "/dev/zero: file is not a regular file (a device)");
  const std::string sock = (t.dir / "s.nrrd").string();
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  ASSERT_LT(sock.size(), sizeof addr.sun_path);
  std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", sock.c_str());
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  EXPECT_EQ(error_of([&] { read_file(sock, 100); }), sock + ": file is not a regular file (a socket)");
  ::close(fd);
  // A link to a FIFO is the FIFO.
  const std::string link = (t.dir / "link.nii").string();
  fs::create_symlink(fifo, link);
  EXPECT_EQ(error_of([&] { read_file(link, 100); }), link + ": file is not a regular file (a FIFO)");
  // The loaders: NIfTI, NRRD and DICOM by their extension or as a folder spec.
  for (const char* name : {"v.nii", "v.nii.gz", "v.nrrd", "v.dcm"}) {
    const std::string p = (t.dir / name).string();
    ASSERT_EQ(::mkfifo(p.c_str(), 0600), 0);
    const std::string e = error_of([&] { load_volume(p, "x"); });
    EXPECT_TRUE(e.find("not a regular file (a FIFO)") != std::string::npos ||
                e.find("neither a folder nor a file") != std::string::npos)
        << e;
  }
  // A regular file through open_regular_file reads as one.
  put(t.dir / "f.bin", "abc");
  const int f = open_regular_file((t.dir / "f.bin").string());
  char buf[4] = {};
  EXPECT_EQ(::read(f, buf, 4), 3);
  ::close(f);
}

TEST(FileIo, BoundedInflateRoundTripsEachFormat) {
  std::string text;
  for (int i = 0; i < 5000; ++i) text += std::to_string(i * 7919 % 10007) + ",";
  EXPECT_EQ(inflate_bounded(zlib_compress(text, -15), text.size(), Deflate::Raw, "raw"), text);
  EXPECT_EQ(inflate_bounded(zlib_compress(text, 15), text.size(), Deflate::GzipOrZlib, "zlib"), text);
  EXPECT_EQ(inflate_bounded(zlib_compress(text, 15 + 16), text.size(), Deflate::GzipOrZlib, "gzip"), text);
  // Two gzip members are one stream's data (gzip allows concatenation).
  const std::string two = zlib_compress(text.substr(0, 100), 31) + zlib_compress(text.substr(100), 31);
  EXPECT_EQ(inflate_bounded(two, text.size(), Deflate::GzipOrZlib, "gzip"), text);
}

TEST(FileIo, BoundedInflateRefusesOutputOverItsBound) {
  // 64 MiB of zeros compress to about 64 KiB: a bomb for a 1 MiB bound.
  const std::string bomb = zlib_compress(std::string(size_t(64) << 20, '\0'), 31);
  try {
    inflate_bounded(bomb, size_t(1) << 20, Deflate::GzipOrZlib, "the data");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Limit);
    EXPECT_NE(std::string(e.what()).find("the data inflates to more than the limit of 1048576 bytes"),
              std::string::npos)
        << e.what();
  }
  // One byte over the bound is over; exactly the bound is not.
  const std::string data(1000, 'a');
  EXPECT_EQ(inflate_bounded(zlib_compress(data, -15), 1000, Deflate::Raw, "d").size(), 1000u);
  EXPECT_NE(error_of([&] { inflate_bounded(zlib_compress(data, -15), 999, Deflate::Raw, "d"); }).find("more than the limit"),
            std::string::npos);
}

TEST(FileIo, BoundedInflateRefusesCorruptAndTruncatedInput) {
  const std::string good = zlib_compress(std::string(10000, 'q') + "tail", 31);
  std::string corrupt = good;
  for (size_t i = 12; i < corrupt.size() - 8; i += 3) corrupt[i] = char(corrupt[i] ^ 0x5a);
  const std::string e1 = error_of([&] { inflate_bounded(corrupt, 1 << 20, Deflate::GzipOrZlib, "gzip data"); });
  EXPECT_EQ(e1.rfind("gzip data is corrupt", 0), 0u) << e1;
  const std::string e2 =
      error_of([&] { inflate_bounded(good.substr(0, good.size() / 2), 1 << 20, Deflate::GzipOrZlib, "gzip data"); });
  EXPECT_EQ(e2, "gzip data is truncated");
  const std::string e3 = error_of([&] { inflate_bounded("not deflate at all", 1 << 20, Deflate::GzipOrZlib, "x"); });
  EXPECT_EQ(e3.rfind("x is corrupt", 0), 0u) << e3;
  EXPECT_EQ(e3.find('\n'), std::string::npos);
}

// Piece by piece: the reads add up to the whole stream and stop where it
// stops, saying why; the trailing rule decides what follows a gzip member.
TEST(FileIo, InflaterReadsInPiecesAndSaysWhyItStopped) {
  std::string text;
  for (int i = 0; i < 3000; ++i) text += std::to_string(i * 31 % 977) + ";";
  const std::string gz = gzip(text.substr(0, 1000)) + gzip(text.substr(1000));
  Inflater z(gz, Deflate::GzipOrZlib);
  std::string got;
  char piece[333];
  while (size_t n = z.read(piece, sizeof piece)) got.append(piece, n);
  EXPECT_EQ(got, text);
  EXPECT_EQ(z.state(), Inflater::State::Ended);

  // Bytes after the member that are not another: corrupt, or ignored.
  const std::string tail = gzip(text) + "not gzip";
  std::string out(text.size() + 10, '\0');
  Inflater strict(tail, Deflate::GzipOrZlib);
  strict.read(out.data(), out.size());
  EXPECT_EQ(strict.state(), Inflater::State::Corrupt);
  EXPECT_FALSE(strict.problem().empty());
  Inflater lenient(tail, Deflate::GzipOrZlib, Inflater::Trailing::Ignored);
  EXPECT_EQ(lenient.read(out.data(), out.size()), text.size());
  EXPECT_EQ(lenient.state(), Inflater::State::Ended);

  // Cut short: what is there arrives, then Truncated.
  const std::string whole = gzip(text);
  Inflater cut(std::string_view(whole).substr(0, whole.size() / 2), Deflate::GzipOrZlib);
  const size_t n = cut.read(out.data(), out.size());
  EXPECT_GT(n, 0u);
  EXPECT_LT(n, text.size());
  EXPECT_EQ(out.substr(0, n), text.substr(0, n));
  EXPECT_EQ(cut.state(), Inflater::State::Truncated);
}

TEST(FileIo, ErrorKeepsThePlainConstructorAndRendersKindlessLocation) {
  const Error plain("some message");
  EXPECT_EQ(plain.kind(), ErrorKind::Other);
  EXPECT_EQ(plain.location(), "");
  EXPECT_STREQ(plain.what(), "some message");
  const Error located(ErrorKind::Session, "closeups[2].center_mm", "expected 3 numbers\ngot 2");
  EXPECT_EQ(located.kind(), ErrorKind::Session);
  EXPECT_EQ(located.location(), "closeups[2].center_mm");
  EXPECT_STREQ(located.what(), "closeups[2].center_mm: expected 3 numbers got 2");  // one line
}
