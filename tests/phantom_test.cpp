// The built-in phantom: grids, determinism, tissue values in all three
// modalities at the same world points (each structure of the anatomy at a
// known point), lesion uptake against the blurred sphere's analytic value,
// the RAS+ left/right convention, and the demo scene's closeups on the
// lesions as the PET itself shows them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <limits>
#include <vector>

#include "host/core/error.h"
#include "host/phantom/demo_scene.h"
#include "host/phantom/follow_up.h"
#include "host/phantom/phantom.h"

namespace closeup {
namespace {

// Generated once per process: full size (the paper's data set) and a small
// scale for the checks that don't need fine voxels.
const Phantom& full() {
  static const Phantom p = make_phantom(1.0);
  return p;
}
const Phantom& small() {
  static const Phantom p = make_phantom(0.25);
  return p;
}

// Physical value at a world point (trilinear, clamped), as every sampler
// reads it: through the volume's own inverse affine.
double at(const Volume& v, glm::dvec3 world) {
  return v.sample_index(glm::dvec3(v.world_to_voxel() * glm::dvec4(world, 1.0)));
}
double suv_at(const Phantom& p, glm::dvec3 world) { return at(p.pet, world) * p.pet.suv_factor; }
// Mean over a small box (half-size h mm) about a world point: the CT's
// 10 HU voxel noise averages out, its texture (a few HU) does not.
double mean_at(const Volume& v, glm::dvec3 world, glm::dvec3 h = {2, 2, 1.5}) {
  double sum = 0;
  int n = 0;
  for (int k = -1; k <= 1; ++k)
    for (int j = -2; j <= 2; ++j)
      for (int i = -2; i <= 2; ++i, ++n) sum += at(v, world + glm::dvec3(i / 2.0, j / 2.0, k) * h);
  return sum / n;
}
glm::dvec3 organ(const char* name) { return phantom_organ_center_mm(name); }

uint64_t fnv1a(uint64_t h, const void* data, size_t n) {
  const auto* b = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 0x100000001B3ull;
  return h;
}
// Hash of everything a renderer reads from a volume.
uint64_t hash_volume(const Volume& v) {
  uint64_t h = 0xCBF29CE484222325ull;
  h = fnv1a(h, &v.dims, sizeof v.dims);
  h = fnv1a(h, &v.index_to_world, sizeof v.index_to_world);
  h = fnv1a(h, &v.value_scale, sizeof v.value_scale);
  h = fnv1a(h, &v.value_offset, sizeof v.value_offset);
  h = fnv1a(h, &v.suv_factor, sizeof v.suv_factor);
  h = fnv1a(h, v.stored.data(), v.stored.size() * sizeof v.stored[0]);
  return h;
}

void expect_grid(const PhantomGrid& g, glm::ivec3 dims, glm::dvec3 spacing, const char* what) {
  SCOPED_TRACE(what);
  EXPECT_EQ(g.dims, dims);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(glm::length(glm::dvec3(g.index_to_world[a])), spacing[a], 1e-9);
}

TEST(PhantomGrids, PaperSizesAtScaleOne) {
  const PhantomGrids g = phantom_grids(1.0);
  expect_grid(g.ct, {512, 512, 162}, {500.0 / 512, 500.0 / 512, 3.0}, "CT");
  expect_grid(g.pet, {128, 128, 162}, {500.0 / 128, 500.0 / 128, 3.0}, "PET");
  expect_grid(g.mr, {256, 256, 120}, {1.5, 1.5, 3.0}, "MR");
  // CT and PET are axis-aligned with the spacing on the diagonal.
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r)
      if (c != r) {
        EXPECT_EQ(g.ct.index_to_world[c][r], 0.0);
        EXPECT_EQ(g.pet.index_to_world[c][r], 0.0);
      }
  // The generated volumes have exactly these grids.
  EXPECT_EQ(full().ct.dims, g.ct.dims);
  EXPECT_EQ(full().pet.dims, g.pet.dims);
  EXPECT_EQ(full().mr.dims, g.mr.dims);
  EXPECT_EQ(full().ct.index_to_world, g.ct.index_to_world);
  EXPECT_EQ(full().mr.index_to_world, g.mr.index_to_world);
  // CT and PET cover the same box around the origin, as one scanner would.
  const Box3 ct = full().ct.world_bounds(), pet = full().pet.world_bounds();
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(ct.lo[a], pet.lo[a], 1e-9);
    EXPECT_NEAR(ct.hi[a], pet.hi[a], 1e-9);
  }
  EXPECT_NEAR(ct.lo.x, -250, 1e-9);
  EXPECT_NEAR(ct.hi.z, 243, 1e-9);
}

