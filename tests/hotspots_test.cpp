// Hotspots (host/analysis/hotspots.h) on the built-in phantom (every tumour
// and the spot beside the bladder found; every other candidate marked as the
// physiological organ it lies in) and on hand-placed spheres in noise of
// known volume; the command's CSV and session (rendered: the layout runs on
// PoCL); the demo's labels and `measure` rows against the hotspots of the
// same lesions.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>
#include <vector>

#include "host/analysis/closeup_table.h"
#include "host/analysis/hotspots.h"
#include "host/app/cli.h"
#include "host/frame/labels.h"
#include "host/frame/scene_volumes.h"
#include "host/io/suv.h"
#include "host/phantom/demo_scene.h"
#include "host/phantom/phantom.h"
#include "host/phantom/random.h"
#include "host/scene/session.h"
#include "tests/error_of.h"

namespace closeup {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = 3.14159265358979323846;

const Phantom& phantom() {
  static const Phantom p = make_phantom(1.0);
  return p;
}

const HotspotResult& phantom_hotspots() {
  static const HotspotResult r = find_hotspots(phantom().pet);
  return r;
}

TEST(Hotspots, DemoLabelsAndMeasureShowTheirLesionsFigures) {
  // Every PET closeup of the demo shows one lesion: its label's SUVmax and
  // the measure row's SUVmax and SUVpeak are the hotspot's of that lesion
  // (the spot beside the bladder's 3.9, not the bladder's 41.6), and the
  // domain's own maximum is kept apart. A closeup on the bladder alone
  // says that it shows physiological uptake only.
  const Phantom& p = phantom();
  Scene scene = figure1_scene(p, PhantomFiles{"ct.nii", "pet.nii", "mr.nii", ""});
  SceneVolumes vols;
  vols.by_index.resize(scene.volumes.size());
  Volume pet = p.pet;
  ASSERT_TRUE(express_in_suv(pet));
  vols.by_index[1] = std::make_unique<Volume>(pet);
  const std::vector<CloseupRow> rows =
      closeup_rows(scene, [&](const std::string& n) { return vols.get(scene, n); }, MtvThreshold{});
  int measured = 0;
  for (const CloseupRow& r : rows) {
    if (!r.measured) continue;
    ++measured;
    const Closeup& c = scene.closeups[size_t(r.index)];
    const Hotspot* h = nullptr;
    for (const Hotspot& x : phantom_hotspots().hotspots)
      if (!x.physiological() && (!h || glm::length(x.max_mm - c.center_mm) < glm::length(h->max_mm - c.center_mm)))
        h = &x;
    ASSERT_TRUE(h);
    SCOPED_TRACE(c.annotation);
    ASSERT_TRUE(r.q.has_lesion);
    EXPECT_NEAR(r.q.suvmax, h->suvmax, 1e-9);
    EXPECT_NEAR(r.q.suvpeak, h->suvpeak, 1e-9);
    char want[64];
    std::snprintf(want, sizeof want, "SUVmax %.1f", h->suvmax);
    EXPECT_NE(closeup_label(c, scene, vols, 2.0).find(want), std::string::npos) << closeup_label(c, scene, vols, 2.0);
    // The label's figure is the measure table's.
    EXPECT_NE(closeup_label(c, scene, vols, 2.0).find("SUVmax " + figure_cell(r, "suvmax")), std::string::npos);
    if (c.annotation.find("bladder") != std::string::npos) {
      EXPECT_LT(r.q.suvmax, 5.0);
      EXPECT_GT(r.q.domain_suvmax, 30.0);
    }
  }
  EXPECT_EQ(measured, 6);
  Closeup bladder = scene.closeups[0];
  bladder.center_mm = phantom_bladder_center_mm();
  bladder.size_mm = 40;
  bladder.figures = std::vector<std::string>{"suvmax", "domain_suvmax"};
  const std::string label = closeup_label(bladder, scene, vols, 2.0);
  EXPECT_NE(label.find("physiological uptake only (bladder)"), std::string::npos) << label;
  EXPECT_EQ(label.find("  SUVmax"), std::string::npos) << label;
  EXPECT_NE(label.find("domain SUVmax 4"), std::string::npos) << label;  // the bladder's 41.6 only as the domain's
}

TEST(Hotspots, PhysiologicalUptakeAskedAtOnceIsMadeOnce) {
  // The labels of several closeups ask on several threads, and the viewer
  // asks as its PET loads: the second asker waits for the map being made.
  Volume pet = phantom().pet;
  ASSERT_TRUE(express_in_suv(pet));
  pet.stored[0] ^= 1;  // content of its own: no other test's map is cached for it
  const SuvGrid g(pet);
  std::shared_ptr<const PhysiologicalUptake> a, b;
  std::thread other([&] { a = physiological_uptake(g); });
  b = physiological_uptake(g);
  other.join();
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a.get(), b.get());
  EXPECT_FALSE(a->names.empty());
  EXPECT_EQ(a->organ.size(), pet.voxel_count());
  EXPECT_EQ(physiological_uptake(g).get(), a.get());
}

