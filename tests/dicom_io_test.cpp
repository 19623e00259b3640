// DICOM series: real files shipped by python3-pydicom (checked against
// values and positions read independently through GDCM's own API), series
// written here with GDCM (oblique, shuffled, uneven, missing, tilted, PET
// with SUV tags), and the committed hostile corpus (tests/data/hostile).
#include <gdcmAttribute.h>
#include <gdcmDataSet.h>
#include <gdcmImage.h>
#include <gdcmImageReader.h>
#include <gdcmItem.h>
#include <gdcmReader.h>
#include <gdcmSequenceOfItems.h>
#include <gdcmWriter.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "tests/error_of.h"
#include "tests/dicom_writer.h"
#include "tests/warning_capture.h"
#include "host/io/dicom/codestream.h"
#include "host/io/dicom/series.h"
#include "host/core/error.h"
#include "host/io/suv.h"
#include "host/io/transform_io.h"
#include "host/io/volume_io.h"

namespace fs = std::filesystem;
using namespace closeup;
using namespace closeup_test;

namespace {

const std::string kPydicom = "/usr/lib/python3/dist-packages/pydicom/data/test_files/";


fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("closeup_dicom_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

glm::dvec3 world(const Volume& v, glm::dvec3 ijk) { return glm::dvec3(v.index_to_world * glm::dvec4(ijk, 1.0)); }
glm::dvec3 ras_of_lps(glm::dvec3 p) { return {-p.x, -p.y, p.z}; }

void expect_near(glm::dvec3 a, glm::dvec3 b, double tol, const std::string& what) {
  EXPECT_NEAR(a.x, b.x, tol) << what;
  EXPECT_NEAR(a.y, b.y, tol) << what;
  EXPECT_NEAR(a.z, b.z, tol) << what;
}

// ---- independent reading through GDCM's API -------------------------------

struct GdcmSlice {
  glm::dvec3 ipp;
  double slope = 1, intercept = 0;
  int rows = 0, cols = 0;
  std::vector<double> raw;  // decoded stored values, row-major
};

GdcmSlice read_with_gdcm(const std::string& path) {
  gdcm::ImageReader r;
  r.SetFileName(path.c_str());
  EXPECT_TRUE(r.Read()) << path;
  const gdcm::DataSet& ds = r.GetFile().GetDataSet();
  GdcmSlice s;
  gdcm::Attribute<0x0020, 0x0032> ipp;
  ipp.SetFromDataSet(ds);
  s.ipp = {ipp[0], ipp[1], ipp[2]};
  if (ds.FindDataElement(gdcm::Tag(0x0028, 0x1053))) {
    gdcm::Attribute<0x0028, 0x1053> a;
    a.SetFromDataSet(ds);
    s.slope = a.GetValue();
  }
  if (ds.FindDataElement(gdcm::Tag(0x0028, 0x1052))) {
    gdcm::Attribute<0x0028, 0x1052> a;
    a.SetFromDataSet(ds);
    s.intercept = a.GetValue();
  }
  const gdcm::Image& img = r.GetImage();
  s.cols = int(img.GetDimension(0));
  s.rows = int(img.GetDimension(1));
  std::vector<char> buf(img.GetBufferLength());
  EXPECT_TRUE(img.GetBuffer(buf.data()));
  const gdcm::PixelFormat& pf = img.GetPixelFormat();
  for (int i = 0; i < s.cols * s.rows; ++i) {
    if (pf.GetBitsAllocated() == 16) {
      int16_t v;
      std::memcpy(&v, buf.data() + 2 * i, 2);
      s.raw.push_back(pf.GetPixelRepresentation() ? double(v) : double(uint16_t(v)));
    } else {
      s.raw.push_back(double(uint8_t(buf[i])));
    }
  }
  return s;
}

}  // namespace

// ---- real data --------------------------------------------------------------

TEST(Dicom, RealCtSeriesGeometryAndValues) {
  const std::string dir = kPydicom + "dicomdirtests/98892001/CT5N";
  ASSERT_TRUE(fs::is_directory(dir)) << "install python3-pydicom (scripts/setup.sh)";
  const Volume v = load_volume(dir, "ct");
  EXPECT_EQ(v.modality, Modality::CT);
  EXPECT_EQ(v.units, "HU");
  ASSERT_EQ(v.dims, glm::ivec3(16, 16, 5));

  // Read every file independently; sort by z (the series is axial: normal +z).
  std::vector<GdcmSlice> slices;
  for (const auto& e : fs::directory_iterator(dir)) slices.push_back(read_with_gdcm(e.path().string()));
  std::sort(slices.begin(), slices.end(), [](const GdcmSlice& a, const GdcmSlice& b) { return a.ipp.z < b.ipp.z; });
  ASSERT_EQ(slices.size(), 5u);
  // First and last slice positions through the loader's affine.
  expect_near(world(v, {0, 0, 0}), ras_of_lps(slices.front().ipp), 1e-6, "first slice");
  expect_near(world(v, {0, 0, 4}), ras_of_lps(slices.back().ipp), 1e-6, "last slice");
  // Spacing from positions (2.5 mm), not SliceThickness.
  EXPECT_NEAR(glm::length(glm::dvec3(v.index_to_world[2])), (slices.back().ipp.z - slices.front().ipp.z) / 4, 1e-9);
  EXPECT_NEAR(glm::length(glm::dvec3(v.index_to_world[0])), 0.488281, 1e-6);
  for (int k = 0; k < 5; ++k)
    for (const glm::ivec2 p : {glm::ivec2(0, 0), glm::ivec2(7, 9), glm::ivec2(15, 3), glm::ivec2(15, 15)}) {
      const GdcmSlice& s = slices[size_t(k)];
      const double hu = s.raw[size_t(p.y) * s.cols + p.x] * s.slope + s.intercept;
      EXPECT_NEAR(v.value(p.x, p.y, k), hu, 1e-9) << "k=" << k << " at " << p.x << "," << p.y;
    }
}

TEST(Dicom, RealFolderWithSeveralSeries) {
  const std::string dir = kPydicom + "dicomdirtests/98892001";
  ASSERT_TRUE(fs::is_directory(dir)) << "install python3-pydicom (scripts/setup.sh)";
  const std::vector<SeriesInfo> series = list_series(dir);
  ASSERT_EQ(series.size(), 2u);
  std::string ct5n, ct2n;
  for (const SeriesInfo& s : series) {
    EXPECT_EQ(s.modality, "CT");
    EXPECT_EQ(s.dims.x, 16);
    (s.files == 5 ? ct5n : ct2n) = s.uid;
    EXPECT_EQ(s.dims.z, s.files);
  }
  ASSERT_FALSE(ct5n.empty());
  ASSERT_FALSE(ct2n.empty());
  EXPECT_NE(format_series_table(dir, series).find(dir + "#" + ct5n), std::string::npos);
  try {
    load_volume(dir, "x");
    ADD_FAILURE() << "several series must be an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("holds 2 series"), std::string::npos) << e.what();
  }
  EXPECT_EQ(load_volume(dir + "#" + ct5n, "x").dims, glm::ivec3(16, 16, 5));
  // CT2N holds two localizers at right angles: not one stack.
  try {
    load_volume(dir + "#" + ct2n, "x");
    ADD_FAILURE() << "mixed orientations must be an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("mixed orientations"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_volume(dir + "#1.2.3.no.such.series", "x"), Error);
}

TEST(Dicom, RealMrInEveryTransferSyntaxGdcmDecodes) {
  const std::string ref_path = kPydicom + "MR_small.dcm";
  ASSERT_TRUE(fs::exists(ref_path)) << "install python3-pydicom (scripts/setup.sh)";
  const GdcmSlice ref = read_with_gdcm(ref_path);
  for (const std::string name : {"MR_small.dcm", "MR_small_implicit.dcm", "MR_small_bigendian.dcm", "MR_small_RLE.dcm",
                                 "MR_small_jpeg_ls_lossless.dcm", "MR_small_jp2klossless.dcm"}) {
    SCOPED_TRACE(name);
    const Volume v = load_volume(kPydicom + name, "mr");
    EXPECT_EQ(v.modality, Modality::MR);
    EXPECT_EQ(v.units, "");
    ASSERT_EQ(v.dims, glm::ivec3(64, 64, 1));
    expect_near(world(v, {0, 0, 0}), ras_of_lps(ref.ipp), 1e-6, "position");
    EXPECT_NEAR(glm::length(glm::dvec3(v.index_to_world[0])), 0.3125, 1e-9);
    size_t mismatches = 0;
    for (int j = 0; j < 64; ++j)
      for (int i = 0; i < 64; ++i)
        mismatches += std::fabs(v.value(i, j, 0) - (ref.raw[size_t(j) * 64 + i] * ref.slope + ref.intercept)) > 1e-9;
    EXPECT_EQ(mismatches, 0u);
  }
}

// ---- series written here ------------------------------------------------------

TEST(Dicom, ObliqueShuffledSeries) {
  const fs::path dir = fresh_dir("oblique");
  // Rotate the axial frame 25 degrees about (1, 1, 0)/sqrt(2) (LPS).
  const double a = 25.0 * 3.14159265358979323846 / 180.0;
  const glm::dvec3 u = glm::normalize(glm::dvec3(1, 1, 0));
  auto rot = [&](glm::dvec3 x) {
    return x * std::cos(a) + glm::cross(u, x) * std::sin(a) + u * glm::dot(u, x) * (1 - std::cos(a));
  };
  const glm::dvec3 row = rot({1, 0, 0}), col = rot({0, 1, 0}), n = glm::cross(row, col);
  const glm::dvec3 origin(-40.0, 25.0, 100.0);
  const std::vector<SliceSpec> slices = stack({0, 2, 4, 6, 8, 10}, origin, row, col);
  write_stack(dir, slices, {3, 0, 5, 1, 4, 2});
  WarningCapture wc;
  const Volume v = load_volume(dir.string(), "ct");
  EXPECT_TRUE(g_warnings.empty()) << wc.all();
  ASSERT_EQ(v.dims, glm::ivec3(5, 4, 6));
  const glm::dmat4& m = v.index_to_world;
  expect_near(glm::dvec3(m[0]), ras_of_lps(row * 0.6), 1e-5, "column 0 = row direction * column spacing");
  expect_near(glm::dvec3(m[1]), ras_of_lps(col * 0.8), 1e-5, "column 1 = column direction * row spacing");
  expect_near(glm::dvec3(m[2]), ras_of_lps(n * 2.0), 1e-5, "column 2 = normal * slice spacing");
  expect_near(glm::dvec3(m[3]), ras_of_lps(origin), 1e-5, "origin = first slice");
  for (int k = 0; k < 6; ++k) {
    expect_near(world(v, {0, 0, k}), ras_of_lps(slices[size_t(k)].ipp), 1e-5, "slice " + std::to_string(k));
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 5; ++i) ASSERT_NEAR(v.value(i, j, k), pattern(k, i, j) - 1024.0, 1e-9);
  }
}

TEST(Dicom, UnevenSpacingWarnsAndUsesTheMean) {
  const fs::path dir = fresh_dir("uneven");
  write_stack(dir, stack({0, 2, 4.3, 6, 8}, glm::dvec3(0.0), {1, 0, 0}, {0, 1, 0}), {0, 1, 2, 3, 4});
  WarningCapture wc;
  const Volume v = load_volume(dir.string(), "ct");
  EXPECT_TRUE(wc.has("uneven slice spacing")) << wc.all();
  EXPECT_NEAR(v.index_to_world[2][2], 2.0, 1e-6);  // (8 - 0) / 4
  EXPECT_EQ(v.dims.z, 5);
}

TEST(Dicom, MissingSliceIsReportedAndKeptInPlace) {
  const fs::path dir = fresh_dir("missing");
  // Slice at 6 mm missing from a 2 mm stack.
  const std::vector<SliceSpec> slices = stack({0, 2, 4, 8, 10}, glm::dvec3(5, 6, 7), {1, 0, 0}, {0, 1, 0});
  write_stack(dir, slices, {4, 3, 2, 1, 0});
  WarningCapture wc;
  const Volume v = load_volume(dir.string(), "ct");
  EXPECT_TRUE(wc.has("missing slice")) << wc.all();
  ASSERT_EQ(v.dims.z, 6);
  EXPECT_NEAR(v.index_to_world[2][2], 2.0, 1e-6);
  // Slices after the gap keep their positions and values; the gap holds the minimum.
  expect_near(world(v, {0, 0, 4}), ras_of_lps(slices[3].ipp), 1e-5, "after the gap");
  EXPECT_NEAR(v.value(2, 1, 4), pattern(3, 2, 1) - 1024.0, 1e-9);
  EXPECT_NEAR(v.value(2, 1, 3), pattern(0, 0, 0) - 1024.0, 1e-9);
}

TEST(Dicom, GantryTiltIsReportedAndSheared) {
  const fs::path dir = fresh_dir("tilt");
  // Each slice 2 mm along z and 0.35 mm along y (LPS): a 10-degree tilt.
  const double shift = 2.0 * std::tan(10.0 * 3.14159265358979323846 / 180.0) / 2.0;
  const std::vector<SliceSpec> slices = stack({0, 2, 4, 6}, glm::dvec3(0.0), {1, 0, 0}, {0, 1, 0}, {0, shift, 0});
  write_stack(dir, slices, {0, 1, 2, 3});
  WarningCapture wc;
  const Volume v = load_volume(dir.string(), "ct");
  EXPECT_TRUE(wc.has("gantry tilt of 10.00 degrees")) << wc.all();
  for (int k = 0; k < 4; ++k) expect_near(world(v, {0, 0, k}), ras_of_lps(slices[size_t(k)].ipp), 1e-5, "slice");
}

TEST(Dicom, InconsistentSeriesAreErrors) {
  struct Case {
    std::string name, expect;
    std::function<void(std::vector<SliceSpec>&)> spoil;
  };
  const std::vector<Case> cases = {
      {"sizes", "mixed sizes", [](auto& s) { s[1].rows = 3; s[1].pixels.resize(15); }},
      {"orientation", "mixed orientations", [](auto& s) { s[2].col = {0, 0.995037, 0.0995037}; }},
      {"spacing", "mixed pixel spacings", [](auto& s) { s[1].spacing = {0.9, 0.6}; }},
      {"duplicate", "same position", [](auto& s) { s[2].ipp = s[1].ipp; }},
      {"nan", "not finite", [](auto& s) { s[0].extra[{0x0020, 0x0032}] = {gdcm::VR::DS, "nan\\0\\0"}; }},
      {"malformed", "is not 3 numbers", [](auto& s) { s[0].extra[{0x0020, 0x0032}] = {gdcm::VR::DS, "1\\2"}; }},
      {"offline", "off the line", [](auto& s) { s[1].ipp.x += 3.0; }},
      {"zero spacing", "must be > 0", [](auto& s) { s[0].spacing = {0.0, 0.6}; }},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path dir = fresh_dir("bad_" + std::to_string(&c - cases.data()));
    std::vector<SliceSpec> slices = stack({0, 2, 4}, glm::dvec3(0.0), {1, 0, 0}, {0, 1, 0});
    c.spoil(slices);
    write_stack(dir, slices, {0, 1, 2});
    try {
      load_volume(dir.string(), "x");
      ADD_FAILURE() << "no error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(c.expect), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    }
  }
}

TEST(Dicom, TruncatedSliceIsAnErrorNamingTheFile) {
  const fs::path dir = fresh_dir("truncated");
  write_stack(dir, stack({0, 2, 4}, glm::dvec3(0.0), {1, 0, 0}, {0, 1, 0}), {0, 1, 2});
  fs::path victim;
  for (const auto& e : fs::directory_iterator(dir)) victim = e.path();
  fs::resize_file(victim, fs::file_size(victim) - 9);
  try {
    load_volume(dir.string(), "x");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(victim.filename().string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("claims"), std::string::npos) << e.what();
  }
}

TEST(Dicom, TooLargeRefusedBeforeDecoding) {
  const fs::path dir = fresh_dir("large");
  std::vector<SliceSpec> slices = stack({0, 2, 4}, glm::dvec3(0.0), {1, 0, 0}, {0, 1, 0});
  for (SliceSpec& s : slices) {
    s.rows = s.cols = 64;  // 8 KiB files, a 72 KiB volume
    s.pixels.assign(64 * 64, 5);
  }
  write_stack(dir, slices, {0, 1, 2});
  set_volume_memory_limit(40000);
  try {
    load_volume(dir.string(), "x");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("a 64x64x3 volume needs"), std::string::npos) << e.what();
  }
  set_volume_memory_limit(0);
}

// ---- PET and SUV ---------------------------------------------------------------

namespace {

// A 3-slice PET series with per-slice RescaleSlope and the standard SUV tags.
std::vector<SliceSpec> pet_series() {
  std::vector<SliceSpec> s = stack({0, 3, 6}, glm::dvec3(-10, -20, -30), {1, 0, 0}, {0, 1, 0});
  for (size_t z = 0; z < s.size(); ++z) {
    SliceSpec& p = s[z];
    p.series_uid = "1.2.826.0.1.3680043.2.1125.77.2";
    p.modality = "PT";
    p.slope = 0.5 + 0.25 * double(z);  // per-slice slopes, as PET scanners write
    p.intercept = 0.0;
    p.extra[{0x0054, 0x1001}] = {gdcm::VR::CS, "BQML"};
    p.extra[{0x0028, 0x0051}] = {gdcm::VR::CS, "ATTN\\DECY\\NORM"};
    p.extra[{0x0054, 0x1102}] = {gdcm::VR::CS, "START"};
    p.extra[{0x0010, 0x1030}] = {gdcm::VR::DS, "72.5"};
    p.extra[{0x0008, 0x0021}] = {gdcm::VR::DA, "20240131"};
    p.extra[{0x0008, 0x0031}] = {gdcm::VR::TM, "110000"};
    p.extra[{0x0008, 0x0022}] = {gdcm::VR::DA, "20240131"};
    p.extra[{0x0008, 0x0032}] = {gdcm::VR::TM, "110500"};
    p.radiopharmaceutical[{0x0018, 0x1074}] = "370000000";
    p.radiopharmaceutical[{0x0018, 0x1075}] = "6586.2";
    p.radiopharmaceutical[{0x0018, 0x1072}] = "095930.00";
  }
  return s;
}

Volume load_pet(const std::string& name, const std::vector<SliceSpec>& s) {
  const fs::path dir = fresh_dir(name);
  write_stack(dir, s, {2, 0, 1});
  return load_volume(dir.string(), "pet");
}

// Hand computation: 72.5 kg, 370 MBq injected 09:59:30, scan 11:00:00
// (3630 s), F-18 half-life 6586.2 s.
const double kSuvFactor = 72500.0 / (370e6 * std::pow(2.0, -3630.0 / 6586.2));

}  // namespace

TEST(Dicom, PetSuvFromStandardTagsAndPerSliceSlopes) {
  WarningCapture wc;
  const Volume v = load_pet("pet", pet_series());
  EXPECT_TRUE(g_warnings.empty()) << wc.all();
  EXPECT_EQ(v.modality, Modality::PT);
  EXPECT_EQ(v.units, "Bq/ml");
  EXPECT_NEAR(v.suv_factor / kSuvFactor, 1.0, 1e-12);
  // Bq/ml values with each slice's own slope; float path, 16-bit storage:
  // error at most half a quantisation step.
  const double tol = v.value_scale * 0.5 + 1e-6;
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 5; ++i) ASSERT_NEAR(v.value(i, j, k), pattern(k, i, j) * (0.5 + 0.25 * k), tol);
}