TEST(PhantomGrids, SmallScaleKeepsThePatientInMillimetres) {
  const PhantomGrids g1 = phantom_grids(1.0), g = phantom_grids(0.25);
  // round(162 * 0.25) = round(40.5) = 41.
  expect_grid(g.ct, {128, 128, 41}, {500.0 / 128, 500.0 / 128, 486.0 / 41}, "CT");
  expect_grid(g.pet, {32, 32, 41}, {500.0 / 32, 500.0 / 32, 486.0 / 41}, "PET");
  expect_grid(g.mr, {64, 64, 30}, {6.0, 6.0, 12.0}, "MR");
  EXPECT_EQ(small().ct.dims, g.ct.dims);
  EXPECT_EQ(small().pet.dims, g.pet.dims);
  EXPECT_EQ(small().mr.dims, g.mr.dims);
  const Box3 b1 = full().mr.world_bounds(), b = small().mr.world_bounds();
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(b.lo[a], b1.lo[a], 1e-9);
    EXPECT_NEAR(b.hi[a], b1.hi[a], 1e-9);
  }
  (void)g1;
}

TEST(PhantomGrids, RejectsBadScales) {
  EXPECT_THROW(phantom_grids(0.0), Error);
  EXPECT_THROW(phantom_grids(-1.0), Error);
  EXPECT_THROW(phantom_grids(2.5), Error);
  EXPECT_THROW(phantom_grids(std::numeric_limits<double>::quiet_NaN()), Error);
  EXPECT_THROW(make_phantom(0.0), Error);
  EXPECT_THROW(phantom_organ_center_mm("appendix"), Error);
}

TEST(Phantom, IsDeterministicBitForBit) {
  const Phantom again = make_phantom(0.25);
  EXPECT_EQ(hash_volume(again.ct), hash_volume(small().ct));
  EXPECT_EQ(hash_volume(again.pet), hash_volume(small().pet));
  EXPECT_EQ(hash_volume(again.mr), hash_volume(small().mr));
  EXPECT_EQ(again.ct.stored, small().ct.stored);
  EXPECT_EQ(again.pet.stored, small().pet.stored);
  EXPECT_EQ(again.mr.stored, small().mr.stored);
  // The noise is a hash of the voxel, not a constant: neighbouring PET
  // voxels in the bladder differ.
  const Volume& pet = full().pet;
  const glm::ivec3 b(glm::round(glm::dvec3(pet.world_to_voxel() * glm::dvec4(phantom_bladder_center_mm(), 1))));
  EXPECT_NE(pet.stored[pet.index(b.x, b.y, b.z)], pet.stored[pet.index(b.x + 1, b.y, b.z)]);
}

