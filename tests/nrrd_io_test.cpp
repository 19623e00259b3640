// NRRD reader: real ITK example files (insighttoolkit5-examples), files
// written here byte by byte for every type/encoding/space, and hostile input.
#include <bzlib.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "tests/warning_capture.h"
#include "host/core/error.h"
#include "host/io/nrrd_io.h"
#include "host/io/volume_io.h"
#include "tests/zlib_streams.h"

namespace fs = std::filesystem;
using namespace closeup;

namespace {

const std::string kItkData = "/usr/share/doc/insighttoolkit5-examples/examples/Data/";


fs::path temp_dir() {
  const fs::path d = fs::temp_directory_path() / ("closeup_nrrd_test_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

void write_file(const fs::path& p, const std::string& bytes) {
  std::ofstream f(p, std::ios::binary);
  f.write(bytes.data(), std::streamsize(bytes.size()));
}

std::string read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

template <class T>
std::string bytes_of(const std::vector<T>& v, bool big_endian = false) {
  std::string out(v.size() * sizeof(T), '\0');
  std::memcpy(out.data(), v.data(), out.size());
  if (big_endian)
    for (size_t i = 0; i < v.size(); ++i) std::reverse(out.begin() + i * sizeof(T), out.begin() + (i + 1) * sizeof(T));
  return out;
}

std::string bzip2(const std::string& in) {
  unsigned len = unsigned(in.size() + in.size() / 100 + 1024);
  std::string out(len, '\0');
  EXPECT_EQ(BZ2_bzBuffToBuffCompress(out.data(), &len, const_cast<char*>(in.data()), unsigned(in.size()), 9, 0, 0),
            BZ_OK);
  out.resize(len);
  return out;
}

// A 4x3x2 ramp, value 100*k + 10*j + i - 50 (negative ones for signed types).
std::vector<double> ramp(bool allow_negative) {
  std::vector<double> v;
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 4; ++i) v.push_back(100.0 * k + 10 * j + i - (allow_negative ? 50 : 0));
  return v;
}

const char* kHeader3d =
    "NRRD0004\n"
    "# a comment\n"
    "type: %TYPE%\n"
    "dimension: 3\n"
    "space: left-posterior-superior\n"
    "sizes: 4 3 2\n"
    "space directions: (0,1.5,0) (-2,0,0) (0,0,3)\n"
    "kinds: domain domain domain\n"
    "endian: %ENDIAN%\n"
    "encoding: %ENC%\n"
    "space origin: (10,-20,30)\n"
    "some key:=some value\n";

std::string replaced(std::string s, const std::string& key, const std::string& value) {
  s.replace(s.find(key), key.size(), value);
  return s;
}

std::string header(const std::string& type, const std::string& enc, const std::string& endian = "little") {
  return replaced(replaced(replaced(kHeader3d, "%TYPE%", type), "%ENC%", enc), "%ENDIAN%", endian);
}

// The text after "field: " on its line.
std::string field(const std::string& text, const std::string& name) {
  const size_t at = text.find("\n" + name + ": ");
  if (at == std::string::npos) return "";
  const size_t start = at + name.size() + 3;
  return text.substr(start, text.find('\n', start) - start);
}

// The geometry kHeader3d states, converted by hand from LPS to RAS.
void expect_header3d_geometry(const Volume& v) {
  EXPECT_EQ(v.dims, glm::ivec3(4, 3, 2));
  const glm::dmat4& m = v.index_to_world;
  const double e = 1e-12;
  EXPECT_NEAR(m[0][0], 0, e); EXPECT_NEAR(m[0][1], -1.5, e); EXPECT_NEAR(m[0][2], 0, e);
  EXPECT_NEAR(m[1][0], 2, e); EXPECT_NEAR(m[1][1], 0, e); EXPECT_NEAR(m[1][2], 0, e);
  EXPECT_NEAR(m[2][0], 0, e); EXPECT_NEAR(m[2][1], 0, e); EXPECT_NEAR(m[2][2], 3, e);
  EXPECT_NEAR(m[3][0], -10, e); EXPECT_NEAR(m[3][1], 20, e); EXPECT_NEAR(m[3][2], 30, e);
}

template <class T>
void expect_ramp_type(const std::string& type, bool negative) {
  SCOPED_TRACE(type);
  const std::vector<double> r = ramp(negative);
  std::vector<T> values(r.begin(), r.end());
  for (const std::string endian : {"little", "big"}) {
    const std::string bytes = header(type, "raw", endian) + "\n" + bytes_of(values, endian == "big");
    const Volume v = parse_nrrd(bytes, "mem.nrrd", "t", "");
    expect_header3d_geometry(v);
    // Integers are stored exactly; floats are quantised to 16 bits over their
    // range (error at most half a step).
    const double tol = std::is_integral_v<T> ? 1e-9 : 0.5 * v.value_scale + 1e-9;
    for (size_t i = 0; i < r.size(); ++i) ASSERT_NEAR(v.value(i), r[i], tol) << "voxel " << i << " " << endian;
  }
}

}  // namespace

TEST(Nrrd, EveryTypeBothEndiansRawLpsToRas) {
  expect_ramp_type<int8_t>("signed char", true);
  expect_ramp_type<uint8_t>("uchar", false);
  expect_ramp_type<int16_t>("short", true);
  expect_ramp_type<uint16_t>("unsigned short", false);
  expect_ramp_type<int32_t>("int32", true);
  expect_ramp_type<uint32_t>("uint", false);
  expect_ramp_type<int64_t>("long long", true);
  expect_ramp_type<uint64_t>("uint64_t", false);
  expect_ramp_type<float>("float", true);
  expect_ramp_type<double>("double", true);
}

TEST(Nrrd, EncodingsAndSkips) {
  const std::vector<double> r = ramp(true);
  const std::vector<int16_t> values(r.begin(), r.end());
  const std::string raw = bytes_of(values);
  auto check = [&](const std::string& bytes, const std::string& what) {
    SCOPED_TRACE(what);
    const Volume v = parse_nrrd(bytes, "mem.nrrd", "t", "");
    expect_header3d_geometry(v);
    for (size_t i = 0; i < r.size(); ++i) ASSERT_NEAR(v.value(i), r[i], 1e-9) << i;
  };
  check(header("int16", "gzip") + "\n" + gzip(raw), "gzip");
  check(header("int16", "gz") + "\n" + gzip(raw.substr(0, 20)) + gzip(raw.substr(20)), "two gzip members");
  check(header("int16", "bzip2") + "\n" + bzip2(raw), "bzip2");
  std::string text;
  for (double x : r) text += std::to_string(int(x)) + (int(x) % 3 ? " " : "\n");
  check(header("int16", "ascii") + "\n" + text, "ascii");
  std::string hex;
  for (unsigned char c : raw) {
    char b[4];
    std::snprintf(b, sizeof b, "%02x", c);
    hex += b;
  }
  check(header("int16", "hex") + "\n" + hex, "hex");
  check(header("int16", "raw") + "byte skip: 5\n\nXXXXX" + raw, "byte skip");
  check(header("int16", "raw") + "byte skip: -1\n\nsome junk of any length" + raw, "byte skip -1");
  check(header("int16", "raw") + "line skip: 2\n\nline one\nline two\n" + raw, "line skip");
  check(header("int16", "gzip") + "byte skip: 3\n\n" + gzip("abc" + raw), "byte skip after decompression");
}

TEST(Nrrd, DetachedHeaderAndSpacings) {
  const fs::path d = temp_dir();
  const std::vector<double> r = ramp(false);
  const std::vector<uint16_t> values(r.begin(), r.end());
  write_file(d / "data.raw.gz", gzip(bytes_of(values)));
  write_file(d / "vol.nhdr",
             "NRRD0005\ntype: ushort\ndimension: 3\nsizes: 4 3 2\nspacings: 0.5 0.25 NaN\naxis mins: 1 2 3\n"
             "endian: little\nencoding: gzip\ndata file: data.raw.gz\n");
  const Volume v = load_volume((d / "vol.nhdr").string(), "det");
  EXPECT_EQ(v.dims, glm::ivec3(4, 3, 2));
  EXPECT_NEAR(v.index_to_world[0][0], 0.5, 1e-12);
  EXPECT_NEAR(v.index_to_world[1][1], 0.25, 1e-12);
  EXPECT_NEAR(v.index_to_world[2][2], 1.0, 1e-12);  // NaN spacing: unknown, 1 mm
  EXPECT_NEAR(v.index_to_world[3][0], 1.0, 1e-12);
  EXPECT_NEAR(v.index_to_world[3][2], 3.0, 1e-12);
  for (size_t i = 0; i < r.size(); ++i) ASSERT_NEAR(v.value(i), r[i], 1e-9);
  EXPECT_EQ(v.modality, Modality::Other);
  fs::remove_all(d);
}

TEST(Nrrd, RasLasAndNonSpatialAxisOfSizeOne) {
  const std::vector<float> values(24, 7.0f);
  const std::string ras =
      "NRRD0004\ntype: float\ndimension: 4\nspace: RAS\nsizes: 1 4 3 2\n"
      "space directions: none (1,0,0) (0,2,0) (0,0,3)\nkinds: scalar domain domain domain\n"
      "endian: little\nencoding: raw\nspace origin: (1,2,3)\n\n" +
      bytes_of(values);
  const Volume v = parse_nrrd(ras, "ras.nrrd", "t", "", Modality::CT);
  EXPECT_EQ(v.dims, glm::ivec3(4, 3, 2));
  EXPECT_EQ(v.modality, Modality::CT);
  EXPECT_NEAR(v.index_to_world[1][1], 2.0, 1e-12);
  EXPECT_NEAR(v.index_to_world[3][0], 1.0, 1e-12);
  EXPECT_NEAR(v.value(5), 7.0, 1e-6);
  std::string las = ras;
  las.replace(las.find("space: RAS"), 10, "space: left-anterior-superior");
  const Volume w = parse_nrrd(las, "las.nrrd", "t", "");
  EXPECT_NEAR(w.index_to_world[0][0], -1.0, 1e-12);  // x negated, y kept
  EXPECT_NEAR(w.index_to_world[1][1], 2.0, 1e-12);
  EXPECT_NEAR(w.index_to_world[3][0], -1.0, 1e-12);
  EXPECT_NEAR(w.index_to_world[3][1], 2.0, 1e-12);
}

// "centers" (NRRD spec): "axis mins" is where an axis starts; on a cell-
// centred axis that is the edge of the first cell, so its sample sits half a
// spacing further on; on a node-centred axis the first sample is at the min.
// With "space origin" the origin is the first sample whatever the centering.
TEST(Nrrd, CentersPlaceAxisMinsOnCellEdgesOrSamples) {
  const std::string data(8, '\0');
  const std::string head = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nspacings: 2 4 1\naxis mins: 10 20 30\n"
                           "encoding: raw\n";
  const Volume cell = parse_nrrd(head + "centers: cell cell node\n\n" + data, "c.nrrd", "t", "");
  EXPECT_NEAR(cell.index_to_world[3][0], 11.0, 1e-12);  // 10 + 2/2
  EXPECT_NEAR(cell.index_to_world[3][1], 22.0, 1e-12);  // 20 + 4/2
  EXPECT_NEAR(cell.index_to_world[3][2], 30.0, 1e-12);  // node: at the min
  const Volume none = parse_nrrd(head + "\n" + data, "n.nrrd", "t", "");
  EXPECT_NEAR(none.index_to_world[3][0], 10.0, 1e-12);  // no centering given: at the min, as before
  const Volume origin = parse_nrrd(
      "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nspace: RAS\nspace directions: (2,0,0) (0,4,0) (0,0,1)\n"
      "space origin: (10,20,30)\ncenters: cell cell cell\nencoding: raw\n\n" + data,
      "o.nrrd", "t", "");
  EXPECT_NEAR(origin.index_to_world[3][0], 10.0, 1e-12);
  EXPECT_NEAR(origin.index_to_world[3][1], 20.0, 1e-12);
}

// A space without a patient frame is taken as RAS, with a warning.
TEST(Nrrd, ScannerXyzIsTakenAsRasWithAWarning) {
  WarningCapture warnings;
  const Volume v = parse_nrrd(
      "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nspace: scanner-xyz\n"
      "space directions: (2,0,0) (0,3,0) (0,0,4)\nspace origin: (-1,-2,-3)\nencoding: raw\n\n" + std::string(8, '\0'),
      "s.nrrd", "t", "");
  EXPECT_NEAR(v.index_to_world[0][0], 2.0, 1e-12);
  EXPECT_NEAR(v.index_to_world[3][1], -2.0, 1e-12);
  EXPECT_TRUE(warnings.has("no patient orientation")) << warnings.all();
}

// Real files from insighttoolkit5-examples, checked against their header
// fields parsed here by hand and their raw data read directly.
TEST(Nrrd, ItkExamplesDetachedRaw) {
  for (const std::string name : {"BrainProtonDensitySliceBorder20", "BrainProtonDensitySliceBorder20DirectionPlus30"}) {
    SCOPED_TRACE(name);
    const fs::path nhdr = kItkData + name + ".nhdr";
    ASSERT_TRUE(fs::exists(nhdr)) << "install insighttoolkit5-examples (scripts/setup.sh)";
    const std::string text = read_file(nhdr);
    int nx = 0, ny = 0;
    ASSERT_EQ(std::sscanf(field(text, "sizes").c_str(), "%d %d", &nx, &ny), 2);
    double d[4];
    ASSERT_EQ(std::sscanf(field(text, "space directions").c_str(), "(%lf,%lf) (%lf,%lf)", &d[0], &d[1], &d[2], &d[3]), 4);
    const std::string raw = read_file(kItkData + name + ".raw");
    ASSERT_EQ(raw.size(), size_t(nx) * ny);

    const Volume v = load_volume(nhdr.string(), "itk");
    EXPECT_EQ(v.dims, glm::ivec3(nx, ny, 1));
    // No "space" field: coordinates as written (RAS).
    EXPECT_NEAR(v.index_to_world[0][0], d[0], 1e-12);
    EXPECT_NEAR(v.index_to_world[0][1], d[1], 1e-12);
    EXPECT_NEAR(v.index_to_world[1][0], d[2], 1e-12);
    EXPECT_NEAR(v.index_to_world[1][1], d[3], 1e-12);
    EXPECT_NEAR(glm::length(glm::dvec3(v.index_to_world[2])), 1.0, 1e-5);  // unit normal * min spacing
    for (const glm::ivec2 p : {glm::ivec2(0, 0), glm::ivec2(110, 128), glm::ivec2(60, 200), glm::ivec2(nx - 1, ny - 1)})
      EXPECT_NEAR(v.value(p.x, p.y, 0), double(uint8_t(raw[size_t(p.y) * nx + p.x])), 1e-9) << p.x << "," << p.y;
  }
}

TEST(Nrrd, GzipBombReadsOnlyWhatTheHeaderNeeds) {
  // 16 MiB of zeros compress to ~16 KiB; the header asks for 4 KiB.
  const std::string bomb = gzip(std::string(size_t(16) << 20, '\0'));
  const std::string bytes =
      "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 16 16 16\nencoding: gzip\n\n" + bomb;
  const Volume v = parse_nrrd(bytes, "bomb.nrrd", "t", "");
  EXPECT_EQ(v.voxel_count(), 4096u);
  EXPECT_EQ(v.max_value(), 0.0);
}

TEST(Nrrd, TooLargeRefusedBeforeAllocationWithSize) {
  set_volume_memory_limit(size_t(64) << 20);
  const std::string bytes = "NRRD0004\ntype: float\ndimension: 3\nsizes: 1000 1000 1000\nendian: little\n"
                            "encoding: gzip\n\n" + gzip("tiny");
  try {
    parse_nrrd(bytes, "big.nrrd", "t", "");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("big.nrrd"), std::string::npos) << w;
    // 1e9 voxels * (4 raw + 4 decoded + 2 stored) bytes = 9.3 GiB
    EXPECT_NE(w.find("needs 9.3 GiB"), std::string::npos) << w;
    EXPECT_NE(w.find("limit of 64.0 MiB"), std::string::npos) << w;
  }
  set_volume_memory_limit(0);
}

