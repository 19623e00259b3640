// A PET re-expressed in SUV (host/io/suv.h express_in_suv): every value is
// the Bq/ml value times the SUV factor, exactly as the double arithmetic
// gives it (only the scale and offset change); other volumes are left as
// they are; a NIfTI written from the SUV volume reads back in SUV.
#include <gtest/gtest.h>

#include <filesystem>
#include <vector>

#include <unistd.h>

#include "host/io/nifti_io.h"
#include "host/io/suv.h"

namespace closeup {
namespace {

namespace fs = std::filesystem;

Volume pet_bqml(double factor) {
  std::vector<float> raw(4 * 3 * 2);
  for (size_t i = 0; i < raw.size(); ++i) raw[i] = 1000.0f + 250.5f * float(i);
  Volume v = make_volume("pet", Modality::PT, {4, 3, 2}, glm::dmat4(2.0), raw.data());
  v.units = "Bq/ml";
  v.suv_factor = factor;
  return v;
}

}  // namespace

TEST(Suv, ExpressInSuvScalesEveryValue) {
  const double f = 72500.0 / 2.5e8;
  const Volume before = pet_bqml(f);
  Volume v = before;
  ASSERT_TRUE(express_in_suv(v));
  EXPECT_EQ(v.units, "SUVbw");
  EXPECT_EQ(v.suv_factor, 1.0);
  EXPECT_EQ(v.stored, before.stored);  // the device data and bricks stay
  for (size_t i = 0; i < v.voxel_count(); ++i) EXPECT_NEAR(v.value(i), before.value(i) * f, 1e-12 * before.value(i));
  EXPECT_EQ(value_units(v), "SUVbw");
  // Once is enough: a second call changes nothing.
  const Volume once = v;
  EXPECT_FALSE(express_in_suv(v));
  EXPECT_EQ(v.value_scale, once.value_scale);
  // No factor, or not a PET: left alone.
  Volume none = pet_bqml(0.0);
  EXPECT_FALSE(express_in_suv(none));
  EXPECT_EQ(none.units, "Bq/ml");
  EXPECT_EQ(value_units(none), "Bq/ml");
  Volume ct = pet_bqml(f);
  ct.modality = Modality::CT;
  EXPECT_FALSE(express_in_suv(ct));
  EXPECT_EQ(ct.value_scale, before.value_scale);
}

TEST(Suv, NiftiOfAnSuvVolumeReadsBackInSuv) {
  Volume v = pet_bqml(72500.0 / 2.5e8);
  ASSERT_TRUE(express_in_suv(v));
  const fs::path p = fs::path(::testing::TempDir()) / ("suv_test_" + std::to_string(::getpid()) + ".nii");
  save_nifti(v, p.string());
  Volume back = load_nifti(p.string(), "pet");
  fs::remove(p);
  EXPECT_EQ(back.modality, Modality::PT);
  EXPECT_EQ(back.units, "SUVbw");
  EXPECT_EQ(back.suv_factor, 1.0);
  EXPECT_FALSE(express_in_suv(back));  // already SUV: not scaled twice
  for (size_t i = 0; i < v.voxel_count(); ++i) EXPECT_NEAR(back.value(i), v.value(i), 1e-6 * v.value(i));
}

}  // namespace closeup