TEST(Phantom, ModalitiesUnitsAndSuvFactor) {
  const Phantom& p = full();
  EXPECT_EQ(p.ct.modality, Modality::CT);
  EXPECT_EQ(p.ct.units, "HU");
  // int16 source, stored exactly, integer HU within the scanner's range:
  // air with noise inside the body reaches -1024, cortical bone (1200 HU
  // with texture and noise) stays under 1400.
  EXPECT_EQ(p.ct.value_scale, 1.0);
  EXPECT_EQ(p.ct.value_offset, std::round(p.ct.value_offset));
  EXPECT_GE(p.ct.min_value(), -1024.0);
  EXPECT_LE(p.ct.min_value(), -1000.0);
  EXPECT_GT(p.ct.max_value(), 1200.0);
  EXPECT_LT(p.ct.max_value(), 1400.0);
  EXPECT_EQ(p.pet.modality, Modality::PT);
  EXPECT_EQ(p.pet.units, "Bq/ml");
  EXPECT_EQ(p.mr.modality, Modality::MR);
  EXPECT_DOUBLE_EQ(p.patient_weight_kg, 75.0);
  EXPECT_DOUBLE_EQ(p.injected_dose_bq, 370e6);
  EXPECT_NEAR(p.pet.suv_factor, 75000.0 / 370e6, 1e-15);
  // The hottest spot is the bladder (SUV 40, noise sqrt(c SUV) of at most
  // 3.5 sigma: 1.3% of 40).
  const double max_suv = p.pet.max_value() * p.pet.suv_factor;
  EXPECT_GT(max_suv, 36.0);
  EXPECT_LT(max_suv, 48.0);
  EXPECT_GE(p.pet.min_value(), 0.0);
}

// Fraction of an isotropic 3D Gaussian (sigma) inside a sphere of radius R
// about its centre: the value at the centre of a uniform sphere of value 1
// after the blur. P(chi_3 <= x) = erf(x / sqrt 2) - sqrt(2 / pi) x exp(-x^2 / 2).
double blurred_sphere_centre(double R, double sigma) {
  const double x = R / sigma;
  return std::erf(x / std::sqrt(2.0)) - std::sqrt(2.0 / M_PI) * x * std::exp(-0.5 * x * x);
}

TEST(Phantom, LesionUptakeMatchesTheBlurredSphere) {
  const Phantom& p = full();
  ASSERT_EQ(p.lesions.size(), 4u);
  // Effective blur: the PSF plus the voxel's box average (variance h^2/12
  // per axis, averaged over the three axes).
  const glm::dvec3 h = p.pet.spacing();
  const double sigma_psf = kPhantomPetFwhmMm / (2 * std::sqrt(2 * std::log(2.0)));
  const double sigma = std::sqrt(sigma_psf * sigma_psf + glm::dot(h, h) / 3 / 12);
  for (const Lesion& l : p.lesions) {
    SCOPED_TRACE(l.name);
    // Local background: above and below the lesion, clear of its blur.
    const glm::dvec3 dz(0, 0, l.radius_mm + 12);
    const double bg = 0.5 * (suv_at(p, l.center_mm + dz) + suv_at(p, l.center_mm - dz));
    EXPECT_LT(bg, 2.0);
    const double expected = bg + (l.suv - bg) * blurred_sphere_centre(l.radius_mm, sigma);
    // Noise (2.5% at SUV 10), trilinear sampling between voxel centres
    // 3.9 mm apart and the approximate background: 12% of the lesion's SUV.
    EXPECT_NEAR(suv_at(p, l.center_mm), expected, 0.12 * l.suv);
    EXPECT_GT(suv_at(p, l.center_mm), 2 * bg);
  }
}

