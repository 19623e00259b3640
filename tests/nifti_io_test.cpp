// NIfTI loading and saving: every data type, every way a header can place the
// volume in the world, both versions, both byte orders, gzip, the closeup
// descrip tag, and a list of hostile files that must each give one clear
// Error. Test files are written at test time (write_nifti_raw, then byte
// patches at the offsets of niftilib's header structs) into the gtest temp dir.
#include "host/io/nifti_io.h"

#include <gtest/gtest.h>
#include <nifti1.h>
#include <nifti2.h>
#include <sys/resource.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include "host/core/error.h"
#include "host/core/volume.h"
#include "host/io/volume_io.h"
#include "tests/nifti_writer.h"

namespace closeup {
namespace {

namespace fs = std::filesystem;

std::vector<std::string>& warnings() {
  static std::vector<std::string> w;
  return w;
}
void capture_warning(const std::string& m) { warnings().push_back(m); }

bool any_warning_contains(const std::string& key) {
  for (const std::string& w : warnings())
    if (w.find(key) != std::string::npos) return true;
  return false;
}

class NiftiIo : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) / ("closeup_nifti_" + std::to_string(getpid())) /
           (std::string(info->test_suite_name()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    warnings().clear();
    old_sink_ = set_warning_sink(capture_warning);
  }
  void TearDown() override {
    set_warning_sink(old_sink_);
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
  WarningSink old_sink_ = nullptr;
};

// ---- helpers ----------------------------------------------------------------

std::vector<uint8_t> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {});
}

void write_bytes(const std::string& path, const std::vector<uint8_t>& b) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}

void write_gz(const std::string& path, const std::vector<uint8_t>& b) {
  gzFile f = gzopen(path.c_str(), "wb6");
  ASSERT_NE(f, nullptr);
  if (!b.empty()) {
    ASSERT_EQ(gzwrite(f, b.data(), unsigned(b.size())), int(b.size()));
  }
  ASSERT_EQ(gzclose(f), Z_OK);
}

template <class T>
void put(std::vector<uint8_t>& b, size_t offset, T value) {
  ASSERT_LE(offset + sizeof(T), b.size());
  std::memcpy(b.data() + offset, &value, sizeof(T));
}

#define N1(field) offsetof(nifti_1_header, field)
#define N2(field) offsetof(nifti_2_header, field)

double f32(double x) { return double(float(x)); }

glm::dmat4 float_rounded(const glm::dmat4& a) {
  glm::dmat4 r;
  for (int c = 0; c < 4; ++c)
    for (int k = 0; k < 4; ++k) r[c][k] = f32(a[c][k]);
  return r;
}

void expect_affine_near(const glm::dmat4& got, const glm::dmat4& want, double tol) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      EXPECT_NEAR(got[c][r], want[c][r], tol) << "affine row " << r << " column " << c;
}

// A sheared, rotated, translated sform (any affine is a valid sform).
glm::dmat4 test_sform() {
  glm::dmat4 a(1.0);
  a[0] = {0.9, 0.2, -0.1, 0};
  a[1] = {-0.15, 1.1, 0.3, 0};
  a[2] = {0.05, -0.25, 2.5, 0};
  a[3] = {-100.25, 40.5, 12.125, 1};
  return a;
}

// The NIfTI standard's qform (nifti1.h, "METHOD 2"), written out here rather
// than taken from niftilib so that the test checks the loader's convention.
glm::dmat4 qform_reference(double b, double c, double d, glm::dvec3 offset, glm::dvec3 spacing,
                           double qfac) {
  const double a = std::sqrt(std::max(0.0, 1.0 - (b * b + c * c + d * d)));
  const double R[3][3] = {
      {a * a + b * b - c * c - d * d, 2 * (b * c - a * d), 2 * (b * d + a * c)},
      {2 * (b * c + a * d), a * a + c * c - b * b - d * d, 2 * (c * d - a * b)},
      {2 * (b * d - a * c), 2 * (c * d + a * b), a * a + d * d - c * c - b * b}};
  glm::dmat4 m(1.0);
  const double s[3] = {spacing.x, spacing.y, spacing.z * qfac};
  for (int col = 0; col < 3; ++col)
    for (int row = 0; row < 3; ++row) m[col][row] = R[row][col] * s[col];
  m[3] = glm::dvec4(offset, 1.0);
  return m;
}

// Deterministic "random" fraction in [0, 1) for voxel i.
double frac(size_t i, uint32_t salt) {
  uint32_t h = uint32_t(i) * 2654435761u ^ (salt * 40503u + 0x9e3779b9u);
  h ^= h >> 15;
  h *= 2246822519u;
  h ^= h >> 13;
  return double(h) / 4294967296.0;
}

// Values of type T spanning [lo, hi], with lo and hi themselves present.
template <class T>
std::vector<T> test_values(size_t n, double lo, double hi, uint32_t salt) {
  std::vector<T> v(n);
  for (size_t i = 0; i < n; ++i) {
    const double x = lo + (hi - lo) * frac(i, salt);
    if constexpr (std::is_integral_v<T>)
      v[i] = T(std::clamp(std::llround(x), (long long)lo, (long long)hi));
    else
      v[i] = T(x);
  }
  v[3] = T(lo);
  v[n - 2] = T(hi);
  return v;
}

// A small NIfTI-1 u8 file placed by test_sform: the base of the hostile files.
NiftiRawSpec small_spec() {
  NiftiRawSpec s;
  s.datatype = DT_UINT8;
  s.dims = {4, 3, 2};
  std::vector<uint8_t> v(24);
  for (size_t i = 0; i < v.size(); ++i) v[i] = uint8_t(i * 10);
  s.set_voxels(v);
  s.sform_code = NIFTI_XFORM_SCANNER_ANAT;
  s.sform = test_sform();
  return s;
}

// load_nifti must throw one Error, one line, naming the file and the reason;
// and load_nifti_memory (the fuzzer's way in) the same reason for the same
// bytes, whenever there is a regular file to read them from.
void expect_load_error(const std::string& path, const std::string& key) {
  try {
    load_nifti(path, "hostile");
    ADD_FAILURE() << path << " loaded; expected an error containing '" << key << "'";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(path), std::string::npos) << "message does not name the file: " << m;
    EXPECT_NE(m.find(key), std::string::npos) << "message lacks '" << key << "': " << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << "message is not one line: " << m;
  }
  if (!fs::is_regular_file(path)) return;
  const std::vector<uint8_t> b = read_bytes(path);
  try {
    load_nifti_memory(std::string_view(reinterpret_cast<const char*>(b.data()), b.size()), "memory", "hostile");
    ADD_FAILURE() << path << " loaded from memory; expected an error containing '" << key << "'";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("memory: ", 0), 0u) << m;
    EXPECT_NE(m.find(key), std::string::npos) << "from memory, message lacks '" << key << "': " << m;
  }
}