TEST(Hotspots, PhantomTumoursAndTheSpotBesideTheBladderAreFound) {
  const HotspotResult& r = phantom_hotspots();
  EXPECT_TRUE(r.units.suv);
  EXPECT_DOUBLE_EQ(r.threshold, 2.5);
  for (const Lesion& l : phantom().lesions) {
    // The maximum lies within the lesion, give or take the PET's blur and a voxel.
    int hits = 0;
    for (const Hotspot& h : r.hotspots)
      if (!h.physiological() && glm::length(h.max_mm - l.center_mm) <= l.radius_mm + 4.0) ++hits;
    EXPECT_EQ(hits, 1) << l.name;
  }
  // The three tumours' MTVs (41% of a 6 mm FWHM blur of a uniform sphere)
  // come within 25% of the sphere's volume.
  for (const Lesion& l : phantom().lesions) {
    if (l.name == "bladder_adjacent") continue;
    for (const Hotspot& h : r.hotspots)
      if (!h.physiological() && glm::length(h.max_mm - l.center_mm) <= l.radius_mm + 4.0) {
        const double truth = 4.0 / 3.0 * kPi * std::pow(l.radius_mm, 3) / 1000.0;
        EXPECT_NEAR(h.mtv_ml, truth, 0.25 * truth) << l.name;
        EXPECT_GT(h.suvmax, 0.6 * l.suv) << l.name;
        EXPECT_LE(h.suvpeak, h.suvmax) << l.name;
      }
  }
}

TEST(Hotspots, PhantomHasNoFalseCandidateOutsideThePhysiologicalOrgans) {
  const HotspotResult& r = phantom_hotspots();
  std::map<std::string, int> organs;
  for (const Hotspot& h : r.hotspots) {
    if (h.physiological()) {
      ++organs[h.organ];
      continue;
    }
    bool lesion = false;
    for (const Lesion& l : phantom().lesions) lesion |= glm::length(h.max_mm - l.center_mm) <= l.radius_mm + 4.0;
    EXPECT_TRUE(lesion) << hotspot_annotation(h) << " at " << h.max_mm.x << ", " << h.max_mm.y << ", " << h.max_mm.z;
  }
  // Each organ once, its maximum inside it (within the organ's size of the
  // point phantom.h names inside it; the brain's maximum lies in its gray
  // matter cortex, up to its 77 mm semi-axis from the white-matter point).
  // The liver (SUV 2, noise of at most 3.5 sigma: under 2.4) stays under
  // the threshold: not a candidate.
  const std::map<std::string, std::pair<const char*, double>> where = {
      {"brain", {"brain", 110}},         {"bladder", {"bladder", 45}},
      {"kidney (right)", {"kidney_right", 40}}, {"kidney (left)", {"kidney_left", 40}},
      {"myocardium", {"heart", 55}}};
  for (const auto& [organ, at] : where) {
    EXPECT_EQ(organs[organ], 1) << organ;
    for (const Hotspot& h : r.hotspots)
      if (h.organ == organ) {
        EXPECT_LE(glm::length(h.max_mm - phantom_organ_center_mm(at.first)), at.second) << organ;
      }
  }
  EXPECT_EQ(organs.size(), where.size());
  // The liver reference was found in the liver (SUV 2 before noise).
  ASSERT_TRUE(r.liver.found);
  EXPECT_TRUE(r.liver.estimated);
  EXPECT_NEAR(r.liver.mean, 2.0, 0.15);
  // The body: head above the neck, the trunk below it.
  EXPECT_TRUE(r.body.has_head);
  EXPECT_GT(r.body.neck_z, 40.0);
  EXPECT_LT(r.body.neck_z, 135.0);
}

