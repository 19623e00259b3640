// Scenes several kernel suites render (closeups_test, stats_test,
// frame_test), made in one place so that they stay the same scene.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "host/frame/scene_volumes.h"
#include "host/phantom/demo_scene.h"
#include "host/phantom/phantom.h"
#include "host/phantom/test_volumes.h"
#include "host/scene/scene.h"
#include "host/scene/transfer_function.h"

namespace closeup {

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