// ---- every data type ---------------------------------------------------------

constexpr int kNx = 17, kNy = 9, kNz = 5;  // 17 > one 16^3 brick; odd sizes catch axis mix-ups

struct TypeCase {
  double lo, hi;        // raw value range
  double slope, inter;  // as written (NIfTI-1 stores them as float)
};

// Writes the values as `datatype`, loads them, and compares every voxel's
// physical value with slope * raw + inter computed here in double precision.
// Integer sources spanning at most 65536 codes are stored exactly by
// make_volume (tolerance: double rounding); the others are quantised in 65535
// steps over their range (tolerance: half a step).
template <class T>
void round_trip_type(const std::string& path, int datatype, const TypeCase& tc, int version) {
  SCOPED_TRACE(path);
  const size_t n = size_t(kNx) * kNy * kNz;
  const std::vector<T> raw = test_values<T>(n, tc.lo, tc.hi, uint32_t(datatype));
  NiftiRawSpec s;
  s.version = version;
  s.datatype = datatype;
  s.dims = {kNx, kNy, kNz};
  s.set_voxels(raw);
  s.scl_slope = tc.slope;
  s.scl_inter = tc.inter;
  s.sform_code = NIFTI_XFORM_SCANNER_ANAT;
  s.sform = test_sform();
  write_nifti_raw(path, s);

  const Volume v = load_nifti(path, "typed");
  ASSERT_EQ(v.dims, glm::ivec3(kNx, kNy, kNz));
  const double slope = version == 1 ? f32(tc.slope) : tc.slope;
  const double inter = version == 1 ? f32(tc.inter) : tc.inter;
  const bool scaled = slope != 0.0;
  std::vector<double> want(n);
  double pmin = std::numeric_limits<double>::infinity(), pmax = -pmin, amax = 0;
  for (size_t i = 0; i < n; ++i) {
    want[i] = scaled ? double(raw[i]) * slope + inter : double(raw[i]);
    pmin = std::min(pmin, want[i]);
    pmax = std::max(pmax, want[i]);
    amax = std::max(amax, std::fabs(want[i]));
  }
  const bool exact = std::is_integral_v<T> && (tc.hi - tc.lo) <= 65535.0;
  const double tol = (exact ? 0.0 : 0.5 * (pmax - pmin) / 65535.0) + 1e-12 * (amax + 1.0);
  double worst = 0;
  for (int k = 0; k < kNz; ++k)
    for (int j = 0; j < kNy; ++j)
      for (int i = 0; i < kNx; ++i) {
        const size_t l = (size_t(k) * kNy + j) * kNx + i;
        worst = std::max(worst, std::fabs(v.value(i, j, k) - want[l]));
      }
  EXPECT_LE(worst, tol) << "worst voxel error, exact=" << exact;
  // The range ends are present, so the extremes must come back too.
  EXPECT_NEAR(v.min_value(), pmin, tol);
  EXPECT_NEAR(v.max_value(), pmax, tol);
  expect_affine_near(v.index_to_world, version == 1 ? float_rounded(test_sform()) : test_sform(),
                     1e-12);
}

TEST_F(NiftiIo, EveryDataTypeRoundTrips) {
  for (int version : {1, 2}) {
    const std::string p = "v" + std::to_string(version) + "_";
    // Unscaled, full or large ranges.
    round_trip_type<uint8_t>(file(p + "u8.nii"), DT_UINT8, {0, 255, 0, 0}, version);
    round_trip_type<int8_t>(file(p + "i8.nii"), DT_INT8, {-128, 127, 0, 0}, version);
    round_trip_type<int16_t>(file(p + "i16.nii"), DT_INT16, {-32768, 32767, 0, 0}, version);
    round_trip_type<uint16_t>(file(p + "u16.nii"), DT_UINT16, {0, 65535, 0, 0}, version);
    round_trip_type<int32_t>(file(p + "i32.nii"), DT_INT32, {-2e9, 2.1e9, 0, 0}, version);
    round_trip_type<int32_t>(file(p + "i32_narrow.nii"), DT_INT32, {100000, 165535, 0, 0}, version);
    round_trip_type<uint32_t>(file(p + "u32.nii"), DT_UINT32, {0, 4.2e9, 0, 0}, version);
    round_trip_type<float>(file(p + "f32.nii"), DT_FLOAT32, {-1000.5, 3000.25, 0, 0}, version);
    round_trip_type<double>(file(p + "f64.nii"), DT_FLOAT64, {-1e-3, 2e-3, 0, 0}, version);
    // With slope and intercept (a negative slope too).
    round_trip_type<uint8_t>(file(p + "u8_s.nii"), DT_UINT8, {0, 255, -2.0, 7.0}, version);
    round_trip_type<int8_t>(file(p + "i8_s.nii"), DT_INT8, {-128, 127, 0.1, 0.3}, version);
    round_trip_type<int16_t>(file(p + "i16_s.nii"), DT_INT16, {-32768, 32767, 0.5, -1024}, version);
    round_trip_type<uint16_t>(file(p + "u16_s.nii"), DT_UINT16, {0, 65535, 0.37, -10.1}, version);
    round_trip_type<int32_t>(file(p + "i32_s.nii"), DT_INT32, {-2e9, 2.1e9, 1e-6, 5}, version);
    round_trip_type<uint32_t>(file(p + "u32_s.nii"), DT_UINT32, {0, 4.2e9, 0.25, -3}, version);
    round_trip_type<float>(file(p + "f32_s.nii"), DT_FLOAT32, {-1000.5, 3000.25, 3.0, 1.5},
                           version);
    round_trip_type<double>(file(p + "f64_s.nii"), DT_FLOAT64, {-1e-3, 2e-3, 1e4, -2}, version);
  }
}

TEST_F(NiftiIo, SlopeZeroIgnoresIntercept) {
  // NIfTI: scaling applies only when scl_slope is nonzero, intercept included.
  round_trip_type<int16_t>(file("zero_slope.nii"), DT_INT16, {-500, 500, 0.0, 100.0}, 1);
}

// ---- placement in the world ---------------------------------------------------

