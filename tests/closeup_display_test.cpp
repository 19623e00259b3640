// Each closeup's own display (Closeup::display): a closeup
// that overrides a volume's window or LUT looks exactly as the same closeup
// does when the volume itself is shown that way, and the other closeups are
// not touched; the overview's default window comes from its MIP's values.
// Kernels on PoCL.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "host/frame/frame.h"
#include "host/frame/scene_volumes.h"
#include "host/phantom/phantom.h"
#include "host/scene/window_preset.h"
#include "tests/test_device.h"

namespace closeup {
namespace {

constexpr int kW = 192, kH = 96;

struct CtScene {
  Phantom ph = make_phantom(0.25);
  Scene scene;
  SceneVolumes vols;
  CtScene() {
    VolumeStyle ct;
    ct.name = "CT";
    ct.modality = Modality::CT;
    fill_style_defaults(ct);
    scene.volumes = {ct};
    scene.image = {kW, kH};
    scene.overview.reference = "CT";
    vols.by_index.push_back(std::make_unique<Volume>(ph.ct));
    glm::dvec3 chest{0.0};
    for (const Lesion& l : ph.lesions)
      if (l.name == "chest") chest = l.center_mm;
    // Four closeups in a row at fixed screen domains (no layout): 2D slices
    // at 0 and 1, 3D MIPs at 2 and 3, all of the chest.
    for (int i = 0; i < 4; ++i) {
      Closeup c;
      c.kind = i < 2 ? CloseupKind::Slice2D : CloseupKind::Volume3D;
      c.volumes = {"CT"};
      c.style2d = Style2D::Slice;
      c.style3d = Style3D::Mip;
      c.center_mm = chest;
      c.size_mm = 120;
      c.rotation = overview_rotation(scene.overview);
      c.center_px = glm::dvec2(24 + 48 * i, 48);
      if (i < 2) c.size_px = glm::dvec2(44, 44);
      else c.radius_px = 22;
      scene.closeups.push_back(c);
    }
  }
};

std::vector<glm::vec4> closeup_colours(FrameRenderer& fr, const Scene& s, const SceneVolumes& v,
                                       std::vector<int>& ids) {
  FrameOptions o;
  o.run_layout = false;
  const Frame f = fr.render(s, v, o);
  ids = f.ids;
  return fr.closeup_rgba();
}

// Largest colour difference over the pixels of closeup `id`, and how many.
double max_diff(const std::vector<glm::vec4>& a, const std::vector<glm::vec4>& b, const std::vector<int>& ids,
                int id, int& pixels) {
  double d = 0;
  pixels = 0;
  for (size_t i = 0; i < ids.size(); ++i)
    if (ids[i] == id) {
      ++pixels;
      for (int c = 0; c < 3; ++c) d = std::max(d, double(std::abs(a[i][c] - b[i][c])));
    }
  return d;
}

double mean_diff(const std::vector<glm::vec4>& a, const std::vector<int>& ids, int id_a, int id_b) {
  // The closeups have the same size and content: compare pixel by pixel at
  // the same offset inside each (48 px apart).
  double sum = 0;
  int n = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x + 48 < kW; ++x) {
      const size_t i = size_t(y) * kW + x, j = i + 48;
      if (ids[i] != id_a || ids[j] != id_b) continue;
      sum += std::abs(a[i].x - a[j].x);
      ++n;
    }
  return n ? sum / n : 0.0;
}

}  // namespace