TEST(Phantom, LesionsFollowFigure1AndTheBladderCase) {
  const std::vector<Lesion> lesions = phantom_lesions();
  ASSERT_EQ(lesions.size(), 4u);
  const char* names[] = {"throat", "chest", "abdomen", "bladder_adjacent"};
  for (size_t n = 0; n < 3; ++n) {
    SCOPED_TRACE(names[n]);
    EXPECT_EQ(lesions[n].name, names[n]);
    EXPECT_GE(lesions[n].radius_mm, 8.0);
    EXPECT_LE(lesions[n].radius_mm, 15.0);
    EXPECT_GE(lesions[n].suv, 8.0);
    EXPECT_LE(lesions[n].suv, 15.0);
  }
  // Throat above chest above abdomen (superior = +z).
  EXPECT_GT(lesions[0].center_mm.z, lesions[1].center_mm.z);
  EXPECT_GT(lesions[1].center_mm.z, lesions[2].center_mm.z);
  // The chest tumour sits in lung: its CT surroundings are lung (most of
  // the 26 points 8 mm off its surface; vessels and bronchi pass a few).
  int lung = 0;
  for (int c = 0; c < 27; ++c) {
    const glm::dvec3 d(c % 3 - 1, c / 3 % 3 - 1, c / 9 - 1);
    if (c != 13) lung += at(full().ct, lesions[1].center_mm + glm::normalize(d) * (lesions[1].radius_mm + 8)) < -700.0;
  }
  EXPECT_GE(lung, 18);

  const Lesion& spot = lesions[3];
  EXPECT_EQ(spot.name, names[3]);
  EXPECT_LE(spot.radius_mm, 6.0);
  EXPECT_NEAR(spot.suv, 6.0, 1.0);
  // Walk from the spot towards the bladder centre until the PET reaches half
  // the bladder's uptake: the gap from the spot's edge is under 2 cm.
  const Phantom& p = full();
  const glm::dvec3 dir = glm::normalize(phantom_bladder_center_mm() - spot.center_mm);
  double t = 0;
  while (t < 100 && suv_at(p, spot.center_mm + dir * t) < 20.0) t += 0.5;
  EXPECT_LT(t - spot.radius_mm, 20.0);
  EXPECT_GT(t - spot.radius_mm, 0.0);
}

TEST(Phantom, CtTissueValues) {
  // Tissue HU at known points (contrast-enhanced, portal-venous phase),
  // averaged over a 4 mm box: within the tissue's texture amplitude plus
  // 3.5 sigma of the averaged noise.
  for (const Phantom* p : {&full(), &small()}) {
    SCOPED_TRACE(p == &full() ? "scale 1" : "scale 0.25");
    const Volume& ct = p->ct;
    EXPECT_EQ(at(ct, {240, 240, 200}), -1000.0);   // air outside the body: no noise
    EXPECT_EQ(at(ct, {-240, -240, -200}), -1000.0);
    for (const char* lung : {"lung_right", "lung_left"}) {
      EXPECT_GE(mean_at(ct, organ(lung)), -920.0) << lung;
      EXPECT_LE(mean_at(ct, organ(lung)), -780.0) << lung;
    }
    EXPECT_NEAR(mean_at(ct, organ("liver")), 100.0, 15.0);
    EXPECT_NEAR(mean_at(ct, organ("bladder")), 10.0, 10.0);
    EXPECT_NEAR(mean_at(ct, organ("brain")), 28.0, 10.0);
    EXPECT_NEAR(mean_at(ct, organ("heart")), 170.0, 15.0);   // enhanced blood
    EXPECT_NEAR(mean_at(ct, organ("spleen")), 110.0, 15.0);
  }
  // Thin structures need the fine grid.
  const Volume& ct = full().ct;
  EXPECT_NEAR(mean_at(ct, organ("soft_tissue")), 50.0, 15.0);   // muscle
  EXPECT_NEAR(mean_at(ct, organ("fat")), -100.0, 20.0);
  EXPECT_NEAR(mean_at(ct, organ("kidney_left")), 160.0, 20.0);
  EXPECT_NEAR(mean_at(ct, organ("aorta")), 170.0, 15.0);
  EXPECT_NEAR(mean_at(ct, organ("spinal_cord")), 35.0, 15.0);
  EXPECT_GT(mean_at(ct, organ("vertebra")), 300.0);               // cancellous bone in the body
  EXPECT_LT(mean_at(ct, organ("vertebra")), 600.0);
  EXPECT_GT(at(ct, organ("skull")), 900.0);                       // cortical bone
  EXPECT_GT(mean_at(ct, organ("rib"), {1, 1, 0.5}), 300.0);
  EXPECT_GT(mean_at(ct, organ("sternum")), 300.0);
  EXPECT_GT(mean_at(ct, organ("femoral_head")), 300.0);
  EXPECT_LT(mean_at(ct, organ("trachea")), -900.0);               // air in the airway
  EXPECT_LT(mean_at(ct, organ("colon")), -900.0);                 // gas in the bowel
  // Individual vertebrae: along the column's axis through L1-L5 the CT
  // alternates between bone (bodies) and the discs between them.
  const glm::dvec3 v = organ("vertebra"), disc = organ("disc");
  const double pitch = 2 * (v.z - disc.z);  // the disc's centre lies half a pitch below the body's
  int bodies = 0, discs = 0;
  for (int level = -2; level <= 2; ++level) {
    const double zc = v.z + level * pitch;
    bodies += at(ct, {0, v.y, zc}) > 300.0;
    double lowest = 1e9;  // the disc between this level and the next, at voxel centres
    for (double z = zc - 0.8 * pitch; z <= zc - 0.3 * pitch; z += 0.5) lowest = std::min(lowest, at(ct, {0, v.y, z}));
    discs += lowest < 250.0;
  }
  EXPECT_EQ(bodies, 5);
  EXPECT_EQ(discs, 5);
}