TEST_F(NiftiIo, SformOnlyIgnoresPixdim) {
  NiftiRawSpec s = small_spec();
  s.pixdim = {1, 0, 0, 0, 1, 1, 1, 1};  // invalid spacing is harmless when only the sform is used
  write_nifti_raw(file("s.nii"), s);
  const Volume v = load_nifti(file("s.nii"), "s");
  expect_affine_near(v.index_to_world, float_rounded(test_sform()), 1e-12);
  EXPECT_TRUE(warnings().empty());
}

TEST_F(NiftiIo, QformOnlyWithRotationAndQfacMinusOne) {
  // 40 degrees about the axis (1, 2, 3), spacing 0.8 x 1.2 x 2.5, qfac -1.
  const glm::dvec3 axis = glm::normalize(glm::dvec3(1, 2, 3));
  const double half = 0.5 * 40.0 * M_PI / 180.0;
  NiftiRawSpec s = small_spec();
  s.sform_code = 0;
  s.qform_code = NIFTI_XFORM_SCANNER_ANAT;
  s.quatern_b = axis.x * std::sin(half);
  s.quatern_c = axis.y * std::sin(half);
  s.quatern_d = axis.z * std::sin(half);
  s.qoffset = {-10.5, 20.25, 30.125};
  s.pixdim = {-1, 0.8, 1.2, 2.5, 1, 1, 1, 1};
  for (int version : {1, 2}) {
    s.version = version;
    const std::string path = file(std::string("q") + std::to_string(version) + ".nii");
    write_nifti_raw(path, s);
    const Volume v = load_nifti(path, "q");
    // NIfTI-1 stores the quaternion and spacing as float.
    auto r = [&](double x) { return version == 1 ? f32(x) : x; };
    const glm::dmat4 want = qform_reference(r(s.quatern_b), r(s.quatern_c), r(s.quatern_d),
                                            {r(s.qoffset.x), r(s.qoffset.y), r(s.qoffset.z)},
                                            {r(0.8), r(1.2), r(2.5)}, -1.0);
    expect_affine_near(v.index_to_world, want, 1e-9);
    EXPECT_LT(glm::determinant(glm::dmat3(v.index_to_world)), 0.0) << "qfac -1 flips k";
    const glm::dvec3 sp = v.spacing();
    EXPECT_NEAR(sp.x, 0.8, 1e-6);
    EXPECT_NEAR(sp.y, 1.2, 1e-6);
    EXPECT_NEAR(sp.z, 2.5, 1e-6);
  }
}

TEST_F(NiftiIo, QformQuarterTurnAboutZ) {
  // a = cos 45, d = sin 45: 90 degrees about +z, so +i points along +y and
  // +j along -x; known without any quaternion formula.
  NiftiRawSpec s = small_spec();
  s.sform_code = 0;
  s.qform_code = NIFTI_XFORM_ALIGNED_ANAT;
  s.quatern_d = std::sqrt(0.5);
  s.pixdim = {1, 2, 3, 4, 1, 1, 1, 1};
  s.qoffset = {1, 2, 3};
  s.version = 2;
  write_nifti_raw(file("z.nii"), s);
  const Volume v = load_nifti(file("z.nii"), "z");
  glm::dmat4 want(0.0);
  want[0] = {0, 2, 0, 0};
  want[1] = {-3, 0, 0, 0};
  want[2] = {0, 0, 4, 0};
  want[3] = {1, 2, 3, 1};
  expect_affine_near(v.index_to_world, want, 1e-12);
}

TEST_F(NiftiIo, SformWinsOverQform) {
  NiftiRawSpec s = small_spec();
  s.qform_code = NIFTI_XFORM_SCANNER_ANAT;
  s.quatern_c = 0.6;
  s.qoffset = {7, 8, 9};
  s.pixdim = {1, 3, 3, 3, 1, 1, 1, 1};
  write_nifti_raw(file("both.nii"), s);
  const Volume v = load_nifti(file("both.nii"), "both");
  expect_affine_near(v.index_to_world, float_rounded(test_sform()), 1e-12);
}

TEST_F(NiftiIo, NeitherFormUsesPixdimAndWarns) {
  NiftiRawSpec s = small_spec();
  s.sform_code = 0;
  s.pixdim = {1, 0.5, 0.75, 3.0, 1, 1, 1, 1};
  write_nifti_raw(file("none.nii"), s);
  const Volume v = load_nifti(file("none.nii"), "none");
  glm::dmat4 want(1.0);
  want[0][0] = 0.5;
  want[1][1] = 0.75;
  want[2][2] = 3.0;
  expect_affine_near(v.index_to_world, want, 1e-12);
  EXPECT_TRUE(any_warning_contains("neither sform nor qform"));
}

TEST_F(NiftiIo, SpatialUnitsBecomeMillimetres) {
  NiftiRawSpec s = small_spec();
  s.version = 2;
  s.xyzt_units = NIFTI_UNITS_METER | NIFTI_UNITS_SEC;  // time bits must not matter
  s.sform = test_sform() * 1e-3;
  s.sform[3][3] = 1.0;
  write_nifti_raw(file("m.nii"), s);
  expect_affine_near(load_nifti(file("m.nii"), "m").index_to_world, test_sform(), 1e-12);

  s.xyzt_units = NIFTI_UNITS_MICRON;
  s.sform = test_sform() * 1e3;
  s.sform[3][3] = 1.0;
  write_nifti_raw(file("um.nii"), s);
  expect_affine_near(load_nifti(file("um.nii"), "um").index_to_world, test_sform(), 1e-12);

  // A qform in metres: spacing and offsets both scale.
  NiftiRawSpec q = small_spec();
  q.version = 2;
  q.sform_code = 0;
  q.qform_code = 1;
  q.pixdim = {1, 0.001, 0.002, 0.003, 1, 1, 1, 1};
  q.qoffset = {0.01, -0.02, 0.03};
  q.xyzt_units = NIFTI_UNITS_METER;
  write_nifti_raw(file("qm.nii"), q);
  glm::dmat4 want(1.0);
  want[0][0] = 1;
  want[1][1] = 2;
  want[2][2] = 3;
  want[3] = {10, -20, 30, 1};
  expect_affine_near(load_nifti(file("qm.nii"), "qm").index_to_world, want, 1e-12);
}

TEST_F(NiftiIo, Nifti2KeepsDoublePrecision) {
  NiftiRawSpec s = small_spec();
  s.version = 2;
  s.sform[3] = {0.1, 1.0 / 3.0, -1e-7, 1};  // not representable as float
  s.scl_slope = 1.0 / 3.0;
  s.scl_inter = 0.1;
  write_nifti_raw(file("v2.nii"), s);
  const std::vector<uint8_t> b = read_bytes(file("v2.nii"));
  ASSERT_GE(b.size(), 544u);
  EXPECT_EQ(std::memcmp(b.data() + 4, "n+2\0\r\n\032\n", 8), 0);
  const Volume v = load_nifti(file("v2.nii"), "v2");
  expect_affine_near(v.index_to_world, s.sform, 1e-15);
  for (int i = 0; i < 24; ++i) EXPECT_NEAR(v.value(size_t(i)), i * 10 / 3.0 + 0.1, 1e-12);
}

