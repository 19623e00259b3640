// load_volume's choice of loader by path, and the host memory check.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cstring>
#include <filesystem>
#include <functional>
#include <fstream>
#include <string>

#include "host/core/error.h"
#include "host/io/volume_io.h"
#include "tests/error_of.h"

namespace fs = std::filesystem;
using namespace closeup;

TEST(VolumeIo, MissingPathAndUnknownFormat) {
  EXPECT_EQ(error_of([] { load_volume("/no/such/thing.nii.gz", "x"); }),
            "/no/such/thing.nii.gz: no such file or directory");
  EXPECT_EQ(error_of([] { load_volume("/no/such/dir#1.2.3", "x"); }), "/no/such/dir#1.2.3: no such file or directory");
  const fs::path p = fs::temp_directory_path() / ("closeup_volume_io_" + std::to_string(::getpid()) + ".xyz");
  std::ofstream(p) << "hello";
  EXPECT_NE(error_of([&] { load_volume(p.string(), "x"); }).find("unknown volume format"), std::string::npos);
  fs::remove(p);
}

TEST(VolumeIo, DispatchesDicomFolderAndNrrd) {
  const std::string ct = "/usr/lib/python3/dist-packages/pydicom/data/test_files/dicomdirtests/98892001/CT5N";
  ASSERT_TRUE(fs::is_directory(ct)) << "install python3-pydicom (scripts/setup.sh)";
  const Volume v = load_volume(ct, "ct", Modality::Other);
  EXPECT_EQ(v.dims, glm::ivec3(16, 16, 5));
  EXPECT_EQ(v.modality, Modality::Other);  // the override wins
  const std::string nhdr = "/usr/share/doc/insighttoolkit5-examples/examples/Data/BrainProtonDensitySliceBorder20.nhdr";
  ASSERT_TRUE(fs::exists(nhdr)) << "install insighttoolkit5-examples (scripts/setup.sh)";
  EXPECT_EQ(load_volume(nhdr, "pd", Modality::MR).modality, Modality::MR);
}

// Colin27 (mricron-data) through load_nifti, against the sform read here
// straight from the gzip'd NIfTI-1 header.
TEST(VolumeIo, RealNiftiGeometryMatchesItsHeader) {
  const std::string path = "/usr/share/mricron/templates/ch2.nii.gz";
  ASSERT_TRUE(fs::exists(path)) << "install mricron-data (scripts/setup.sh)";
  gzFile f = gzopen(path.c_str(), "rb");
  ASSERT_NE(f, nullptr);
  char hdr[348];
  ASSERT_EQ(gzread(f, hdr, sizeof hdr), int(sizeof hdr));
  gzclose(f);
  int16_t dim[8], sform_code;
  float srow[3][4];
  std::memcpy(dim, hdr + 40, sizeof dim);
  std::memcpy(&sform_code, hdr + 254, 2);
  std::memcpy(srow, hdr + 280, sizeof srow);
  ASSERT_GT(sform_code, 0);

  const Volume v = load_volume(path, "colin");
  EXPECT_EQ(v.dims, glm::ivec3(dim[1], dim[2], dim[3]));
  EXPECT_EQ(v.dims, glm::ivec3(181, 217, 181));
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) EXPECT_NEAR(v.index_to_world[c][r], srow[r][c], 1e-5) << r << "," << c;
}

TEST(VolumeIo, MemoryCheckSaysHowMuch) {
  set_volume_memory_limit(size_t(1) << 30);
  EXPECT_NO_THROW(check_volume_memory("v", {512, 512, 300}, 2.0));  // 300 MiB
  const std::string e = error_of([] { check_volume_memory("big.nrrd", {1024, 1024, 1024}, 4.0); });
  EXPECT_EQ(e, "big.nrrd: a 1024x1024x1024 volume needs 6.0 GiB of memory, more than the limit of 1.0 GiB");
  EXPECT_NE(error_of([] { check_volume_memory("v", {0, 5, 5}, 1.0); }).find(">= 1"), std::string::npos);
  set_volume_memory_limit(0);
  EXPECT_GT(volume_memory_limit(), size_t(1) << 28);  // 3/4 of physical memory
}
