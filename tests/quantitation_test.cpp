// Quantitation per closeup (host/analysis/quantitation.h) against values
// worked out by hand: uniform balls (SUVmax, SUVpeak and SUVmean are the
// ball's value, MTV its voxel count times the voxel volume, counted here
// with a loop of its own), a linear field (the mean of a linear function over
// a centrally symmetric set of voxels is its value at the centre, so SUVpeak
// is the field at the highest admissible centre), partial-volume spheres of
// known volume (the 50% iso-volume is the sphere's), a 2D slab that must not
// see a hotter ball outside it, and a small lesion blurred into a hotter
// neighbour's glow.
#include "host/analysis/quantitation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <vector>

#include "host/analysis/basins.h"
#include "host/analysis/closeup_table.h"
#include "host/frame/labels.h"
#include "host/scene/session.h"
#include "tests/error_of.h"
#include "tests/test_scenes.h"

namespace closeup {
namespace {

constexpr double kPi = 3.14159265358979323846;

// An n^3 PET grid of spacing sp mm centred on the world origin, values f(world mm).
Volume grid_volume(int n, double sp, const std::function<double(glm::dvec3)>& f, double suv_factor = 0.0) {
  const double c = (n - 1) / 2.0;
  glm::dmat4 a(1.0);
  for (int i = 0; i < 3; ++i) a[i][i] = sp;
  a[3] = glm::dvec4(-c * sp, -c * sp, -c * sp, 1.0);
  std::vector<float> data(size_t(n) * n * n);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) data[(size_t(k) * n + j) * n + i] = float(f(glm::dvec3(a * glm::dvec4(i, j, k, 1))));
  Volume v = make_volume<float>("PET", Modality::PT, {n, n, n}, a, data.data());
  v.suv_factor = suv_factor;
  return v;
}

// Voxel centres of the grid within r of p: counted independently of the code under test.
int count_within(int n, double sp, glm::dvec3 p, double r) {
  const double c = (n - 1) / 2.0;
  int count = 0;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        if (glm::length((glm::dvec3(i, j, k) - c) * sp - p) <= r) ++count;
  return count;
}

Closeup closeup_axial(glm::dvec3 c, double size_mm, double thickness_mm) {
  Closeup k;
  k.kind = CloseupKind::Slice2D;
  k.volumes = {"PET"};
  k.alignment = Alignment::Axial;
  k.normal = {0, 0, 1};
  k.center_mm = c;
  k.size_mm = size_mm;
  k.thickness_mm = thickness_mm;
  return k;
}

// A scene of one PET called "PET", loaded: what closeup_label reads.
struct PetScene {
  Scene scene;
  SceneVolumes vols;
  explicit PetScene(const Volume& v) {
    VolumeStyle st;
    st.name = "PET";
    st.modality = Modality::PT;
    scene.volumes.push_back(st);
    vols.by_index.push_back(std::make_unique<Volume>(v));
    vols.by_index.back()->name = "PET";
  }
};

TEST(Quantitation, UniformBallGivesItsValueAndVoxelVolume) {
  // Stored 10 (Bq/ml, say) with an SUV factor of 0.5: SUV 5 everywhere in the ball.
  const int n = 40;
  const double sp = 2.0, r = 16.0;
  const Volume v = grid_volume(n, sp, [&](glm::dvec3 p) { return glm::length(p) <= r ? 10.0 : 0.0; }, 0.5);
  const SuvGrid g(v);
  ASSERT_TRUE(g.units().suv);
  const Quantitation q = quantify_closeup(closeup_3d({.center_mm = {0, 0, 0}, .size_mm = 60.0, .volumes = {"PET"}}), g);
  const int ball_voxels = count_within(n, sp, {0, 0, 0}, r);
  EXPECT_EQ(q.domain_voxels, size_t(count_within(n, sp, {0, 0, 0}, 30.0)));
  EXPECT_NEAR(q.suvmax, 5.0, 1e-4);
  EXPECT_NEAR(q.suvpeak, 5.0, 1e-4);  // the 1 cm^3 sphere fits inside the ball
  ASSERT_TRUE(q.has_lesion);
  EXPECT_NEAR(q.lesion.suvmean, 5.0, 1e-4);
  EXPECT_EQ(q.lesion.region.size(), size_t(ball_voxels));
  EXPECT_NEAR(q.lesion.mtv_ml, ball_voxels * 0.008, 1e-9);   // 2 mm voxels: 8 ul each
  EXPECT_NEAR(q.lesion.mtv_ml, 4.0 / 3.0 * kPi * r * r * r / 1000.0, 0.03 * 17.16);  // voxelised: within 3%
  EXPECT_NEAR(q.lesion.tlg, 5.0 * q.lesion.mtv_ml, 1e-3);
  // The absolute threshold above the ball's SUV leaves no lesion; below it, the same ball.
  QuantitationRequest req;
  req.threshold = parse_mtv_threshold("6", "t");
  EXPECT_TRUE(quantify_closeup(closeup_3d({.center_mm = {0, 0, 0}, .size_mm = 60.0, .volumes = {"PET"}}), g, req)
                  .lesion.region.empty());
  req.threshold = parse_mtv_threshold("2.5", "t");
  EXPECT_EQ(quantify_closeup(closeup_3d({.center_mm = {0, 0, 0}, .size_mm = 60.0, .volumes = {"PET"}}), g, req)
                .lesion.region.size(),
            size_t(ball_voxels));
}

TEST(Quantitation, DomainClipsTheBall) {
  // A 3D closeup of diameter 20 mm inside a ball of radius 16 mm: the lesion
  // is what the closeup shows, the voxels within 10 mm.
  const int n = 40;
  const double sp = 2.0;
  const Volume v = grid_volume(n, sp, [&](glm::dvec3 p) { return glm::length(p) <= 16.0 ? 4.0 : 0.0; }, 1.0);
  const Quantitation q =
      quantify_closeup(closeup_3d({.center_mm = {0, 0, 0}, .size_mm = 20.0, .volumes = {"PET"}}), SuvGrid(v));
  EXPECT_EQ(q.lesion.region.size(), size_t(count_within(n, sp, {0, 0, 0}, 10.0)));
}

TEST(Quantitation, PeakOfALinearFieldIsItsValueAtTheHighestCentre) {
  // SUV = 1 + 0.05 z: over a 3D domain of radius 11 mm about a voxel centre,
  // the highest centre is the voxel 10 mm above it (5 voxels of 2 mm), and
  // the peak sphere is symmetric about it.
  const int n = 40;
  const double sp = 2.0;
  const Volume v = grid_volume(n, sp, [](glm::dvec3 p) { return 1.0 + 0.05 * (p.z + 100.0); }, 1.0);
  const glm::dvec3 c(-1.0, 1.0, 3.0);  // a voxel centre (the grid's centres are odd mm)
  const Quantitation q =
      quantify_closeup(closeup_3d({.center_mm = c, .size_mm = 22.0, .volumes = {"PET"}}), SuvGrid(v));
  const double top = 1.0 + 0.05 * (c.z + 10.0 + 100.0);
  EXPECT_NEAR(q.suvmax, top, 1e-3);
  EXPECT_NEAR(q.suvpeak, top, 1e-3);
  EXPECT_NEAR(q.suvmax_mm.z, c.z + 10.0, 1e-9);  // one of the 9 voxels of the top layer
}

TEST(Quantitation, HalfMaxVolumeOfPartialVolumeSpheresIsTheSphereVolume) {
  // Each voxel holds the fraction of its 6^3 sub-samples inside the sphere
  // (partial volume): the voxels at or above half the maximum make up the
  // sphere's volume to within a few percent, at any position in the grid.
  const int n = 32;
  const double sp = 2.0;
  for (const auto& [r, shift] : {std::pair{8.0, glm::dvec3(0.3, -0.4, 0.7)}, {12.0, glm::dvec3(-0.9, 0.2, 0.0)},
                                 {15.0, glm::dvec3(0.5, 0.5, 0.5)}}) {
    const Volume v = grid_volume(
        n, sp,
        [&](glm::dvec3 p) {
          int in = 0;
          for (int a = 0; a < 6; ++a)
            for (int b = 0; b < 6; ++b)
              for (int d = 0; d < 6; ++d) {
                const glm::dvec3 s = p + (glm::dvec3(a, b, d) + 0.5) / 6.0 * sp - 0.5 * sp;
                in += glm::length(s - shift) <= r;
              }
          return 8.0 * in / 216.0;
        },
        1.0);
    QuantitationRequest req;
    req.peak = false;
    req.threshold = parse_mtv_threshold("50%", "t");
    const Quantitation q =
        quantify_closeup(closeup_3d({.center_mm = shift, .size_mm = 50.0, .volumes = {"PET"}}), SuvGrid(v), req);
    const double truth = 4.0 / 3.0 * kPi * r * r * r / 1000.0;
    EXPECT_NEAR(q.lesion.mtv_ml, truth, 0.05 * truth) << "r " << r;
    EXPECT_NEAR(q.suvmax, 8.0, 1e-3) << "r " << r;
  }
}

TEST(Quantitation, SliceMeasuresItsSlabNotTheSphereAroundIt) {
  // Ball A (SUV 6) on the slice plane, ball B (SUV 20) 14 mm above it: a 2D
  // axial closeup 60 mm wide with a 6 mm slab shows A only; a 3D closeup of
  // the same width sees both.
  const int n = 40;
  const double sp = 2.0;
  const Volume v = grid_volume(
      n, sp,
      [](glm::dvec3 p) {
        if (glm::length(p - glm::dvec3(-9, 1, 1)) <= 5.0) return 6.0;
        if (glm::length(p - glm::dvec3(9, 1, 15)) <= 5.0) return 20.0;
        return 1.0;
      },
      1.0);
  const SuvGrid g(v);
  const Quantitation slab = quantify_closeup(closeup_axial({1, 1, 1}, 60.0, 6.0), g);
  EXPECT_NEAR(slab.suvmax, 6.0, 1e-3);
  // 60 x 60 mm over 3 voxel layers (z = -1, 1, 3: within 3 mm of z = 1).
  EXPECT_EQ(slab.domain_voxels, size_t(31 * 31 * 3));
  // The sphere's domain holds both; its lesion is A, the basin at its
  // centre, and B is only the domain's maximum.
  const Quantitation sphere =
      quantify_closeup(closeup_3d({.center_mm = {1, 1, 1}, .size_mm = 60.0, .volumes = {"PET"}}), g);
  EXPECT_NEAR(sphere.suvmax, 6.0, 1e-3);
  EXPECT_NEAR(sphere.domain_suvmax, 20.0, 1e-3);
  // Centred in the background between them, nearer B: B is the lesion.
  EXPECT_NEAR(quantify_closeup(closeup_3d({.center_mm = {4, 1, 10}, .size_mm = 60.0, .volumes = {"PET"}}), g).suvmax,
              20.0, 1e-3);
  // A single-sample slice covers the one voxel layer it cuts.
  EXPECT_EQ(quantify_closeup(closeup_axial({1, 1, 1}, 60.0, 0.0), g).domain_voxels, size_t(31 * 31));

  // The label says the same (the frame's text pass).
  const PetScene ps(v);
  const Scene& scene = ps.scene;
  const SceneVolumes& vols = ps.vols;
  Closeup c2 = closeup_axial({1, 1, 1}, 60.0, 6.0);
  EXPECT_EQ(closeup_label(c2, scene, vols, 2.0), "PT  2.0x  SUVmax 6.0");
  EXPECT_EQ(closeup_label(closeup_3d({.center_mm = {1, 1, 1}, .size_mm = 60.0, .volumes = {"PET"}}), scene, vols, 2.0),
            "PT  2.0x  SUVmax 6.0");
  Closeup both = closeup_3d({.center_mm = {1, 1, 1}, .size_mm = 60.0, .volumes = {"PET"}});
  both.figures = std::vector<std::string>{"suvmax", "domain_suvmax"};
  EXPECT_EQ(closeup_label(both, scene, vols, 2.0), "PT  2.0x  SUVmax 6.0  domain SUVmax 20.0");
  c2.figures = std::vector<std::string>{"suvmax", "suvpeak", "mtv"};
  c2.annotation = "A";
  const Quantitation q2 = quantify_closeup(c2, g);
  char expect[128];
  std::snprintf(expect, sizeof expect, "PT  2.0x  SUVmax 6.0  SUVpeak %.1f  MTV %.1f ml\nA", q2.suvpeak,
                q2.lesion.mtv_ml);
  EXPECT_EQ(closeup_label(c2, scene, vols, 2.0), expect);
  c2.figures = std::vector<std::string>{};
  EXPECT_EQ(closeup_label(c2, scene, vols, 2.0), "PT  2.0x\nA");
}

// Three passes of a [1 2 1] / 4 filter along each axis (a blur of about 1.2
// voxels sigma, like a PET's point-spread function).
void blur(std::vector<float>& d, int n) {
  std::vector<float> t(d.size());
  for (int pass = 0; pass < 3; ++pass)
    for (int axis = 0; axis < 3; ++axis) {
      const size_t stride = axis == 0 ? 1 : axis == 1 ? size_t(n) : size_t(n) * n;
      for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
          for (int i = 0; i < n; ++i) {
            const int c = axis == 0 ? i : axis == 1 ? j : k;
            const size_t at = (size_t(k) * n + j) * n + i;
            const float lo = c > 0 ? d[at - stride] : d[at], hi = c + 1 < n ? d[at + stride] : d[at];
            t[at] = 0.25f * lo + 0.5f * d[at] + 0.25f * hi;
          }
      d.swap(t);
    }
}

TEST(Quantitation, LesionBesideAHotterOrganIsMeasuredWithoutIt) {
  // A lesion of SUV 6 (radius 5 mm) 4 mm from a "bladder" of SUV 40, both
  // blurred: 41% of the lesion's maximum lies far down the bladder's glow, so
  // growing from the maximum alone would run into the bladder. Its uptake
  // basin stops it: the MTV is within 35% of the same lesion's alone.
  const int n = 48;
  const double sp = 2.0, c = (n - 1) / 2.0;
  auto make = [&](bool with_bladder) {
    std::vector<float> d(size_t(n) * n * n);
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          const glm::dvec3 p = (glm::dvec3(i, j, k) - c) * sp;
          double s = 0.9;
          if (with_bladder && glm::length(p - glm::dvec3(20, 0, 0)) <= 15.0) s = 40.0;
          if (glm::length(p - glm::dvec3(-4, 0, 0)) <= 5.0) s = 6.0;
          d[(size_t(k) * n + j) * n + i] = float(s);
        }
    blur(d, n);
    glm::dmat4 a(1.0);
    for (int q = 0; q < 3; ++q) a[q][q] = sp;
    a[3] = glm::dvec4(-c * sp, -c * sp, -c * sp, 1.0);
    Volume v = make_volume<float>("PET", Modality::PT, {n, n, n}, a, d.data());
    v.suv_factor = 1.0;
    return v;
  };
  const Volume alone = make(false), beside = make(true);
  const Closeup k = closeup_3d(
      {.center_mm = {-4, 0, 0}, .size_mm = 60.0, .volumes = {"PET"}});  // the domain holds much of the bladder
  const Quantitation qa = quantify_closeup(k, SuvGrid(alone)), qb = quantify_closeup(k, SuvGrid(beside));
  EXPECT_GT(qb.domain_suvmax, 30.0);              // the domain's maximum is the bladder's
  EXPECT_LT(qb.suvmax, qb.domain_suvmax / 4.0);   // the lesion's SUVmax is its own
  EXPECT_EQ(qb.suvmax, qb.lesion.suvmax);
  // The label shows the lesion's SUVmax, not the bladder's.
  const PetScene ps(beside);
  char expect[64];
  std::snprintf(expect, sizeof expect, "PT  1.0x  SUVmax %.1f", qb.suvmax);
  EXPECT_EQ(closeup_label(k, ps.scene, ps.vols, 1.0), expect);
  // Centred in the background on the lesion's far side, the lesion is still the nearest uptake.
  EXPECT_EQ(
      quantify_closeup(closeup_3d({.center_mm = {-16, 0, 0}, .size_mm = 60.0, .volumes = {"PET"}}), SuvGrid(beside))
          .suvmax,
      qb.suvmax);
  EXPECT_NEAR(qb.lesion.suvmax, qa.lesion.suvmax, 0.35 * qa.lesion.suvmax);
  EXPECT_GT(qa.lesion.mtv_ml, 0.2);
  EXPECT_NEAR(qb.lesion.mtv_ml, qa.lesion.mtv_ml, 0.35 * qa.lesion.mtv_ml);
}