TEST_F(NiftiIo, GzipBothVersions) {
  for (int version : {1, 2}) {
    NiftiRawSpec s = small_spec();
    s.version = version;
    const std::string path = file("g" + std::to_string(version) + ".nii.gz");
    write_nifti_raw(path, s);
    const std::vector<uint8_t> b = read_bytes(path);
    ASSERT_GE(b.size(), 2u);
    EXPECT_EQ(b[0], 0x1f);  // gzip magic: the file really is compressed
    EXPECT_EQ(b[1], 0x8b);
    const Volume v = load_nifti(path, "g");
    ASSERT_EQ(v.dims, glm::ivec3(4, 3, 2));
    for (int i = 0; i < 24; ++i) EXPECT_NEAR(v.value(size_t(i)), i * 10.0, 1e-12);
    // The same bytes from memory, compressed and not, give the same volume.
    const std::vector<uint8_t> plain = [&] {
      write_nifti_raw(file("p.nii"), s);
      return read_bytes(file("p.nii"));
    }();
    for (const std::vector<uint8_t>* bytes : {&b, &plain}) {
      const Volume m = load_nifti_memory(std::string_view(reinterpret_cast<const char*>(bytes->data()), bytes->size()),
                                         "memory", "g");
      ASSERT_EQ(m.dims, v.dims);
      EXPECT_EQ(m.index_to_world, v.index_to_world);
      EXPECT_EQ(m.stored, v.stored);
      EXPECT_EQ(m.value_scale, v.value_scale);
    }
  }
}

TEST_F(NiftiIo, BigEndianHeaderAndData) {
  for (int version : {1, 2}) {
    NiftiRawSpec s = small_spec();
    s.version = version;
    s.big_endian = true;
    s.datatype = DT_INT16;
    std::vector<int16_t> v16(24);
    for (int i = 0; i < 24; ++i) v16[size_t(i)] = int16_t(i * 1000 - 12000);
    s.set_voxels(v16);
    s.scl_slope = 0.5;
    s.scl_inter = 3;
    const std::string path = file("be" + std::to_string(version) + ".nii");
    write_nifti_raw(path, s);

    // The bytes really are big-endian (not just consistent with our reader).
    const std::vector<uint8_t> b = read_bytes(path);
    const size_t hs = version == 1 ? 348 : 540;
    ASSERT_GE(b.size(), hs + 4 + 48);
    EXPECT_EQ(b[0], 0);
    EXPECT_EQ(b[1], 0);
    EXPECT_EQ(b[2], hs >> 8);
    EXPECT_EQ(b[3], hs & 0xff);
    const size_t dt_at = version == 1 ? N1(datatype) : N2(datatype);
    EXPECT_EQ(b[dt_at], 0);
    EXPECT_EQ(b[dt_at + 1], DT_INT16);
    const size_t vox = hs + 4;
    EXPECT_EQ(int16_t((b[vox + 2] << 8) | b[vox + 3]), v16[1]);  // voxel 1, most significant first

    const Volume v = load_nifti(path, "be");
    for (int i = 0; i < 24; ++i) EXPECT_NEAR(v.value(size_t(i)), v16[size_t(i)] * 0.5 + 3, 1e-9);
    expect_affine_near(v.index_to_world, version == 1 ? float_rounded(test_sform()) : test_sform(),
                       1e-12);
  }
  // Big-endian doubles too (8-byte swaps), compressed.
  NiftiRawSpec s = small_spec();
  s.version = 2;
  s.big_endian = true;
  s.datatype = DT_FLOAT64;
  std::vector<double> vd(24);
  for (int i = 0; i < 24; ++i) vd[size_t(i)] = std::sin(i * 0.3);
  s.set_voxels(vd);
  write_nifti_raw(file("be64.nii.gz"), s);
  const Volume v = load_nifti(file("be64.nii.gz"), "be64");
  const double step = (v.max_value() - v.min_value()) / 65535.0;
  for (int i = 0; i < 24; ++i) EXPECT_NEAR(v.value(size_t(i)), vd[size_t(i)], 0.5 * step + 1e-12);
}

TEST_F(NiftiIo, FourDimensionalTakesFirstVolumeAndWarns) {
  NiftiRawSpec s = small_spec();
  s.dims = {4, 3, 2, 3};
  std::vector<uint8_t> v(72);
  for (size_t i = 0; i < v.size(); ++i) v[i] = uint8_t(i < 24 ? i : 200 + i % 3);
  s.set_voxels(v);
  write_nifti_raw(file("4d.nii.gz"), s);
  const Volume vol = load_nifti(file("4d.nii.gz"), "4d");
  ASSERT_EQ(vol.dims, glm::ivec3(4, 3, 2));
  for (int i = 0; i < 24; ++i) EXPECT_NEAR(vol.value(size_t(i)), double(i), 1e-12);
  EXPECT_TRUE(any_warning_contains("3 volumes; using the first"));
}

TEST_F(NiftiIo, LowerDimensionalFile) {
  NiftiRawSpec s = small_spec();
  s.dims = {5, 2};
  s.set_voxels(std::vector<uint8_t>{1, 2, 3, 4, 5, 6, 7, 8, 9, 10});
  write_nifti_raw(file("2d.nii"), s);
  const Volume v = load_nifti(file("2d.nii"), "2d");
  ASSERT_EQ(v.dims, glm::ivec3(5, 2, 1));
  EXPECT_NEAR(v.value(4, 1, 0), 10.0, 1e-12);
}