TEST(Dicom, PetSuvVariants) {
  {  // Injection as DateTime on the previous evening; scan after midnight.
    std::vector<SliceSpec> s = pet_series();
    for (SliceSpec& p : s) {
      p.radiopharmaceutical.erase({0x0018, 0x1072});
      p.radiopharmaceutical[{0x0018, 0x1078}] = "20240130235930";
      p.extra[{0x0008, 0x0021}] = {gdcm::VR::DA, "20240131"};
      p.extra[{0x0008, 0x0031}] = {gdcm::VR::TM, "000100"};
      p.extra[{0x0008, 0x0032}] = {gdcm::VR::TM, "000200"};
    }
    const Volume v = load_pet("pet_dt", s);
    EXPECT_NEAR(v.suv_factor / (72500.0 / (370e6 * std::pow(2.0, -90.0 / 6586.2))), 1.0, 1e-12);
  }
  {  // The series re-processed later: the earliest acquisition time is the scan start.
    std::vector<SliceSpec> s = pet_series();
    for (SliceSpec& p : s) p.extra[{0x0008, 0x0031}] = {gdcm::VR::TM, "150000"};
    s[1].extra[{0x0008, 0x0032}] = {gdcm::VR::TM, "105930"};  // 3600 s after injection
    const Volume v = load_pet("pet_reproc", s);
    EXPECT_NEAR(v.suv_factor / (72500.0 / (370e6 * std::pow(2.0, -3600.0 / 6586.2))), 1.0, 1e-12);
  }
  {  // ADMIN: already decayed to the injection.
    std::vector<SliceSpec> s = pet_series();
    for (SliceSpec& p : s) p.extra[{0x0054, 0x1102}] = {gdcm::VR::CS, "ADMIN"};
    EXPECT_NEAR(load_pet("pet_admin", s).suv_factor, 72500.0 / 370e6, 1e-15);
  }
  struct Missing {
    std::string expect;
    std::function<void(SliceSpec&)> spoil;
  };
  const std::vector<Missing> missing = {
      {"PatientWeight (0010,1030) missing", [](SliceSpec& p) { p.extra.erase({0x0010, 0x1030}); }},
      {"Units (0054,1001) is 'CNTS'", [](SliceSpec& p) { p.extra[{0x0054, 0x1001}] = {gdcm::VR::CS, "CNTS"}; }},
      {"lacks DECY", [](SliceSpec& p) { p.extra[{0x0028, 0x0051}] = {gdcm::VR::CS, "ATTN"}; }},
      {"ActualFrameDuration (0018,1242) missing",
       [](SliceSpec& p) { p.extra[{0x0054, 0x1102}] = {gdcm::VR::CS, "NONE"}; }},
      {"DecayCorrection (0054,1102) is 'FOO'",
       [](SliceSpec& p) { p.extra[{0x0054, 0x1102}] = {gdcm::VR::CS, "FOO"}; }},
      {"RadionuclideTotalDose (0018,1074) missing", [](SliceSpec& p) { p.radiopharmaceutical.erase({0x0018, 0x1074}); }},
      {"RadionuclideHalfLife (0018,1075) missing", [](SliceSpec& p) { p.radiopharmaceutical.erase({0x0018, 0x1075}); }},
      {"RadiopharmaceuticalStartTime (0018,1072)", [](SliceSpec& p) { p.radiopharmaceutical.erase({0x0018, 0x1072}); }},
  };
  for (const Missing& m : missing) {
    SCOPED_TRACE(m.expect);
    std::vector<SliceSpec> s = pet_series();
    for (SliceSpec& p : s) m.spoil(p);
    WarningCapture wc;
    const Volume v = load_pet("pet_missing", s);
    EXPECT_EQ(v.suv_factor, 0.0);
    // The reason travels with the volume and is said once, in the unit note
    // of the command that shows it; loading itself warns of nothing.
    EXPECT_TRUE(g_warnings.empty()) << wc.all();
    EXPECT_NE(v.suv_problem.find(m.expect), std::string::npos) << v.suv_problem;
  }
}