TEST(Quantitation, BasinsKeepPlateauNoiseTogetherAndValleysApart) {
  // Two balls of SUV 8 whose surfaces are 6 mm apart, values jittered by
  // +-4% (a plateau full of noise maxima), in a background that falls away
  // from them: two basins cover the balls, one each, and every voxel of a
  // ball lies in its ball's basin.
  const int n = 40;
  const double sp = 2.0;
  const Volume v = grid_volume(
      n, sp,
      [](glm::dvec3 p) {
        const double jitter = 1.0 + 0.04 * std::sin(12.9898 * p.x + 78.233 * p.y + 37.719 * p.z);
        const double da = glm::length(p - glm::dvec3(-11, 1, 1)) - 8.0, db = glm::length(p - glm::dvec3(13, 1, 1)) - 8.0;
        if (da <= 0 || db <= 0) return 8.0 * jitter;
        return 0.5 * std::exp(-std::min(da, db) / 20.0);  // falls away from the balls: no maxima of its own
      },
      1.0);
  const SuvGrid g(v);
  std::vector<size_t> hot;
  for (size_t i = 0; i < v.voxel_count(); ++i)
    if (g.suv(i) > 1.0) hot.push_back(i);
  const Basins b = find_basins(g, hot);
  ASSERT_EQ(b.max_voxel.size(), 2u);
  for (size_t i : hot) {
    const int ball = g.world(i).x < 0 ? 0 : 1;
    EXPECT_EQ(g.world(b.max_voxel[b.of(i)]).x < 0 ? 0 : 1, ball);
  }
  // Flooded through the background too, the two basins meet in the gap:
  // apart with their valley, merged when their maxima count as close.
  std::vector<size_t> all(v.voxel_count());
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  EXPECT_EQ(find_basins(g, all).max_voxel.size(), 2u);
  BasinOptions o;
  o.merge_mm = 40.0;
  EXPECT_EQ(find_basins(g, all, o).max_voxel.size(), 1u);
}