TEST_F(NiftiIo, NonFiniteVoxelsCountedAndWarned) {
  NiftiRawSpec s = small_spec();
  s.datatype = DT_FLOAT32;
  std::vector<float> f(24);
  for (size_t i = 0; i < f.size(); ++i) f[i] = float(i) - 5.0f;
  f[2] = std::numeric_limits<float>::quiet_NaN();
  f[7] = std::numeric_limits<float>::infinity();
  f[11] = -std::numeric_limits<float>::infinity();
  f[20] = std::numeric_limits<float>::quiet_NaN();
  s.set_voxels(f);
  write_nifti_raw(file("nan.nii"), s);
  const Volume v = load_nifti(file("nan.nii"), "nanvol");
  EXPECT_EQ(v.nonfinite_voxels, 4u);
  EXPECT_TRUE(any_warning_contains("4 NaN/Inf"));
  const double step = (18.0 - -5.0) / 65535.0;  // finite range is [-5, 18] (f[23] = 18)
  for (size_t i : {size_t(2), size_t(7), size_t(11), size_t(20)})
    EXPECT_NEAR(v.value(i), -5.0, 0.5 * step) << "non-finite voxel " << i << " reads as the min";
  for (size_t i : {size_t(0), size_t(5), size_t(23)}) EXPECT_NEAR(v.value(i), f[i], 0.5 * step);
}

TEST_F(NiftiIo, ExtensionsBeforeVoxOffsetAreSkipped) {
  write_nifti_raw(file("plain.nii"), small_spec());
  std::vector<uint8_t> b = read_bytes(file("plain.nii"));
  // One 32-byte extension (esize 32, ecode 4 = AFNI) between header and data.
  std::vector<uint8_t> ext(32, 'x');
  put<int32_t>(ext, 0, 32);
  put<int32_t>(ext, 4, 4);
  b[348] = 1;
  b.insert(b.begin() + 352, ext.begin(), ext.end());
  put<float>(b, N1(vox_offset), 352.0f + 32.0f);
  write_bytes(file("ext.nii"), b);
  write_gz(file("ext.nii.gz"), b);
  for (const char* name : {"ext.nii", "ext.nii.gz"}) {
    const Volume v = load_nifti(file(name), "ext");
    for (int i = 0; i < 24; ++i) EXPECT_NEAR(v.value(size_t(i)), i * 10.0, 1e-12) << name;
  }
}

TEST_F(NiftiIo, ModalityUnitsAndSuvFromDescripTag) {
  NiftiRawSpec s = small_spec();
  s.descrip = "closeup:modality=PT;units=Bq/ml;suvbw=0.000202";
  write_nifti_raw(file("pt.nii"), s);
  Volume v = load_nifti(file("pt.nii"), "pt");
  EXPECT_EQ(v.modality, Modality::PT);
  EXPECT_EQ(v.units, "Bq/ml");
  EXPECT_DOUBLE_EQ(v.suv_factor, 0.000202);
  EXPECT_EQ(v.name, "pt");
  // An explicit modality wins; units and SUV factor still come from the tag.
  v = load_nifti(file("pt.nii"), "pt", Modality::MR);
  EXPECT_EQ(v.modality, Modality::MR);
  EXPECT_EQ(v.units, "Bq/ml");

  s.descrip = "FSL5.0";  // any other descrip: nothing known
  write_nifti_raw(file("plain.nii"), s);
  v = load_nifti(file("plain.nii"), "plain");
  EXPECT_EQ(v.modality, Modality::Other);
  EXPECT_EQ(v.units, "");
  EXPECT_EQ(v.suv_factor, 0.0);

  s.descrip = "closeup:modality=XX;units=HU";  // unknown modality: warned, Other
  write_nifti_raw(file("xx.nii"), s);
  v = load_nifti(file("xx.nii"), "xx");
  EXPECT_EQ(v.modality, Modality::Other);
  EXPECT_EQ(v.units, "HU");
  EXPECT_TRUE(any_warning_contains("unknown modality"));
}

// The patient's weight, size and sex (for SUL) ride in aux_file; another
// tool's aux_file (a file name) or a malformed field leaves them unknown.
TEST_F(NiftiIo, PatientFiguresFromAuxFile) {
  NiftiRawSpec s = small_spec();
  s.aux_file = "kg=123.4;m=1.234;sex=F";
  write_nifti_raw(file("pt.nii"), s);
  Volume v = load_nifti(file("pt.nii"), "pt");
  EXPECT_DOUBLE_EQ(v.patient.weight_kg, 123.4);
  EXPECT_DOUBLE_EQ(v.patient.size_m, 1.234);
  EXPECT_EQ(v.patient.sex, 'F');
  for (const char* other : {"scan.hdr", "kg=-3;m=1.7", "kg=70;sex=X", "m=abc", "kg=70;;m=1.7"}) {
    s.aux_file = other;
    write_nifti_raw(file("other.nii"), s);
    v = load_nifti(file("other.nii"), "pt");
    EXPECT_EQ(v.patient.weight_kg, 0.0) << other;
    EXPECT_EQ(v.patient.size_m, 0.0) << other;
    EXPECT_EQ(v.patient.sex, 0) << other;
  }
  s.aux_file = std::string(24, 'x');
  EXPECT_THROW(write_nifti_raw(file("long.nii"), s), Error);
}

// ---- save_nifti ---------------------------------------------------------------

// A PET-like float volume on a rotated, translated grid with qfac -1.
Volume pet_volume() {
  const glm::ivec3 dims(19, 7, 4);
  std::vector<float> raw(size_t(dims.x) * dims.y * dims.z);
  for (size_t i = 0; i < raw.size(); ++i) raw[i] = float(12345.678 * frac(i, 7) - 10.0);
  const double t = 0.3;
  glm::dmat4 a(1.0);
  a[0] = {std::cos(t) * 2.0364, std::sin(t) * 2.0364, 0, 0};
  a[1] = {-std::sin(t) * 1.1, std::cos(t) * 1.1, 0, 0};
  a[2] = {0, 0, -3.27, 0};  // flipped k: qfac -1
  a[3] = {-123.456789, 0.1, 77.7, 1};
  Volume v = make_volume<float>("pet", Modality::PT, dims, a, raw.data());
  v.units = "Bq/ml";
  v.suv_factor = 1.0 / 4951.7;
  v.patient = {72.5, 1.785, 'F'};
  return v;
}

void expect_same_volume(const Volume& got, const Volume& want) {
  ASSERT_EQ(got.dims, want.dims);
  EXPECT_EQ(got.modality, want.modality);
  EXPECT_EQ(got.units, want.units);
  EXPECT_DOUBLE_EQ(got.suv_factor, want.suv_factor);
  EXPECT_DOUBLE_EQ(got.patient.weight_kg, want.patient.weight_kg);
  EXPECT_DOUBLE_EQ(got.patient.size_m, want.patient.size_m);
  EXPECT_EQ(got.patient.sex, want.patient.sex);
  expect_affine_near(got.index_to_world, want.index_to_world, 1e-9);
  double worst = 0, amax = 0;
  for (size_t i = 0; i < want.voxel_count(); ++i) {
    worst = std::max(worst, std::fabs(got.value(i) - want.value(i)));
    amax = std::max(amax, std::fabs(want.value(i)));
  }
  EXPECT_LE(worst, 1e-12 * (amax + 1.0)) << "saved values must come back exactly (double rounding)";
}