TEST(Suv, DicomDatesAndTimes) {
  EXPECT_NEAR(*dicom_date_seconds("19700102"), 86400.0, 0);
  EXPECT_NEAR(*dicom_date_seconds("2000.03.01") - *dicom_date_seconds("20000228"), 2 * 86400.0, 0);  // leap year
  EXPECT_NEAR(*dicom_time_seconds("102030.25"), 10 * 3600 + 20 * 60 + 30.25, 1e-9);
  EXPECT_NEAR(*dicom_time_seconds("10:20:30"), 10 * 3600 + 20 * 60 + 30, 1e-9);
  EXPECT_NEAR(*dicom_time_seconds("1020"), 10 * 3600 + 20 * 60, 1e-9);
  EXPECT_NEAR(*dicom_datetime_seconds("19700101000010.5+0100"), 10.5, 1e-9);
  EXPECT_FALSE(dicom_time_seconds("2560"));
  EXPECT_FALSE(dicom_date_seconds("20241301"));
  EXPECT_FALSE(dicom_datetime_seconds("2024x"));
}

// ---- the codestream's own header (host/io/dicom/codestream.h) ------------------------
// Headers written here byte by byte from the standards' tables, so a wrong
// offset in the reader cannot agree with them by construction.

std::string be16(uint32_t v) { return {char(v >> 8), char(v & 0xff)}; }
std::string be32(uint32_t v) { return be16(v >> 16) + be16(v & 0xffff); }