TEST(Phantom, PetOrganUptake) {
  // Physiological uptake after the 6 mm PSF, at points well inside each
  // organ (its blur from neighbours small there).
  const Phantom& p = full();
  EXPECT_NEAR(suv_at(p, organ("brain")), 4.0, 0.5);                 // white matter
  EXPECT_GT(suv_at(p, {55, 0, 176}), 7.0);                          // the cortex's gray matter (9)
  EXPECT_NEAR(suv_at(p, organ("liver")), 2.0, 0.3);
  EXPECT_NEAR(suv_at(p, organ("spleen")), 1.8, 0.3);
  EXPECT_NEAR(suv_at(p, organ("kidney_right")), 4.0, 0.6);
  EXPECT_NEAR(suv_at(p, organ("kidney_left")), 4.0, 0.6);
  EXPECT_NEAR(suv_at(p, organ("bladder")), 40.0, 6.0);
  EXPECT_NEAR(suv_at(p, organ("soft_tissue")), 0.8, 0.2);
  EXPECT_NEAR(suv_at(p, organ("heart")), 1.6, 0.3);                 // blood pool
  EXPECT_NEAR(suv_at(p, organ("aorta")), 1.6, 0.4);
  EXPECT_NEAR(suv_at(p, organ("myocardium")), 5.0, 1.0);
  EXPECT_LT(suv_at(p, organ("lung_left")), 0.6);
}

TEST(Phantom, MrGridIsRotatedAndShowsTheSamePatient) {
  const glm::dmat4& m = full().mr.index_to_world;
  glm::dmat3 r;
  for (int c = 0; c < 3; ++c) r[c] = glm::normalize(glm::dvec3(m[c]));
  // A rotation (orthonormal, right-handed) that is not axis-aligned.
  const glm::dmat3 rtr = glm::transpose(r) * r;
  for (int c = 0; c < 3; ++c)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(rtr[c][k], c == k ? 1.0 : 0.0, 1e-12);
  EXPECT_NEAR(glm::determinant(r), 1.0, 1e-12);
  double off = 0;
  for (int c = 0; c < 3; ++c)
    for (int k = 0; k < 3; ++k)
      if (c != k) off = std::max(off, std::fabs(r[c][k]));
  EXPECT_GT(off, std::sin(glm::radians(5.0)));

  // The same world points are the same tissues in CT, PET and MR.
  for (const Phantom* p : {&full(), &small()}) {
    SCOPED_TRACE(p == &full() ? "scale 1" : "scale 0.25");
    const double mr_soft = at(p->mr, organ("soft_tissue"));
    EXPECT_NEAR(mr_soft, 380.0, 60.0);  // muscle
    // Bladder: urine is water-dense on CT, hottest on PET, dark on T1.
    EXPECT_NEAR(mean_at(p->ct, organ("bladder")), 10.0, 10.0);
    EXPECT_GT(suv_at(*p, organ("bladder")), 25.0);
    EXPECT_LT(at(p->mr, organ("bladder")), 0.4 * mr_soft);
    // Liver: 100 HU (enhanced), SUV 2, brighter than muscle on T1.
    EXPECT_NEAR(mean_at(p->ct, organ("liver")), 100.0, 15.0);
    EXPECT_NEAR(suv_at(*p, organ("liver")), 2.0, 0.4);
    EXPECT_GT(at(p->mr, organ("liver")), 1.15 * mr_soft);
    // Lung is dark on T1; fat is the brightest tissue.
    EXPECT_LT(at(p->mr, organ("lung_right")), 0.2 * mr_soft);
  }
  // T1: fat bright, muscle intermediate, fluid (CSF in the canal) dark,
  // marrow bright inside a dark cortex.
  const Volume& mr = full().mr;
  EXPECT_GT(at(mr, organ("fat")), 1.6 * at(mr, organ("soft_tissue")));
  EXPECT_GT(at(mr, organ("vertebra")), 1.4 * at(mr, organ("soft_tissue")));
  double cortex = 1e9;  // across the vertebral body's anterior cortex
  for (double dy = 12; dy <= 20; dy += 0.5) cortex = std::min(cortex, at(mr, organ("vertebra") + glm::dvec3(0, dy, 0)));
  EXPECT_LT(cortex, 200.0);
  const glm::dvec3 cord = organ("spinal_cord");
  EXPECT_GT(at(mr, cord), 1.1 * at(mr, organ("soft_tissue")));
  double csf = 1e9;  // the canal's CSF beside the cord
  for (double dx = 4; dx <= 10; dx += 0.5) csf = std::min(csf, at(mr, cord + glm::dvec3(dx, 0, 0)));
  EXPECT_LT(csf, 0.6 * at(mr, organ("soft_tissue")));
}