TEST(Nrrd, HostileHeadersGiveOneClearError) {
  const std::string ok_head = "NRRD0004\ntype: uchar\ndimension: 3\nencoding: raw\n";
  struct Case {
    std::string bytes, expect;
  };
  const std::vector<Case> cases = {
      {"hello", "not a NRRD file"},
      {ok_head + "sizes: 4 4 4\n\n" + std::string(10, 'x'), "holds 10 bytes"},
      {ok_head + "sizes: 2000000000 2000000000 2000000000\n\n", "2^31"},
      {ok_head + "sizes: 4 4 99999999999\n\n", "too large"},
      {ok_head + "sizes: 4 4 0\n\n", "must be >= 1"},
      {ok_head + "sizes: 4 4 -3\n\n", "must be >= 1"},
      {ok_head + "sizes: 2 2 2\nspacings: 1 0 1\n\n" + std::string(8, 'x'), "must be > 0"},
      {ok_head + "sizes: 2 2 2\nspacings: 1 -1 1\n\n" + std::string(8, 'x'), "must be > 0"},
      {ok_head + "sizes: 2 2 2\nspace: RAS\nspace directions: (1,0,0) (0,nan,0) (0,0,1)\n\n" + std::string(8, 'x'),
       "not finite"},
      {ok_head + "sizes: 2 2 2\nspace: RAS\nspace directions: (1,0,0) (0,0,0) (0,0,1)\n\n" + std::string(8, 'x'),
       "zero spacing"},
      {ok_head + "sizes: 2 2 2\nspace: RAS\nspace directions: (1,0,0) (2,0,0) (0,0,1)\n\n" + std::string(8, 'x'),
       "singular"},
      {ok_head + "sizes: 2 2 2\nspace: RAS\nspace origin: (1,inf,0)\n\n" + std::string(8, 'x'), "not finite"},
      {"NRRD0004\ntype: complex float\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n\n", "unknown data type"},
      {"NRRD0004\ntype: short\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n\n" + std::string(16, 'x'), "endian"},
      {ok_head + "sizes: 2 2 2\nencoding: raw\n\n", "given twice"},
      {"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: gzip\n\n" + gzip("abc"), "gzip data holds 3"},
      {"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: gzip\n\nnot gzip at all", "corrupt"},
      {"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: bzip2\n\n" + bzip2("ab"),
       "bzip2 data holds fewer bytes than the 8"},
      {"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: lzma\n\n", "unsupported encoding"},
      {"NRRD0004\ntype: uchar\ndimension: 4\nsizes: 3 2 2 2\nencoding: raw\n\n" + std::string(24, 'x'),
       "only scalar"},
      {ok_head + "sizes: 2 2 2\ndata file: /etc/passwd\n", "detached data is not allowed"},
      {ok_head + "sizes: 2 2 2\nline skip: 5\n\nab\n", "line skip"},
      {ok_head + "sizes: 2 2 2\nbyte skip: 9999999999999\n\nab\n", "byte skip"},
      {"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: ascii\n\n1 2 3 x", "not a number"},
      {"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: ascii\n\n1 2 3 300 5 6 7 8", "does not fit"},
      // Field values past teem's ~1 KiB stack buffers (nrrd_fuzz found a
      // "type" one; "encoding", "kinds" and "centers" crashed too): refused
      // before teem parses them.
      {"NRRD0004\ntype: unsign" + std::string(4000, '\1') + "\ndimension: 1\nsizes: 2\nencoding: raw\n\nab",
       "type: a header line of 4012 characters (at most 512)"},
      {ok_head + "sizes: 2 2 2\nkinds: " + std::string(3000, 'x') + "\n\n" + std::string(8, 'x'), "kinds: a header line"},
      {"NRRD0004\ntype: uchar\ndimension: 1\nsizes: 2\nencoding: " + std::string(3000, 'x') + "\n\nab",
       "encoding: a header line"},
      // Comments teem's airOneLinify reduces to nothing, then reads the byte
      // before (valgrind over nrrd_fuzz's corpus): refused before teem.
      {ok_head + "sizes: 2 2 2\n" + std::string("#\x02\0\0\x30\x38", 6) + "\n\n" + std::string(8, 'x'),
       "line 6 holds a control character (byte 0x02)"},
      {ok_head + "sizes: 2 2 2\n# \xc3\xa9\n\n" + std::string(8, 'x'), "line 6 is a comment or content of only non-ASCII"},
      {ok_head + "sizes: 2 2 2\ncontent: \xff\n\n" + std::string(8, 'x'), "line 6 is a comment or content"},
      // A last line without a newline, which teem would cut at its line
      // buffer's size (leaving a comment of only unprintable bytes): read
      // whole, so the header's real fault is what is reported.
      {"NRRD0004\n# " + std::string(40, '\x8d') + "s: (1,0)", "no blank line ends the header"},
  };
  for (const Case& c : cases) {
    try {
      parse_nrrd(c.bytes, "bad.nrrd", "t", "");
      ADD_FAILURE() << "no error for: " << c.expect;
    } catch (const Error& e) {
      const std::string w = e.what();
      EXPECT_EQ(w.rfind("bad.nrrd", 0), 0u) << w;
      EXPECT_NE(w.find(c.expect), std::string::npos) << "expected '" << c.expect << "' in: " << w;
      EXPECT_EQ(w.find('\n'), std::string::npos) << w;
    }
  }
}