TEST(Quantitation, ThresholdsAndFiguresParse) {
  EXPECT_TRUE(parse_mtv_threshold("41%", "t").relative);
  EXPECT_NEAR(parse_mtv_threshold("41%", "t").value, 0.41, 1e-12);
  EXPECT_FALSE(parse_mtv_threshold("2.5", "t").relative);
  EXPECT_EQ(mtv_threshold_name(parse_mtv_threshold("2.5", "t")), "SUV 2.5");
  EXPECT_EQ(error_of([] { parse_mtv_threshold("abc", "--mtv-threshold"); }),
            "--mtv-threshold 'abc' must be a percentage of SUVmax (41%) or an SUV (2.5)");
  EXPECT_EQ(error_of([] { parse_mtv_threshold("0%", "--mtv-threshold"); }),
            "--mtv-threshold '0%' must be in (0%, 100%]");
  const std::string session = R"({"closeup_session": 1,
    "volumes": [{"name": "PET", "path": "pet.nii", "modality": "PT"}],
    "closeups": [{"kind": "3d", "volumes": ["PET"], "center_mm": [0, 0, 0], "figures": ["suvmax", "tlg"]},
                 {"kind": "3d", "volumes": ["PET"], "center_mm": [0, 0, 0], "figures": ["suvmin"]}]})";
  EXPECT_EQ(error_of([&] { parse_session(session, "", "s.json", false); }),
            "s.json: closeups[1].figures[0]: unknown figure 'suvmin' (expected suvmax, suvpeak, suvmean, mtv, tlg or domain_suvmax)");
  std::string one = session;
  one.erase(one.find(",\n                 {\"kind\": \"3d\", \"volumes\": [\"PET\"], \"center_mm\": [0, 0, 0], \"figures\": [\"suvmin\"]}"),
            std::string::npos);
  one += "]}";
  const Scene s = parse_session(one, "", "s.json", false);
  ASSERT_TRUE(s.closeups[0].figures);
  EXPECT_EQ(*s.closeups[0].figures, (std::vector<std::string>{"suvmax", "tlg"}));
  const Scene back = parse_session(session_to_json(s, ""), "", "s.json", false);
  EXPECT_EQ(*back.closeups[0].figures, (std::vector<std::string>{"suvmax", "tlg"}));
}