TEST_F(NiftiIo, SaveLoadRoundTrip) {
  const Volume v = pet_volume();
  for (const char* name : {"pet.nii", "pet.nii.gz"}) {
    save_nifti(v, file(name));
    expect_same_volume(load_nifti(file(name), "pet"), v);
  }
  // Only the two files: the temporary files were renamed away.
  size_t entries = 0;
  for (const auto& e : fs::directory_iterator(dir_)) {
    ++entries;
    EXPECT_TRUE(e.path().filename() == "pet.nii" || e.path().filename() == "pet.nii.gz")
        << e.path();
  }
  EXPECT_EQ(entries, 2u);
}

TEST_F(NiftiIo, SaveWritesMatchingQform) {
  const Volume v = pet_volume();
  save_nifti(v, file("pet.nii"));
  std::vector<uint8_t> b = read_bytes(file("pet.nii"));
  int32_t qcode, scode;
  std::memcpy(&qcode, b.data() + N2(qform_code), 4);
  std::memcpy(&scode, b.data() + N2(sform_code), 4);
  EXPECT_GT(qcode, 0);
  EXPECT_GT(scode, 0);
  // Without the sform the loader falls back on the qform: same placement.
  put<int32_t>(b, N2(sform_code), 0);
  write_bytes(file("qonly.nii"), b);
  expect_affine_near(load_nifti(file("qonly.nii"), "q").index_to_world, v.index_to_world, 1e-9);
}

TEST_F(NiftiIo, SaveShearedAffineHasNoQform) {
  const glm::ivec3 dims(3, 3, 3);
  std::vector<uint8_t> raw(27, 5);
  raw[13] = 9;
  const Volume v = make_volume<uint8_t>("shear", Modality::CT, dims, test_sform(), raw.data());
  save_nifti(v, file("shear.nii.gz"));
  const Volume back = load_nifti(file("shear.nii.gz"), "shear");
  expect_same_volume(back, v);
  // Read the header back to see the qform code.
  gzFile f = gzopen(file("shear.nii.gz").c_str(), "rb");
  ASSERT_NE(f, nullptr);
  nifti_2_header h;
  ASSERT_EQ(gzread(f, &h, sizeof h), int(sizeof h));
  gzclose(f);
  EXPECT_EQ(h.qform_code, 0);
  EXPECT_GT(h.sform_code, 0);
  EXPECT_EQ(h.datatype, DT_UINT16);
}

TEST_F(NiftiIo, SaveReplacesExistingFile) {
  Volume a = pet_volume();
  save_nifti(a, file("x.nii"));
  std::vector<uint8_t> raw(8, 3);
  const Volume b = make_volume<uint8_t>("b", Modality::MR, {2, 2, 2}, glm::dmat4(1.0), raw.data());
  save_nifti(b, file("x.nii"));
  const Volume back = load_nifti(file("x.nii"), "x");
  EXPECT_EQ(back.dims, glm::ivec3(2, 2, 2));
  EXPECT_EQ(back.modality, Modality::MR);
}

TEST_F(NiftiIo, SaveShortensLongUnitsAndWarnsAboutRegistration) {
  Volume v = pet_volume();
  v.units = std::string(70, 'u') + ";x";  // too long for descrip, and holds a separator
  v.registration[3] = {1, 2, 3, 1};
  save_nifti(v, file("long.nii"));
  EXPECT_TRUE(any_warning_contains("shortened"));
  EXPECT_TRUE(any_warning_contains("registration"));
  const Volume back = load_nifti(file("long.nii"), "long");
  EXPECT_EQ(back.modality, Modality::PT);
  EXPECT_DOUBLE_EQ(back.suv_factor, v.suv_factor);
  EXPECT_FALSE(back.units.empty());
  EXPECT_EQ(back.units, std::string(back.units.size(), 'u')) << back.units;
  // The file places the volume by index_to_world alone.
  expect_affine_near(back.index_to_world, v.index_to_world, 1e-9);
}