// SOC, then SIZ (T.800 A.5.1) with `comps` components of precision `prec`
// and subsampling dx x dy, image area (x0,y0)-(x1,y1), then EOC.
std::string j2k(uint32_t x1, uint32_t y1, uint32_t x0, uint32_t y0, int comps, int prec, int dx = 1, int dy = 1) {
  std::string s = be16(0xff4f) + be16(0xff51) + be16(38 + 3 * comps) + be16(0) + be32(x1) + be32(y1) + be32(x0) +
                  be32(y0) + be32(x1) + be32(y1) + be32(0) + be32(0) + be16(comps);
  for (int c = 0; c < comps; ++c) s += std::string{char(prec - 1), char(dx), char(dy)};
  return s + be16(0xffd9);
}

std::string box(const std::string& type, const std::string& body) { return be32(uint32_t(8 + body.size())) + type + body; }

TEST(Codestream, Jpeg2000SizeIsTheComponentsGridArea) {
  const dicom::CodestreamImage a = dicom::jpeg2000_image(j2k(300, 200, 44, 0, 1, 12));
  EXPECT_EQ(a.columns, 256);  // x1 - x0
  EXPECT_EQ(a.rows, 200);
  EXPECT_EQ(a.components, 1);
  EXPECT_EQ(a.precision, 12);
  EXPECT_EQ(a.sample_bytes, 2);
  // Subsampled by 2: ceil(301 / 2) - ceil(0 / 2) = 151 columns.
  EXPECT_EQ(dicom::jpeg2000_image(j2k(301, 8, 0, 0, 1, 8, 2, 1)).columns, 151);
  EXPECT_EQ(dicom::jpeg2000_image(j2k(16, 16, 0, 0, 3, 8)).components, 3);
  EXPECT_EQ(dicom::jpeg2000_image(j2k(16, 16, 0, 0, 1, 20)).sample_bytes, 4);
  EXPECT_NE(error_of([] { dicom::jpeg2000_image(j2k(16, 16, 16, 0, 1, 8)); }).find("empty image area"), std::string::npos);
  EXPECT_NE(error_of([] { dicom::jpeg2000_image("\xff\x4f\xff\x52"); }).find("SOC and SIZ"), std::string::npos);
  EXPECT_NE(error_of([] { dicom::jpeg2000_image(j2k(16, 16, 0, 0, 1, 8).substr(0, 30)); }).find("truncated"),
            std::string::npos);
}

