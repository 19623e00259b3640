// The phantom's MRI is written misregistered, with the ITK transform that
// registers it; loaded with the transform it lines up with the CT again.
#include <gtest/gtest.h>

#include <filesystem>

#include "host/phantom/demo_scene.h"
#include "host/frame/frame.h"
#include "host/phantom/phantom.h"
#include "host/scene/session.h"
#include "host/io/transform_io.h"
#include "host/io/volume_io.h"

namespace closeup {
namespace {

namespace fs = std::filesystem;

double mr_at(const Volume& mr, glm::dvec3 world) {
  return mr.sample_index(glm::dvec3(mr.world_to_voxel() * glm::dvec4(world, 1.0)));
}

TEST(Registration, PhantomMriLinesUpThroughItsTransform) {
  const Phantom ph = make_phantom(0.25);
  const fs::path dir = fs::path(testing::TempDir()) / "registration";
  const PhantomFiles f = write_phantom_files(ph, dir.string(), false);
  Volume mr = load_volume(f.mr, "MR");
  // Off by the misregistration as stored...
  const glm::dvec3 probe = phantom_organ_center_mm("liver");
  const glm::dmat4 mis = phantom_mr_misregistration();
  EXPECT_NEAR(mr_at(mr, glm::dvec3(mis * glm::dvec4(probe, 1.0))), mr_at(ph.mr, probe), 1e-6);
  // ...and lined up once the transform file is applied.
  mr.registration = load_transform(f.mr_transform);
  const glm::dmat4 residual = mr.registration * mis;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) EXPECT_NEAR(residual[c][r], c == r ? 1.0 : 0.0, 1e-9);
  int compared = 0;
  for (const char* organ : {"liver", "bladder", "kidney_left", "spleen", "vertebra"}) {
    const glm::dvec3 w = phantom_organ_center_mm(organ);
    const glm::dvec3 idx(ph.mr.world_to_voxel() * glm::dvec4(w, 1.0));
    if (glm::any(glm::lessThan(idx, glm::dvec3(0))) || glm::any(glm::greaterThan(idx, glm::dvec3(ph.mr.dims - 1))))
      continue;  // outside the MRI's field of view
    EXPECT_NEAR(mr_at(mr, w), mr_at(ph.mr, w), 1e-6 * (ph.mr.max_value() - ph.mr.min_value())) << organ;
    ++compared;
  }
  EXPECT_GE(compared, 3);
}

// A session volume's "transform" key is read, written back relative to the
// session, and applied when the scene's volumes load.
TEST(Registration, SessionTransformKeyRoundTripsAndApplies) {
  const Phantom ph = make_phantom(0.25);
  const fs::path dir = fs::path(testing::TempDir()) / "registration_session";
  const PhantomFiles f = write_phantom_files(ph, dir.string(), false);
  Scene s = figure1_scene(ph, f);
  s.closeups.clear();
  s.overview.reference = "MR";
  const std::string path = (dir / "s.json").string();
  save_session(s, path);
  const Scene back = load_session(path);
  ASSERT_EQ(back.volumes.size(), 3u);
  EXPECT_EQ(back.volumes[2].transform, "mr_to_ct.tfm");
  EXPECT_EQ(fs::path(back.volumes[2].resolved_transform), fs::path(f.mr_transform));
  const SceneVolumes vols = load_scene_volumes(back);
  const Volume* mr = vols.get(back, "MR");
  ASSERT_NE(mr, nullptr);
  const glm::dvec3 w = phantom_organ_center_mm("liver");
  EXPECT_NEAR(mr_at(*mr, w), mr_at(ph.mr, w), 1e-6 * (ph.mr.max_value() - ph.mr.min_value()));
}

}  // namespace
}  // namespace closeup