TEST(Phantom, PatientRightIsWorldPlusX) {
  // docs/design.md: world is RAS+, +x patient right; the anterior view looks
  // along (0,-1,0) with up (0,0,1), so image right = forward x up is
  // patient left and the liver (patient right) shows on the image left.
  const glm::dvec3 liver = organ("liver"), heart = organ("heart");
  EXPECT_GT(liver.x, 30.0);
  EXPECT_LT(heart.x, -10.0);
  const glm::dvec3 image_right = glm::cross(glm::dvec3(0, -1, 0), glm::dvec3(0, 0, 1));
  EXPECT_LT(glm::dot(image_right, liver), 0.0);
  // The data agree: the liver is there, and its mirror image is not liver.
  const Volume& ct = full().ct;
  EXPECT_NEAR(mean_at(ct, liver), 100.0, 15.0);
  EXPECT_GT(std::fabs(mean_at(ct, {-liver.x, liver.y, liver.z}) - 100.0), 20.0);
  // The myocardium is hot on the patient's left, lung on the right.
  const glm::dvec3 wall = organ("myocardium");
  EXPECT_GT(suv_at(full(), wall), 3.0);
  EXPECT_LT(suv_at(full(), {-wall.x, wall.y, wall.z}), 1.5);
}

// Where the PET shows a lesion: from its highest voxel within `reach` of a
// guess, the voxels reached downhill (6-connected, each at most 5% above the
// one it was reached from, noise allowed) at or above half that maximum,
// so a hotter neighbour's rising glow is left out; their centroid weighted
// by the uptake above half the maximum.
glm::dvec3 pet_lesion_centre(const Volume& pet, glm::dvec3 guess, double reach) {
  const glm::ivec3 n = pet.dims;
  const glm::dmat4 i2w = pet.voxel_to_world();
  auto world = [&](glm::ivec3 c) { return glm::dvec3(i2w * glm::dvec4(glm::dvec3(c), 1.0)); };
  const glm::dvec3 g(pet.world_to_voxel() * glm::dvec4(guess, 1.0));
  const glm::ivec3 r = glm::ivec3(glm::ceil(reach / pet.spacing()));
  glm::ivec3 best(-1);
  double top = -1e300;
  for (int k = int(g.z) - r.z; k <= int(g.z) + r.z; ++k)
    for (int j = int(g.y) - r.y; j <= int(g.y) + r.y; ++j)
      for (int i = int(g.x) - r.x; i <= int(g.x) + r.x; ++i) {
        const glm::ivec3 c(i, j, k);
        if (glm::any(glm::lessThan(c, glm::ivec3(0))) || glm::any(glm::greaterThan(c, n - 1))) continue;
        if (glm::length(world(c) - guess) <= reach && pet.value(i, j, k) > top) {
          top = pet.value(i, j, k);
          best = c;
        }
      }
  const double half = 0.5 * top;
  std::vector<uint8_t> seen(pet.voxel_count(), 0);
  std::vector<glm::ivec3> queue{best};
  seen[pet.index(best.x, best.y, best.z)] = 1;
  glm::dvec3 sum(0.0);
  double weight = 0;
  for (size_t head = 0; head < queue.size(); ++head) {
    const glm::ivec3 c = queue[head];
    const double v = pet.value(c.x, c.y, c.z);
    sum += (v - half) * world(c);
    weight += v - half;
    for (int a = 0; a < 6; ++a) {
      glm::ivec3 q = c;
      q[a / 2] += a % 2 ? 1 : -1;
      if (glm::any(glm::lessThan(q, glm::ivec3(0))) || glm::any(glm::greaterThan(q, n - 1))) continue;
      const size_t at = pet.index(q.x, q.y, q.z);
      const double w = pet.value(q.x, q.y, q.z);
      if (seen[at] || w < half || w > 1.05 * v) continue;
      seen[at] = 1;
      queue.push_back(q);
    }
  }
  return sum / weight;
}