TEST(Codestream, Jp2FileIsReadToItsCodestreamAndAPaletteIsRefused) {
  const std::string sig("\x00\x00\x00\x0cjP  \x0d\x0a\x87\x0a", 12);
  const std::string ftyp = box("ftyp", "jp2 " + be32(0) + "jp2 ");
  const std::string ihdr = box("ihdr", be32(99) + be32(99) + be16(1) + std::string("\x07\x07\x00\x00", 4));
  const std::string file = sig + ftyp + box("jp2h", ihdr) + box("jp2c", j2k(40, 30, 0, 0, 1, 8));
  const dicom::CodestreamImage im = dicom::jpeg2000_image(file);
  EXPECT_EQ(im.columns, 40);  // the codestream's, which the decoder uses, not ihdr's 99
  EXPECT_EQ(im.rows, 30);
  const std::string pclr = box("pclr", be16(2) + std::string("\x03\x07\x07\x07", 4) + std::string(6, '\0'));
  EXPECT_NE(error_of([&] { dicom::jpeg2000_image(sig + ftyp + box("jp2h", ihdr + pclr) + box("jp2c", j2k(4, 4, 0, 0, 1, 8))); })
                .find("palette"),
            std::string::npos);
  EXPECT_NE(error_of([&] { dicom::jpeg2000_image(sig + ftyp); }).find("no codestream box"), std::string::npos);
}