TEST(Quantitation, TableHasOneRowPerCloseup) {
  const Volume v = grid_volume(24, 2.0, [](glm::dvec3 p) { return glm::length(p) <= 6.0 ? 5.0 : 1.0; }, 1.0);
  Scene scene;
  VolumeStyle pet, ct;
  pet.name = "PET";
  pet.modality = Modality::PT;
  ct.name = "CT";
  ct.modality = Modality::CT;
  scene.volumes = {pet, ct};
  scene.closeups.push_back(closeup_3d({.center_mm = {1, 1, 1}, .size_mm = 30.0, .volumes = {"PET"}}));
  Closeup c = closeup_3d({.center_mm = {1, 1, 1}, .size_mm = 30.0, .volumes = {"PET"}});
  c.volumes = {"CT"};
  scene.closeups.push_back(c);
  const auto rows = closeup_rows(scene, [&](const std::string& n) { return n == "PET" ? &v : nullptr; }, {});
  const std::string csv = rows_csv(rows);
  const std::string header = "closeup,kind,volume,suvmax,suvpeak,suvmean,mtv_ml,tlg,domain_suvmax\n";
  ASSERT_EQ(csv.substr(0, header.size()), header);
  EXPECT_EQ(csv.substr(csv.find("\n1,")), "\n1,3d,,,,,,,\n");
  EXPECT_EQ(csv.substr(header.size(), 13), "0,3d,PET,5.00");
  const std::string row0 = csv.substr(header.size(), csv.find("\n1,") - header.size());
  EXPECT_EQ(row0.substr(row0.rfind(',')), ",5.000");  // the domain's maximum is the ball's
}

}  // namespace
}  // namespace closeup
