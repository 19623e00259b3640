// The scene's volumes load on several threads at once: each comes out as a
// load of its own file alone would give it, every one is announced once to
// the caller's `loaded`, and an error is the first failing volume's in the
// scene's order, whichever thread failed first.
#include <gtest/gtest.h>

#include <filesystem>
#include <mutex>
#include <set>

#include "host/frame/scene_volumes.h"
#include "host/io/suv.h"
#include "host/io/transform_io.h"
#include "host/io/volume_io.h"
#include "host/phantom/demo_scene.h"
#include "host/phantom/phantom.h"
#include "tests/error_of.h"

namespace closeup {
namespace {

namespace fs = std::filesystem;

struct Files {
  Phantom phantom = make_phantom(0.25);
  PhantomFiles files;
  Files() { files = write_phantom_files(phantom, (fs::path(testing::TempDir()) / "scene_volumes").string(), false); }
};
const Files& files() {
  static const Files f;
  return f;
}

TEST(SceneVolumes, LoadedTogetherAsEachAlone) {
  const Files& f = files();
  const Scene s = figure1_scene(f.phantom, f.files);
  std::mutex m;
  std::multiset<std::string> announced;
  const SceneVolumes vols = load_scene_volumes(s, [&](const Volume& v) {
    std::lock_guard<std::mutex> lock(m);
    announced.insert(v.name);
  });
  ASSERT_EQ(s.volumes.size(), 3u);
  EXPECT_EQ(announced, (std::multiset<std::string>{"CT", "MR", "PET"}));
  for (const VolumeStyle& st : s.volumes) {
    Volume alone = load_volume(st.resolved_path.empty() ? st.path : st.resolved_path, st.name, st.modality);
    alone.modality = st.modality;
    express_in_suv(alone, parse_suv_choice(s.suv, "suv"));
    if (!st.transform.empty())
      alone.registration = load_transform(st.resolved_transform.empty() ? st.transform : st.resolved_transform);
    const Volume* v = vols.get(s, st.name);
    ASSERT_NE(v, nullptr) << st.name;
    EXPECT_EQ(v->dims, alone.dims) << st.name;
    EXPECT_EQ(v->stored, alone.stored) << st.name;
    EXPECT_EQ(v->value_scale, alone.value_scale) << st.name;
    EXPECT_EQ(v->value_offset, alone.value_offset) << st.name;
    EXPECT_EQ(v->bricks.min, alone.bricks.min) << st.name;
    EXPECT_EQ(v->bricks.max, alone.bricks.max) << st.name;
    EXPECT_EQ(v->registration, alone.registration) << st.name;
  }
}

TEST(SceneVolumes, TheFirstFailingVolumeInSceneOrderIsReported) {
  const Files& f = files();
  Scene s = figure1_scene(f.phantom, f.files);
  const fs::path dir = fs::path(testing::TempDir()) / "scene_volumes";
  // The CT (first) loads; the PET and the MR (later, on other threads) do not.
  auto missing = [&](size_t i, const char* file) { s.volumes[i].path = s.volumes[i].resolved_path = (dir / file).string(); };
  missing(1, "missing_pet.nii");
  missing(2, "missing_mr.nii");
  for (int i = 0; i < 3; ++i) {
    const std::string e = error_of([&] { load_scene_volumes(s); });
    EXPECT_NE(e.find("missing_pet.nii"), std::string::npos) << e;
    EXPECT_EQ(e.find("missing_mr.nii"), std::string::npos) << e;
  }
  // The first volume failing is reported over the others' failures too.
  missing(0, "missing_ct.nii");
  const std::string e = error_of([&] { load_scene_volumes(s); });
  EXPECT_NE(e.find("missing_ct.nii"), std::string::npos) << e;
}

}  // namespace
}  // namespace closeup