TEST(Codestream, HeaderMustAgreeWithTheDicomHeader) {
  using dicom::Codec;
  EXPECT_EQ(error_of([] { dicom::check_codestream(Codec::Jpeg2000, j2k(64, 32, 0, 0, 1, 16), 64, 32, 16); }),
            "(no error)");
  EXPECT_NE(error_of([] { dicom::check_codestream(Codec::Jpeg2000, j2k(64, 64, 0, 0, 1, 16), 8, 8, 16); })
                .find("holds 64x64"),
            std::string::npos);
  EXPECT_NE(error_of([] { dicom::check_codestream(Codec::Jpeg2000, j2k(8, 8, 0, 0, 1, 16), 8, 8, 8); })
                .find("8 bits allocated"),
            std::string::npos);
  EXPECT_NE(error_of([] { dicom::check_codestream(Codec::Jpeg2000, j2k(8, 8, 0, 0, 3, 8), 8, 8, 8); })
                .find("3 component(s)"),
            std::string::npos);
  // GDCM cuts the codestream at its last D9 byte and asserts there is one.
  const std::string no_eoc = j2k(8, 8, 0, 0, 1, 8).substr(0, 4 + 41);
  EXPECT_NE(error_of([&] { dicom::check_codestream(Codec::Jpeg2000, no_eoc, 8, 8, 8); }).find("end-of-codestream"),
            std::string::npos);
}