TEST(CloseupDisplay, OverrideLooksLikeTheVolumeShownThatWay) {
  ClContext& cl = test_context();
  CtScene cs;
  const WindowPreset& lung = window_preset("lung", Modality::CT);
  const WindowPreset& bone = window_preset("bone", Modality::CT);
  Scene own = cs.scene;
  own.closeups[0].display["CT"].window = lung.range;
  own.closeups[1].display["CT"].window = bone.range;
  own.closeups[3].display["CT"].window = bone.range;
  own.closeups[3].display["CT"].lut = Lut::Rainbow;

  FrameRenderer fr(cl);
  std::vector<int> ids;
  const std::vector<glm::vec4> mixed = closeup_colours(fr, own, cs.vols, ids);
  // The same closeups with the CT itself shown in lung, bone, bone + rainbow.
  auto shown_as = [&](glm::dvec2 window, Lut lut) {
    Scene s = cs.scene;
    s.volumes[0].window = window;
    s.volumes[0].lut = lut;
    std::vector<int> unused;
    return closeup_colours(fr, s, cs.vols, unused);
  };
  const std::vector<glm::vec4> as_lung = shown_as(lung.range, Lut::Gray);
  const std::vector<glm::vec4> as_bone = shown_as(bone.range, Lut::Gray);
  const std::vector<glm::vec4> as_bone_rainbow = shown_as(bone.range, Lut::Rainbow);
  const std::vector<glm::vec4> plain = closeup_colours(fr, cs.scene, cs.vols, ids);

  int n = 0;
  EXPECT_LT(max_diff(mixed, as_lung, ids, 0, n), 1e-6);
  EXPECT_GT(n, 1000);
  EXPECT_LT(max_diff(mixed, as_bone, ids, 1, n), 1e-6);
  EXPECT_LT(max_diff(mixed, plain, ids, 2, n), 1e-6);  // no display of its own: the volume's
  EXPECT_GT(n, 1000);
  EXPECT_LT(max_diff(mixed, as_bone_rainbow, ids, 3, n), 1e-6);
  // Lung and bone windows side by side look different (the chest: lung
  // parenchyma grey in one, black in the other).
  EXPECT_GT(mean_diff(mixed, ids, 0, 1), 0.05);
  // And the override changed closeup 3 (rainbow is not grey).
  EXPECT_GT(max_diff(mixed, plain, ids, 3, n), 0.1);
}

// The overview window, where none is given, comes from the MIP's own values:
// a 10^3 volume whose value rises along y has, seen from the front (rays
// along -y), the MIP i + 10 k + 9 (the y = 9 slice): 100 values 9 .. 108,
// whose 1st and 99.5th percentiles are 9 and 108.
TEST(CloseupDisplay, OverviewWindowFromTheMip) {
  std::vector<uint16_t> raw(1000);
  for (int k = 0; k < 10; ++k)
    for (int j = 0; j < 10; ++j)
      for (int i = 0; i < 10; ++i) raw[size_t((k * 10 + j) * 10 + i)] = uint16_t(i + 10 * k + j);
  SceneVolumes vols;
  vols.by_index.push_back(
      std::make_unique<Volume>(make_volume("MR", Modality::MR, {10, 10, 10}, glm::dmat4(1.0), raw.data())));
  Scene s;
  VolumeStyle mr;
  mr.name = "MR";
  mr.modality = Modality::MR;
  fill_style_defaults(mr);
  s.volumes = {mr};
  s.overview.reference = "MR";
  const ShownVolume shown = shown_volume(s.volumes[0], *vols.by_index[0]);
  const glm::dvec2 w = overview_window(s, vols, shown, glm::dvec3(0, -1, 0));
  EXPECT_NEAR(w.x, 9.0, 1e-9);
  EXPECT_NEAR(w.y, 108.0, 1e-9);
  // The volume's own histogram window (1st to 99.5th percentile of all
  // voxels) would start far lower: the MIP's is not that one.
  EXPECT_LT(shown.window.x, 5.0);
  // From above (rays along -z) the MIP is i + j + 90: 90 .. 108.
  const glm::dvec2 top = overview_window(s, vols, shown, glm::dvec3(0, 0, -1));
  EXPECT_NEAR(top.x, 90.0, 1e-9);
  EXPECT_NEAR(top.y, 108.0, 1e-9);
  // A window given wins; a PET keeps its fixed scale unless asked for auto.
  s.overview.window = glm::dvec2(1, 2);
  EXPECT_EQ(overview_window(s, vols, shown, glm::dvec3(0, -1, 0)), glm::dvec2(1, 2));
  s.overview.window.reset();
  ShownVolume pet = shown;
  pet.modality = Modality::PT;
  pet.window = {0, 7};
  EXPECT_EQ(overview_window(s, vols, pet, glm::dvec3(0, -1, 0)), glm::dvec2(0, 7));
  s.overview.window_preset = kAutoWindow;
  EXPECT_NEAR(overview_window(s, vols, pet, glm::dvec3(0, -1, 0)).y, 108.0, 1e-9);
}