TEST(Hotspots, PercistThresholdFromTheLiver) {
  HotspotOptions o;
  o.percist = true;
  const HotspotResult r = find_hotspots(phantom().pet, o);
  EXPECT_NEAR(r.threshold, 1.5 * r.liver.mean + 2.0 * r.liver.sd, 1e-12);
  EXPECT_GT(r.threshold, 3.0);  // 1.5 x 2 + 2 x (5.6% of 2)
  // Above it: the three tumours, not the liver.
  int tumours = 0;
  for (const Hotspot& h : r.hotspots) {
    EXPECT_NE(h.organ, "liver");
    if (!h.physiological()) ++tumours;
  }
  EXPECT_GE(tumours, 3);
  // In SUL (75 kg, 1.85 m, male: LBM 60.92 kg by Janmahasatian, worked out
  // by hand), as PERCIST defines it: the liver's figures and the threshold
  // scale by LBM / weight.
  Volume sul = phantom().pet;
  sul.patient = {75.0, 1.85, 'M'};
  ASSERT_TRUE(express_in_suv(sul, parse_suv_choice("lbm", "--suv")));
  const HotspotResult s = find_hotspots(sul, o);
  EXPECT_EQ(s.units.units, "SUL");
  const double k = 60.915 / 75.0;
  EXPECT_NEAR(s.liver.mean, r.liver.mean * k, 1e-3 * r.liver.mean);
  EXPECT_NEAR(s.threshold, 1.5 * s.liver.mean + 2.0 * s.liver.sd, 1e-12);
  EXPECT_NEAR(s.threshold, r.threshold * k, 1e-3 * r.threshold);
}

// A 64^3 grid of 2 mm voxels, SUV 1 with 5% Gaussian noise (the phantom's),
// and spheres of SUV 6, 8 and 10 (the same noise) of radius 9, 11 and 13 mm.
struct Sphere {
  glm::dvec3 c;
  double r, suv;
};
const std::vector<Sphere> kSpheres = {{{-30, -20, 10}, 9.0, 6.0}, {{25, 15, -20}, 11.0, 8.0}, {{0, 28, 28}, 13.0, 10.0}};

Volume spheres_in_noise() {
  const int n = 64;
  const double sp = 2.0, c = (n - 1) / 2.0;
  glm::dmat4 a(1.0);
  for (int i = 0; i < 3; ++i) a[i][i] = sp;
  a[3] = glm::dvec4(-c * sp, -c * sp, -c * sp, 1.0);
  SplitMix64 rng(14);
  std::vector<float> d(size_t(n) * n * n);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const glm::dvec3 p(a * glm::dvec4(i, j, k, 1));
        double s = 1.0;
        for (const Sphere& q : kSpheres)
          if (glm::length(p - q.c) <= q.r) s = q.suv;
        // Box-Muller
        const double u1 = 1.0 - rng.uniform(), u2 = rng.uniform();
        const double g = std::sqrt(-2.0 * std::log(u1)) * std::cos(2 * kPi * u2);
        d[(size_t(k) * n + j) * n + i] = float(s * (1.0 + 0.05 * g));
      }
  Volume v = make_volume<float>("PET", Modality::PT, {n, n, n}, a, d.data());
  v.suv_factor = 1.0;
  return v;
}