TEST(Codestream, JpegAndJpegLsFrameHeaders) {
  // SOI, APP0 (skipped), fill bytes, then SOF1 (T.81 B.2.2): P, Y, X, Nf.
  const std::string app0 = be16(0xffe0) + be16(7) + std::string("JFIF\0", 5);
  const std::string sof1 = be16(0xffc1) + be16(11) + std::string(1, char(12)) + be16(480) + be16(640) +
                           std::string(1, char(1)) + std::string("\x01\x11\x00", 3);
  const std::string jpeg = be16(0xffd8) + app0 + "\xff\xff" + sof1 + be16(0xffda);
  const dicom::CodestreamImage im = dicom::jpeg_image(jpeg);
  EXPECT_EQ(im.columns, 640);
  EXPECT_EQ(im.rows, 480);
  EXPECT_EQ(im.precision, 12);
  EXPECT_EQ(im.sample_bytes, 2);
  EXPECT_NE(error_of([&] { dicom::jpeg_image(be16(0xffd8) + be16(0xffda)); }).find("no frame header"), std::string::npos);
  EXPECT_NE(error_of([&] { dicom::jpeg_image(be16(0xffd8) + be16(0xffe0) + be16(200)); }).find("runs past"),
            std::string::npos);
  // JPEG-LS's SOF55 (T.87 C.2.2) has the same layout; SOF0 is not a JPEG-LS frame.
  const std::string sof55 = be16(0xfff7) + be16(11) + std::string(1, char(8)) + be16(2) + be16(3) +
                            std::string(1, char(1)) + std::string("\x01\x11\x00", 3);
  const dicom::CodestreamImage ls = dicom::jpeg_ls_image(be16(0xffd8) + sof55);
  EXPECT_EQ(ls.columns, 3);
  EXPECT_EQ(ls.rows, 2);
  EXPECT_EQ(ls.sample_bytes, 1);
  EXPECT_NE(error_of([&] { dicom::jpeg_ls_image(jpeg); }).find("no frame header"), std::string::npos);
}

