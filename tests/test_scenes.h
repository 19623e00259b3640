// Scenes several kernel suites render (closeups_test, stats_test,
// frame_test), made in one place so that they stay the same scene.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "host/frame/scene_volumes.h"
#include "host/phantom/demo_scene.h"
#include "host/phantom/phantom.h"
#include "host/phantom/test_volumes.h"
#include "host/scene/display.h"
#include "host/scene/scene.h"
#include "host/scene/transfer_function.h"

namespace closeup {

// A 3D closeup as the kernel suites build it: the fields they set, each
// at Closeup's own default unless named (C++20 designated initialisers:
// closeup_3d({.style = Style3D::Dvr, .center_mm = c, .size_mm = 30})).
struct Closeup3d {
  Style3D style = Style3D::Mip;
  glm::dvec3 center_mm{0.0};
  double size_mm = 0.0;
  std::optional<glm::dvec2> center_px;  // none: where the layout puts it
  std::optional<double> radius_px;
  glm::dvec4 rotation{1, 0, 0, 0};
  std::vector<std::string> volumes;  // none: the scene's volumes
  std::optional<double> iso_value;
};

inline Closeup closeup_3d(const Closeup3d& s) {
  Closeup c;
  c.kind = CloseupKind::Volume3D;
  c.style3d = s.style;
  c.center_mm = s.center_mm;
  c.size_mm = s.size_mm;
  c.center_px = s.center_px;
  c.radius_px = s.radius_px;
  c.rotation = s.rotation;
  c.volumes = s.volumes;
  c.iso_value = s.iso_value;
  return c;
}

// The analytic patient of host/phantom/test_volumes.h on a CT-like and a
// PET-like grid, turned and offset against each other, with the CT shown
// in its soft-tissue window and the PET in Bq/ml.
struct AnalyticVolumes {
  Volume ct, pt;
  std::vector<ShownVolume> shown;
  AnalyticVolumes() {
    const glm::ivec3 nc(36, 32, 30), np(14, 12, 12);
    ct = sample_world<int16_t>("CT", Modality::CT, nc, centred_affine({1.5, 1.5, 1.6}, 8, 4, {0, 0, 0}, nc),
                               analytic_ct_at);
    pt = sample_world<float>("PT", Modality::PT, np, centred_affine({4.0, 4.2, 4.0}, -12, 0, {1, -1, 0}, np),
                             analytic_pet_at);
    ShownVolume sc;
    sc.modality = Modality::CT;
    sc.window = {-160, 240};
    sc.lut = sc.fused_lut = Lut::Gray;
    sc.tf = make_tf_table(default_tf(Modality::CT, sc.window));
    ShownVolume sp;
    sp.modality = Modality::PT;
    sp.window = {0, 8000};
    sp.lut = Lut::InvertedGray;
    sp.fused_lut = Lut::Hot;
    sp.tf = make_tf_table(default_tf(Modality::PT, sp.window));
    shown = {sc, sp};
  }
};

// A uniform block (40^3 voxels of 1 mm holding 100, centred on the origin)
// shown with one colour (0.2, 0.6, 1.0) at opacity `kOpacity` per mm at
// every value: DVR through it has a closed form along each chord.
struct UniformBlock {
  static constexpr double kOpacity = 0.03;
  Volume vol;
  ShownVolume shown;
  explicit UniformBlock(Modality m) {
    std::vector<float> d(40 * 40 * 40, 100.0f);
    glm::dmat4 aff(1.0);
    aff[3] = glm::dvec4(-19.5, -19.5, -19.5, 1);
    vol = make_volume<float>("block", m, {40, 40, 40}, aff, d.data());
    shown.modality = m;
    shown.window = {0, 200};
    const float a = float(kOpacity);
    shown.tf = make_tf_table({{0, 0.2f, 0.6f, 1.0f, a}, {200, 0.2f, 0.6f, 1.0f, a}});
  }
};

// The demo's Figure-1 scene on the phantom at 1/4 scale, every volume
// loaded, at a small image size.
struct PhantomScene {
  Phantom ph = make_phantom(0.25);
  Scene scene;
  SceneVolumes vols;
  explicit PhantomScene(int width = 256, int height = 256) {
    scene = figure1_scene(ph, PhantomFiles{"ct.nii", "pet.nii", "mr.nii", ""});
    scene.image = {width, height};
    vols.by_index.resize(3);
    vols.by_index[0] = std::make_unique<Volume>(ph.ct);
    vols.by_index[1] = std::make_unique<Volume>(ph.pet);
    vols.by_index[2] = std::make_unique<Volume>(ph.mr);
  }
};

}  // namespace closeup