int voxels_within(const Volume& v, const Sphere& s) {
  int count = 0;
  for (int k = 0; k < v.dims.z; ++k)
    for (int j = 0; j < v.dims.y; ++j)
      for (int i = 0; i < v.dims.x; ++i)
        if (glm::length(glm::dvec3(v.index_to_world * glm::dvec4(i, j, k, 1)) - s.c) <= s.r) ++count;
  return count;
}

TEST(Hotspots, SpheresInNoiseAreFoundWithTheirVolumes) {
  const Volume v = spheres_in_noise();
  const HotspotResult r = find_hotspots(v);
  ASSERT_EQ(r.hotspots.size(), kSpheres.size()) << hotspots_table(r);
  for (const Sphere& s : kSpheres) {
    const Hotspot* found = nullptr;
    for (const Hotspot& h : r.hotspots)
      if (glm::length(h.max_mm - s.c) <= s.r) found = &h;
    ASSERT_NE(found, nullptr) << "sphere of radius " << s.r;
    EXPECT_FALSE(found->physiological());
    // The noise keeps every sphere voxel above 41% of the maximum and every
    // background voxel below: the MTV is the voxelised sphere, less a few
    // surface voxels that a noise spike's basin took and that touch the rest
    // only at an edge or corner (the MTV grows through faces).
    const double voxelised = voxels_within(v, s) * 0.008;
    EXPECT_LE(found->mtv_ml, voxelised + 1e-9) << s.r;
    EXPECT_GE(found->mtv_ml, 0.98 * voxelised) << s.r;
    const double truth = 4.0 / 3.0 * kPi * s.r * s.r * s.r / 1000.0;
    EXPECT_NEAR(found->mtv_ml, truth, 0.12 * truth) << s.r;
    EXPECT_NEAR(found->suvmean, s.suv, 0.05 * s.suv) << s.r;
    EXPECT_GT(found->suvmax, s.suv);
    EXPECT_NEAR(found->suvpeak, s.suv, 0.1 * s.suv) << s.r;  // the 1 cm^3 sphere fits in each
    EXPECT_NEAR(found->tlg, found->suvmean * found->mtv_ml, 1e-9);
    // The extent (a box of voxel centres) is the sphere's diameter, to two voxels.
    EXPECT_NEAR(found->hi_mm.x - found->lo_mm.x, 2 * s.r, 4.01) << s.r;
  }
  // Above SUV 11, only the hottest (the SUV-8 sphere's noise reaches about 9.4).
  HotspotOptions o;
  o.threshold = 11.0;
  const HotspotResult hot = find_hotspots(v, o);
  ASSERT_EQ(hot.hotspots.size(), 1u) << hotspots_table(hot);
  for (const Hotspot& h : hot.hotspots) EXPECT_LE(glm::length(h.max_mm - kSpheres[2].c), kSpheres[2].r) << hotspots_table(hot);
  // A given liver sphere: its mean and SD are those of its voxels.
  o = {};
  o.liver_mm = glm::dvec3(-1, -1, -41);
  const HotspotResult given = find_hotspots(v, o);
  double s = 0, s2 = 0;
  int n = 0;
  for (int k = 0; k < v.dims.z; ++k)
    for (int j = 0; j < v.dims.y; ++j)
      for (int i = 0; i < v.dims.x; ++i)
        if (glm::length(glm::dvec3(v.index_to_world * glm::dvec4(i, j, k, 1)) - *o.liver_mm) <= 15.0) {
          const double x = v.value(i, j, k);
          s += x;
          s2 += x * x;
          ++n;
        }
  EXPECT_FALSE(given.liver.estimated);
  EXPECT_NEAR(given.liver.mean, s / n, 1e-9);
  EXPECT_NEAR(given.liver.sd, std::sqrt(s2 / n - (s / n) * (s / n)), 1e-6);
}