// Comments, key/value pairs and "content" may be long (teem keeps them on
// the heap): only field lines are bounded.
TEST(Nrrd, LongCommentsAndKeyValuesAreRead) {
  const std::string text = "NRRD0004\n# " + std::string(3000, 'c') + "\ntype: uchar\ndimension: 3\nsizes: 2 1 1\n" +
                           "content: " + std::string(2000, 'k') + "\nnote:=" + std::string(3000, 'v') +
                           "\n# caf\xc3\xa9 \xc3\xa9" +
                           "\nencoding: raw\n\n" + std::string("\x05\x07", 2);
  const Volume v = parse_nrrd(text, "long.nrrd", "t", "");
  EXPECT_EQ(v.dims, glm::ivec3(2, 1, 1));
  EXPECT_NEAR(v.max_value(), 7.0, 1e-9);
}

// teem reports through biff, never on stderr: a run of bad files leaves
// stderr empty (the error is ours to print, once, in main()).
TEST(Nrrd, BadFilesPrintNothingOnStderr) {
  std::fflush(stderr);
  const int saved = ::dup(2);
  const fs::path log = temp_dir() / "stderr.txt";
  FILE* f = std::fopen(log.c_str(), "w");
  ASSERT_TRUE(f);
  ::dup2(::fileno(f), 2);
  int errors = 0;
  for (const std::string& bytes : {std::string("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: bzip2\n\nBZh9xx"),
                                  std::string("NRRD0004\ntype: short\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n\n"),
                                  std::string("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2\nencoding: raw\n\n")}) {
    try {
      parse_nrrd(bytes, "quiet.nrrd", "t", "");
    } catch (const Error&) {
      ++errors;
    }
  }
  std::fflush(stderr);
  ::dup2(saved, 2);
  ::close(saved);
  std::fclose(f);
  EXPECT_EQ(errors, 3);
  EXPECT_EQ(read_file(log), "");
}

TEST(Nrrd, MissingFile) {
  try {
    load_volume("/nonexistent/x.nrrd", "t");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/x.nrrd: no such file or directory");
  }
}