// "auto" in a closeup takes the window from the voxels its domain holds: a
// 21^3 volume whose value is its x index, a 2D axial closeup 8 mm wide about
// (10, 10, 10) holds x = 6 .. 14 (81 voxels, 9 of each), so its 1st and
// 99.5th percentiles are 6 and 14; closeups without a display of their own
// keep the volume's style.
TEST(CloseupDisplay, AutoWindowFromTheCloseupsRegion) {
  std::vector<uint16_t> raw(21 * 21 * 21);
  for (size_t n = 0; n < raw.size(); ++n) raw[n] = uint16_t(n % 21);
  SceneVolumes vols;
  vols.by_index.push_back(
      std::make_unique<Volume>(make_volume("MR", Modality::MR, {21, 21, 21}, glm::dmat4(1.0), raw.data())));
  Scene s;
  VolumeStyle mr;
  mr.name = "MR";
  mr.modality = Modality::MR;
  fill_style_defaults(mr);
  s.volumes = {mr};
  Closeup c;
  c.kind = CloseupKind::Slice2D;
  c.volumes = {"MR"};
  c.center_mm = {10, 10, 10};
  c.size_mm = 8;
  c.size_px = glm::dvec2(80, 80);
  c.display["MR"].window_preset = kAutoWindow;
  Closeup plain = c;
  plain.display.clear();
  std::vector<ShownVolume> shown{shown_volume(s.volumes[0], *vols.by_index[0])};
  std::vector<CuCloseup> cus(2);
  for (CuCloseup& cu : cus) {
    cu.volumes = cu_int4{0, -1, -1, -1};
    cu.styles = cu.volumes;
    cu.volume_count = 1;
  }
  apply_closeup_displays(s, vols, {c, plain}, {0}, shown, cus);
  ASSERT_EQ(shown.size(), 2u);
  EXPECT_EQ(cus[0].styles.x, 1);
  EXPECT_EQ(cus[1].styles.x, 0);
  EXPECT_NEAR(shown[1].window.x, 6.0, 1e-9);
  EXPECT_NEAR(shown[1].window.y, 14.0, 1e-9);
  EXPECT_NEAR(shown[0].window.x, 0.0, 1e-9);  // the whole volume's: 0 .. 20
  EXPECT_NEAR(cus[0].iso_value, 10.0f, 1e-6);  // iso follows the closeup's own window
  // The volume's own "auto" makes every closeup derive its window.
  s.volumes[0].window_preset = kAutoWindow;
  s.volumes[0].window.reset();
  std::vector<ShownVolume> shown2{shown[0]};
  std::vector<CuCloseup> cus2(1, cus[1]);
  apply_closeup_displays(s, vols, {plain}, {0}, shown2, cus2);
  ASSERT_EQ(shown2.size(), 2u);
  EXPECT_NEAR(shown2[1].window.y, 14.0, 1e-9);
  // A slice between two voxel layers (2 mm apart, the slice 1 mm from each)
  // still holds voxels: the slab is at least one voxel thick.
  SceneVolumes thick;
  thick.by_index.push_back(std::make_unique<Volume>(make_volume(
      "MR", Modality::MR, {21, 21, 21}, glm::dmat4(glm::dvec4(1, 0, 0, 0), glm::dvec4(0, 1, 0, 0),
                                                    glm::dvec4(0, 0, 2, 0), glm::dvec4(0, 0, 0, 1)),
      raw.data())));
  Closeup between = c;
  between.center_mm = {10, 10, 11};
  std::vector<ShownVolume> shown3{shown[0]};
  std::vector<CuCloseup> cus3(1, cus[1]);
  apply_closeup_displays(s, thick, {between}, {0}, shown3, cus3);
  ASSERT_EQ(shown3.size(), 2u);
  EXPECT_NEAR(shown3[1].window.x, 6.0, 1e-9);
  EXPECT_NEAR(shown3[1].window.y, 14.0, 1e-9);
}

}  // namespace closeup