TEST(Codestream, RleSegmentsMustDecodeToOneBytePerPixel) {
  auto le32 = [](uint32_t v) { return std::string{char(v), char(v >> 8), char(v >> 16), char(v >> 24)}; };
  // Two segments of a 4x2 16-bit image: a run of 8 (-7 = 0xf9) and 8 literals.
  std::string header = le32(2) + le32(64) + le32(66);
  header.resize(64, '\0');
  const std::string rle = header + "\xf9\x05" + "\x07" + "ABCDEFGH";
  using dicom::Codec;
  EXPECT_EQ(error_of([&] { dicom::check_codestream(Codec::Rle, rle, 4, 2, 16); }), "(no error)");
  EXPECT_NE(error_of([&] { dicom::check_codestream(Codec::Rle, rle, 2, 2, 16); }).find("holds more"), std::string::npos);
  EXPECT_NE(error_of([&] { dicom::check_codestream(Codec::Rle, rle, 4, 4, 16); }).find("holds fewer"), std::string::npos);
  EXPECT_NE(error_of([&] { dicom::check_codestream(Codec::Rle, rle, 4, 2, 8); }).find("2 segments"), std::string::npos);
  std::string outside = le32(1) + le32(500);
  outside.resize(70, '\0');
  EXPECT_NE(error_of([&] { dicom::rle_image(outside); }).find("starts at byte 500"), std::string::npos);
}

// ---- the committed hostile corpus ------------------------------------------------

TEST(Hostile, EveryCorpusFileGivesOneClearError) {
  const char* src = std::getenv("CLOSEUP_SOURCE_DIR");
  const fs::path root = fs::path(src ? src : ".") / "tests/data/hostile";
  std::ifstream manifest(root / "expected.txt");
  ASSERT_TRUE(manifest) << (root / "expected.txt");
  std::string line;
  int checked = 0;
  set_volume_memory_limit(size_t(256) << 20);
  WarningCapture wc;
  while (std::getline(manifest, line)) {
    if (line.empty() || line[0] == '#') continue;
    const size_t tab = line.find('\t');
    ASSERT_NE(tab, std::string::npos) << line;
    const std::string name = line.substr(0, tab), expect = line.substr(tab + 1);
    const fs::path p = root / name;
    ASSERT_TRUE(fs::exists(p)) << p;
    const bool transform = p.extension() == ".tfm" || name.find("transform") != std::string::npos;
    try {
      if (transform) load_transform(p.string());
      else load_volume(p.string(), "hostile");
      ADD_FAILURE() << name << ": no error";
    } catch (const Error& e) {
      const std::string w = e.what();
      EXPECT_NE(w.find(expect), std::string::npos) << name << ": expected '" << expect << "' in: " << w;
      EXPECT_EQ(w.find('\n'), std::string::npos) << name;
    }
    ++checked;
  }
  set_volume_memory_limit(0);
  EXPECT_GE(checked, 20);
}