TEST(Hotspots, CsvHeaderAndRows) {
  const HotspotResult& r = phantom_hotspots();
  const std::string csv = hotspots_csv(r);
  const std::string header = "id,suvmax,suvpeak,mtv_ml,x_mm,y_mm,z_mm,physiological\n";
  ASSERT_EQ(csv.substr(0, header.size()), header);
  std::istringstream in(csv.substr(header.size()));
  std::string line;
  size_t rows = 0;
  while (std::getline(in, line)) {
    const Hotspot& h = r.hotspots[rows++];
    EXPECT_EQ(line.substr(0, line.find(',')), std::to_string(h.id));
    EXPECT_EQ(line.back(), h.physiological() ? '1' : '0');
  }
  EXPECT_EQ(rows, r.hotspots.size());
  Hotspot h;
  h.id = 1;
  h.suvmax = 12.04;
  h.mtv_ml = 8.44;
  EXPECT_EQ(hotspot_annotation(h), "H1 SUVmax 12.0 MTV 8.4 ml");
  h.organ = "bladder";
  EXPECT_EQ(hotspot_annotation(h), "H1 SUVmax 12.0 MTV 8.4 ml (bladder)");
}

TEST(Hotspots, CommandWritesCsvAndASessionThatRenders) {
  const fs::path dir = fs::temp_directory_path() / ("closeup_hotspots_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const PhantomFiles files = write_phantom_files(phantom(), dir.string(), false);
  const std::string csv = (dir / "h.csv").string(), out = (dir / "h.session.json").string();
  const std::string pet = "PET=" + files.pet, ct = "CT=" + files.ct;
  std::vector<std::string> args = {"closeup", "hotspots", "--volume", pet,  "--volume", ct, "--csv",
                                   csv,       "--out",    out,        "--size", "256x256"};
  std::vector<char*> argv;
  for (std::string& s : args) argv.push_back(s.data());
  ASSERT_EQ(run_cli(int(argv.size()), argv.data()), 0);
  std::ifstream f(csv);
  std::string header;
  std::getline(f, header);
  EXPECT_EQ(header, "id,suvmax,suvpeak,mtv_ml,x_mm,y_mm,z_mm,physiological");
  const Scene s = load_session(out);
  ASSERT_EQ(s.closeups.size(), phantom_hotspots().hotspots.size());
  EXPECT_EQ(s.overview.reference, "PET");
  for (size_t i = 0; i < s.closeups.size(); ++i) {
    const Closeup& c = s.closeups[i];
    const Hotspot& h = phantom_hotspots().hotspots[i];
    EXPECT_EQ(c.annotation, hotspot_annotation(h));
    EXPECT_EQ(c.kind, CloseupKind::Volume3D);
    EXPECT_EQ(c.style3d, Style3D::Ghosting);
    EXPECT_EQ(c.volumes, (std::vector<std::string>{"CT", "PET"}));
    EXPECT_TRUE(c.center_px && c.radius_px) << "laid out";
    EXPECT_EQ(c.hotspot, HotspotReview::Candidate);  // the viewer's n / p step through these
    // Tumours outrank every physiological candidate.
    if (!h.physiological())
      for (size_t k = 0; k < s.closeups.size(); ++k)
        if (phantom_hotspots().hotspots[k].physiological()) {
          EXPECT_GT(c.importance, s.closeups[k].importance);
        }
  }
  // Bad input: one error, non-zero exit.
  std::vector<std::string> bad = {"closeup", "hotspots", "--volume", pet, "--threshold", "-1"};
  argv.clear();
  for (std::string& a : bad) argv.push_back(a.data());
  EXPECT_EQ(run_cli(int(argv.size()), argv.data()), 1);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace closeup