TEST_F(NiftiIo, SaveErrorNamesFile) {
  const std::string path = file("no/such/dir/out.nii");
  try {
    save_nifti(pet_volume(), path);
    ADD_FAILURE() << "save into a missing folder succeeded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

// ---- hostile files --------------------------------------------------------------

// The small valid file's bytes, to patch.
std::vector<uint8_t> base_bytes(const std::string& path, int version = 1) {
  NiftiRawSpec s = small_spec();
  s.version = version;
  write_nifti_raw(path, s);
  return read_bytes(path);
}

TEST_F(NiftiIo, HostileMissingEmptyAndForeignFiles) {
  expect_load_error(file("absent.nii"), "no such file");
  expect_load_error(dir_.string(), "not a regular file");
  write_bytes(file("empty.nii"), {});
  expect_load_error(file("empty.nii"), "truncated header");
  write_bytes(file("text.nii"), std::vector<uint8_t>(400, 'a'));
  expect_load_error(file("text.nii"), "not a NIfTI file");
  write_gz(file("text.nii.gz"), std::vector<uint8_t>(400, 'a'));
  expect_load_error(file("text.nii.gz"), "not a NIfTI file");

  std::vector<uint8_t> b = base_bytes(file("base.nii"));
  b[N1(magic) + 1] = 'x';
  write_bytes(file("magic.nii"), b);
  expect_load_error(file("magic.nii"), "not a NIfTI file");
  b[N1(magic) + 1] = 'i';  // "ni1": the two-file form
  write_bytes(file("pair.nii"), b);
  expect_load_error(file("pair.nii"), "not supported");

  std::vector<uint8_t> b2 = base_bytes(file("base2.nii"), 2);
  b2[N2(magic) + 4] = '\n';  // "\r\n" became "\n\n": a text-mode transfer
  write_bytes(file("magic2.nii"), b2);
  expect_load_error(file("magic2.nii"), "not a NIfTI file");
}

TEST_F(NiftiIo, HostileTruncation) {
  const std::vector<uint8_t> b = base_bytes(file("base.nii"));
  write_bytes(file("h200.nii"), std::vector<uint8_t>(b.begin(), b.begin() + 200));
  expect_load_error(file("h200.nii"), "truncated header");
  write_gz(file("h200.nii.gz"), std::vector<uint8_t>(b.begin(), b.begin() + 200));
  expect_load_error(file("h200.nii.gz"), "truncated header");
  const std::vector<uint8_t> b2 = base_bytes(file("base2.nii"), 2);
  write_bytes(file("h2.nii"), std::vector<uint8_t>(b2.begin(), b2.begin() + 400));
  expect_load_error(file("h2.nii"), "truncated header");

  write_bytes(file("d.nii"), std::vector<uint8_t>(b.begin(), b.end() - 1));
  expect_load_error(file("d.nii"), "truncated data");
  write_gz(file("d.nii.gz"), std::vector<uint8_t>(b.begin(), b.end() - 1));
  expect_load_error(file("d.nii.gz"), "truncated data");
  write_bytes(file("noext.nii"), std::vector<uint8_t>(b.begin(), b.begin() + 350));
  expect_load_error(file("noext.nii"), "truncated data");

  // The gzip stream itself cut short.
  NiftiRawSpec s = small_spec();
  s.dims = {64, 64, 16};
  std::vector<uint8_t> v(64 * 64 * 16);
  for (size_t i = 0; i < v.size(); ++i) v[i] = uint8_t(frac(i, 3) * 256);  // incompressible
  s.set_voxels(v);
  write_nifti_raw(file("big.nii.gz"), s);
  const std::vector<uint8_t> g = read_bytes(file("big.nii.gz"));
  write_bytes(file("cut.nii.gz"), std::vector<uint8_t>(g.begin(), g.begin() + g.size() / 2));
  expect_load_error(file("cut.nii.gz"), "truncated data");
}

TEST_F(NiftiIo, HostileCorruptGzip) {
  write_nifti_raw(file("ok.nii.gz"), small_spec());
  std::vector<uint8_t> g = read_bytes(file("ok.nii.gz"));
  ASSERT_GT(g.size(), 12u);
  g[10] = 0xff;  // first deflate block header: BTYPE 11 is reserved, invalid
  write_bytes(file("bad.nii.gz"), g);
  expect_load_error(file("bad.nii.gz"), "corrupt gzip data");
}

TEST_F(NiftiIo, HostileDimensions) {
  const std::vector<uint8_t> base = base_bytes(file("base.nii"));
  struct Case {
    const char* name;
    std::function<void(std::vector<uint8_t>&)> patch;
    const char* key;
  };
  const std::vector<Case> cases = {
      {"dim0_zero", [](auto& b) { put<int16_t>(b, N1(dim), 0); }, "dim[0]"},
      {"dim0_eight", [](auto& b) { put<int16_t>(b, N1(dim), 8); }, "dim[0]"},
      {"dim2_zero", [](auto& b) { put<int16_t>(b, N1(dim) + 4, 0); }, "must be >= 1"},
      {"dim1_negative", [](auto& b) { put<int16_t>(b, N1(dim) + 2, -5); }, "must be >= 1"},
      {"dim4_zero",
       [](auto& b) {
         put<int16_t>(b, N1(dim), 4);
         put<int16_t>(b, N1(dim) + 8, 0);
       },
       "must be >= 1"},
      {"huge",
       [](auto& b) {
         for (int i = 1; i <= 3; ++i) put<int16_t>(b, N1(dim) + 2 * i, 32767);
       },
       "more than 2^31 voxels"},
  };
  for (const Case& c : cases) {
    std::vector<uint8_t> b = base;
    c.patch(b);
    write_bytes(file(std::string(c.name) + ".nii"), b);
    expect_load_error(file(std::string(c.name) + ".nii"), c.key);
  }

  // NIfTI-2's 64-bit dims: products that overflow even int64.
  const std::vector<uint8_t> base2 = base_bytes(file("base2.nii"), 2);
  std::vector<uint8_t> b = base2;
  for (int i = 1; i <= 3; ++i) put<int64_t>(b, N2(dim) + 8 * i, int64_t(1) << 40);
  write_bytes(file("huge2.nii"), b);
  expect_load_error(file("huge2.nii"), "overflow");
  b = base2;
  put<int64_t>(b, N2(dim) + 8, int64_t(1) << 62);
  put<int64_t>(b, N2(dim) + 16, 4);
  write_bytes(file("wrap2.nii"), b);
  expect_load_error(file("wrap2.nii"), "overflow");
  b = base2;
  put<int64_t>(b, N2(dim), 7);
  for (int i = 4; i <= 7; ++i) put<int64_t>(b, N2(dim) + 8 * i, (int64_t(1) << 31) - 1);
  write_bytes(file("frames2.nii"), b);
  expect_load_error(file("frames2.nii"), "overflow");
}

TEST_F(NiftiIo, HostileDatatypeAndBitpix) {
  const std::vector<uint8_t> base = base_bytes(file("base.nii"));
  std::vector<uint8_t> b = base;
  put<int16_t>(b, N1(datatype), 9999);
  write_bytes(file("dt.nii"), b);
  expect_load_error(file("dt.nii"), "unknown datatype");
  b = base;
  put<int16_t>(b, N1(datatype), DT_COMPLEX64);
  put<int16_t>(b, N1(bitpix), 64);
  write_bytes(file("complex.nii"), b);
  expect_load_error(file("complex.nii"), "unsupported datatype");
  b = base;
  put<int16_t>(b, N1(datatype), DT_RGB24);
  put<int16_t>(b, N1(bitpix), 24);
  write_bytes(file("rgb.nii"), b);
  expect_load_error(file("rgb.nii"), "unsupported datatype");
  b = base;
  put<int16_t>(b, N1(bitpix), 16);
  write_bytes(file("bitpix.nii"), b);
  expect_load_error(file("bitpix.nii"), "bitpix");
}

TEST_F(NiftiIo, HostileGeometry) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const std::vector<uint8_t> base = base_bytes(file("base.nii"));
  // The same file with only a qform (identity rotation, spacing 1).
  std::vector<uint8_t> qbase = base;
  put<int16_t>(qbase, N1(sform_code), 0);
  put<int16_t>(qbase, N1(qform_code), 1);
  std::vector<uint8_t> nbase = base;  // neither form
  put<int16_t>(nbase, N1(sform_code), 0);

  struct Case {
    const char* name;
    const std::vector<uint8_t>* from;
    std::function<void(std::vector<uint8_t>&)> patch;
    const char* key;
  };
  const std::vector<Case> cases = {
      {"sform_nan", &base, [&](auto& b) { put<float>(b, N1(srow_x) + 4, nan); }, "not finite"},
      {"sform_inf", &base, [&](auto& b) { put<float>(b, N1(srow_z) + 12, inf); }, "not finite"},
      {"qform_nan", &qbase, [&](auto& b) { put<float>(b, N1(quatern_b), nan); }, "not finite"},
      {"qoffset_inf", &qbase, [&](auto& b) { put<float>(b, N1(qoffset_y), -inf); }, "not finite"},
      {"pixdim_nan", &qbase, [&](auto& b) { put<float>(b, N1(pixdim) + 8, nan); }, "not finite"},
      {"pixdim_zero", &qbase, [&](auto& b) { put<float>(b, N1(pixdim) + 4, 0.f); },
       "spacing must be > 0"},
      {"pixdim_negative", &qbase, [&](auto& b) { put<float>(b, N1(pixdim) + 12, -2.f); },
       "spacing must be > 0"},
      {"pixdim_zero_noform", &nbase, [&](auto& b) { put<float>(b, N1(pixdim) + 8, 0.f); },
       "spacing must be > 0"},
      {"sform_zero_row", &base,
       [&](auto& b) {
         for (int c = 0; c < 3; ++c) put<float>(b, N1(srow_z) + 4 * c, 0.f);
       },
       "singular"},
      {"sform_equal_columns", &base,
       [&](auto& b) {
         put<float>(b, N1(srow_x) + 4, 0.9f);  // column j := column i
         put<float>(b, N1(srow_y) + 4, 0.2f);
         put<float>(b, N1(srow_z) + 4, -0.1f);
       },
       "singular"},
      {"vox_offset_small", &base, [&](auto& b) { put<float>(b, N1(vox_offset), 100.f); },
       "vox_offset"},
      {"vox_offset_nan", &base, [&](auto& b) { put<float>(b, N1(vox_offset), nan); }, "vox_offset"},
      {"vox_offset_fraction", &base, [&](auto& b) { put<float>(b, N1(vox_offset), 352.5f); },
       "vox_offset"},
      {"vox_offset_huge", &base, [&](auto& b) { put<float>(b, N1(vox_offset), 1e30f); },
       "vox_offset"},
      {"vox_offset_past_end", &base, [&](auto& b) { put<float>(b, N1(vox_offset), 1e9f); },
       "truncated data"},
  };
  for (const Case& c : cases) {
    std::vector<uint8_t> b = *c.from;
    c.patch(b);
    write_bytes(file(std::string(c.name) + ".nii"), b);
    expect_load_error(file(std::string(c.name) + ".nii"), c.key);
    write_gz(file(std::string(c.name) + ".nii.gz"), b);
    expect_load_error(file(std::string(c.name) + ".nii.gz"), c.key);
  }
}

TEST_F(NiftiIo, GzipBombReadsOnlyTheHeaderSize) {
  // 64 voxels declared, 32 MiB of zeros after them: only 64 bytes are read.
  NiftiRawSpec s = small_spec();
  s.dims = {4, 4, 4};
  s.set_voxels(std::vector<uint8_t>(64, 7));
  write_nifti_raw(file("small.nii"), s);
  std::vector<uint8_t> b = read_bytes(file("small.nii"));
  b.resize(b.size() + (size_t(32) << 20), 0);
  write_gz(file("bomb.nii.gz"), b);
  const Volume v = load_nifti(file("bomb.nii.gz"), "bomb");
  ASSERT_EQ(v.dims, glm::ivec3(4, 4, 4));
  EXPECT_NEAR(v.max_value(), 7.0, 1e-12);

  // A header claiming 2.1e9 doubles (17 GB) over a 1 MiB stream: the
  // loader must report the truncation after reading what is there, not
  // allocate the claimed size first (which would exhaust this machine).
  std::vector<uint8_t> b2 = base_bytes(file("base2.nii"), 2);
  put<int16_t>(b2, N2(datatype), DT_FLOAT64);
  put<int16_t>(b2, N2(bitpix), 64);
  put<int64_t>(b2, N2(dim) + 8, 46340);
  put<int64_t>(b2, N2(dim) + 16, 46340);
  put<int64_t>(b2, N2(dim) + 24, 1);
  b2.resize(b2.size() + (size_t(1) << 20), 0);
  write_gz(file("claim.nii.gz"), b2);
  // The memory limit (host/io/volume_io.h) refuses the claim before
  // anything is read...
  set_volume_memory_limit(size_t(1) << 30);
  expect_load_error(file("claim.nii.gz"), "of memory, more than the limit");
  // ...and with a limit that would allow it, the read stops at the data.
  set_volume_memory_limit(size_t(64) << 30);
  expect_load_error(file("claim.nii.gz"), "truncated data");
  set_volume_memory_limit(0);
  // Peak resident memory of this process so far stays far below the 17 GB
  // claimed (the 32 MiB bomb above is the largest real buffer).
  rusage ru{};
  ASSERT_EQ(getrusage(RUSAGE_SELF, &ru), 0);
  EXPECT_LT(double(ru.ru_maxrss) * 1024.0, 2.0 * (1u << 30)) << "peak RSS in bytes";
}

// Random byte changes in the header of valid files: each load either succeeds
// or throws one Error naming the file; never a crash (run under ASan/UBSan or
// valgrind to see memory errors).
TEST_F(NiftiIo, HostileRandomHeaderMutations) {
  std::mt19937 rng(12345);
  for (int version : {1, 2}) {
    NiftiRawSpec s = small_spec();
    s.version = version;
    s.qform_code = 1;
    s.quatern_c = 0.3;
    s.descrip = "closeup:modality=CT;units=HU;suvbw=0";
    write_nifti_raw(file("seed.nii"), s);
    const std::vector<uint8_t> seed = read_bytes(file("seed.nii"));
    const size_t hs = version == 1 ? 348 : 540;
    int loaded = 0, failed = 0;
    for (int iter = 0; iter < 300; ++iter) {
      std::vector<uint8_t> b = seed;
      const int flips = 1 + int(rng() % 4);
      for (int f = 0; f < flips; ++f) b[rng() % hs] = uint8_t(rng());
      const std::string path = file(iter % 2 ? "m.nii.gz" : "m.nii");
      if (iter % 2)
        write_gz(path, b);
      else
        write_bytes(path, b);
      try {
        const Volume v = load_nifti(path, "m");
        EXPECT_EQ(v.stored.size(), v.voxel_count());
        ++loaded;
      } catch (const Error& e) {
        const std::string m = e.what();
        EXPECT_EQ(m.rfind(path + ": ", 0), 0u) << m;
        EXPECT_EQ(m.find('\n'), std::string::npos) << m;
        ++failed;
      }
    }
    // Both outcomes occur: many header bytes are irrelevant, many are not.
    EXPECT_GT(loaded, 0);
    EXPECT_GT(failed, 0);
  }
}

}  // namespace
}  // namespace closeup