TEST(DemoScene, EveryCloseupIsCentredOnALesionThePetShows) {
  // The lesion table is where the PET shows its lesions (within 2 mm), and
  // every closeup of the demo, 2D and 3D, lies within 2 mm of one of them;
  // each lesion has a closeup.
  const Phantom& p = full();
  std::vector<glm::dvec3> found;
  for (const Lesion& l : p.lesions) {
    found.push_back(pet_lesion_centre(p.pet, l.center_mm, l.radius_mm));
    EXPECT_LE(glm::length(found.back() - l.center_mm), 2.0) << l.name;
  }
  const Scene s = figure1_scene(p, PhantomFiles{"ct.nii", "pet.nii", "mr.nii", ""});
  std::vector<int> closeups_of(found.size(), 0);
  for (size_t i = 0; i < s.closeups.size(); ++i) {
    const Closeup& c = s.closeups[i];
    size_t nearest = 0;
    for (size_t k = 1; k < found.size(); ++k)
      if (glm::length(c.center_mm - found[k]) < glm::length(c.center_mm - found[nearest])) nearest = k;
    EXPECT_LE(glm::length(c.center_mm - found[nearest]), 2.0)
        << "closeup " << i << " (" << closeup_kind_name(c.kind) << ", " << c.annotation << ")";
    ++closeups_of[nearest];
  }
  for (size_t k = 0; k < found.size(); ++k) EXPECT_GE(closeups_of[k], 1) << p.lesions[k].name;
}

TEST(DemoScene, ReadmeListsTheLesionTable) {
  // The README's lesion table is the phantom's, row for row.
  const char* src = std::getenv("CLOSEUP_SOURCE_DIR");
  ASSERT_NE(src, nullptr);
  std::ifstream in(std::string(src) + "/README.md");
  ASSERT_TRUE(in);
  const std::string readme((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const Lesion& l : phantom_lesions()) {
    char row[160];
    std::snprintf(row, sizeof row, "| %s | (%g, %g, %g) | %g | %g |", l.name.c_str(), l.center_mm.x, l.center_mm.y,
                  l.center_mm.z, l.radius_mm, l.suv);
    EXPECT_NE(readme.find(row), std::string::npos) << row;
  }
}


// The follow-up scan (follow_up.h): the same body in another pose, with its
// own lesions and SUV figures.
const Phantom& follow_up_small() {
  static const Phantom p = make_follow_up_phantom(0.25);
  return p;
}
glm::dvec3 posed(glm::dvec3 body) {
  return glm::dvec3(glm::inverse(follow_up_truth().follow_up_to_baseline) * glm::dvec4(body, 1.0));
}

TEST(FollowUpPhantom, TheBodyMovesWithThePose) {
  // Organs read the same CT values at their posed places, and not at the
  // unposed ones (the pose moves them by more than their size).
  for (const char* name : {"liver", "bladder", "spleen", "lung_right", "brain"}) {
    SCOPED_TRACE(name);
    const double base = mean_at(small().ct, organ(name));
    EXPECT_NEAR(mean_at(follow_up_small().ct, posed(organ(name))), base, 25.0);
  }
  EXPECT_GT(std::fabs(mean_at(follow_up_small().ct, organ("aorta")) - mean_at(small().ct, organ("aorta"))), 80.0);
  EXPECT_EQ(follow_up_small().ct.dims, small().ct.dims);  // the same scanner box
  EXPECT_TRUE(follow_up_small().mr.stored.empty());      // PET/CT only
}

TEST(FollowUpPhantom, LesionsAndSuvFiguresFollowTheTruth) {
  const FollowUpTruth t = follow_up_truth();
  const Phantom& fu = make_follow_up_phantom(0.5);
  const Phantom base = make_phantom_study(follow_up_baseline_study(), 0.5);
  for (const FollowUpLesion& l : t.lesions) {
    SCOPED_TRACE(l.name);
    const glm::dvec3 in_base = l.at_baseline ? l.baseline_mm
                                             : glm::dvec3(t.follow_up_to_baseline * glm::dvec4(l.follow_up_mm, 1.0));
    const double before = suv_at(base, in_base);
    const double after = l.at_follow_up ? suv_at(fu, l.follow_up_mm) : suv_at(fu, posed(l.baseline_mm));
    if (l.change == "gone") {
      EXPECT_LT(after, 0.3 * before);
    } else if (l.change == "new") {
      EXPECT_GT(after, 3.0 * before);
    } else if (l.change == "shrunk") {
      EXPECT_NEAR(after / before, 0.5, 0.1);
    } else if (l.change == "grown") {
      EXPECT_GT(after / before, 1.3);
    }
  }
  // Its lesions are listed in its own world.
  for (const Lesion& l : fu.lesions) {
    const auto it =
        std::find_if(t.lesions.begin(), t.lesions.end(), [&](const FollowUpLesion& x) { return x.name == l.name; });
    ASSERT_NE(it, t.lesions.end());
    EXPECT_LT(glm::length(l.center_mm - it->follow_up_mm), 1e-9);
  }
  // Another weight and decayed dose: another SUV factor, the same liver SUV.
  EXPECT_NEAR(fu.pet.suv_factor, t.follow_up_weight_kg * 1000 / t.follow_up_dose_at_scan_bq, 1e-15);
  EXPECT_NEAR(t.follow_up_dose_at_scan_bq, 300e6 * std::pow(0.5, 75 / 109.77), 1.0);
  EXPECT_NEAR(suv_at(fu, posed(organ("liver"))), suv_at(base, organ("liver")), 0.25);
  EXPECT_EQ(fu.pet.patient.sex, 'M');
}

TEST(FollowUpPhantom, BaselineStudyIsTheDemoPhantom) {
  EXPECT_EQ(hash_volume(make_phantom_study(baseline_study(), 0.25).ct), hash_volume(small().ct));
  EXPECT_EQ(hash_volume(make_phantom_study(follow_up_baseline_study(), 0.25).pet), hash_volume(small().pet));
}

TEST(FollowUpPhantom, RejectsBadStudies) {
  PhantomStudy s = baseline_study();
  s.pose[0][0] = 1.1;  // a stretch, not a rigid pose
  EXPECT_THROW(make_phantom_study(s, 0.125), Error);
  s = baseline_study();
  s.lesions.resize(kMaxPhantomLesions + 1, s.lesions[0]);
  EXPECT_THROW(make_phantom_study(s, 0.125), Error);
}

}  // namespace
}  // namespace closeup
