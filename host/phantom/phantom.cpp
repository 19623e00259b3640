#include "host/phantom/phantom.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>

#include <glm/gtc/matrix_transform.hpp>

#include "host/core/error.h"

namespace closeup {
namespace {

// ---------------------------------------------------------------------------
// Tissues: one label per voxel, and each modality's value per label.

enum Tissue : uint8_t {
  kAir, kFat, kSoft, kLung, kAirway, kCortical, kCancellous, kDisc, kRib, kBrain, kCsf,
  kMyocardium, kBlood, kLiver, kStomach, kSpleen, kKidney, kUrine, kPelvicBone,
  kTissueCount  // lesion n has label kTissueCount + n
};

struct TissueValues {
  int hu;       // CT, Hounsfield units
  double suv;   // PET uptake, body-weight SUV (before blur)
  double t1;    // MR, T1-weighted signal (arbitrary units, fat brightest)
};

constexpr TissueValues kTissues[kTissueCount] = {
    /* air        */ {-1000, 0.0, 0},
    /* fat        */ {-100, 0.5, 900},
    /* soft       */ {40, 0.9, 450},
    /* lung       */ {-850, 0.35, 30},
    /* airway     */ {-1000, 0.0, 0},
    /* cortical   */ {1000, 0.6, 40},
    /* cancellous */ {700, 1.5, 600},   // fatty marrow: bright on T1
    /* disc       */ {90, 0.8, 300},
    /* rib        */ {800, 0.8, 80},
    /* brain      */ {35, 7.0, 520},
    /* csf        */ {8, 0.5, 150},
    /* myocardium */ {40, 4.5, 480},
    /* blood      */ {50, 1.6, 250},
    /* liver      */ {60, 2.5, 600},    // liver is a little brighter than muscle on T1
    /* stomach    */ {25, 1.5, 180},    // fluid-filled
    /* spleen     */ {45, 2.0, 420},
    /* kidney     */ {35, 4.0, 400},
    /* urine      */ {10, 40.0, 100},   // FDG is excreted: the hottest spot
    /* pelvicbone */ {700, 1.2, 550},
};
// Lesions: soft-tissue density, hypointense on T1; uptake from the lesion.
constexpr int kLesionHu = 45;
constexpr double kLesionT1 = 350;

// ---------------------------------------------------------------------------
// Anatomy (world mm, RAS+: +x patient right, +y anterior, +z superior).
// The CT/PET box spans x, y in [-250, 250] and z in [-243, 243]: head top
// at z = 238, shoulders at z ~ 65, diaphragm at z ~ -70, bladder at the
// bottom. The body is shortened (486 mm from vertex to pelvis) but every
// organ keeps a plausible size and place.

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Organ {
  const char* name;
  glm::dvec3 at;
};
// Points well inside each structure (see phantom_organ_center_mm); the
// shapes below are placed relative to them.
const Organ kOrgans[] = {
    {"brain", {0, 35, 185}},          // clear of the ventricles (x +-9, y +-20)
    {"skull", {0, 0, 229.5}},         // between brain top (226) and skull top (233)
    {"heart", {-20, 30, -30}},        // blood pool; myocardium is its 12 mm rim
    {"lung_right", {85, -25, -20}},
    {"lung_left", {-80, 0, -10}},
    {"liver", {65, 10, -90}},
    {"stomach", {-60, 40, -90}},
    {"spleen", {-100, -35, -90}},
    {"kidney_right", {62, -55, -128}},
    {"kidney_left", {-62, -55, -118}},
    {"bladder", {0, 35, -212}},
    {"aorta", {-12, -45, -80}},
    {"vertebra", {0, -75, -120}},     // mid-body of a lumbar vertebra (see classify_spine)
    {"fat", {0, 112.5, -100}},        // subcutaneous fat is y in [105, 120] here
    {"soft_tissue", {0, 70, -100}},   // anterior abdominal wall and gut: plain soft tissue
};

glm::dvec3 organ(const char* name) { return phantom_organ_center_mm(name); }

// Figure 1's three tumours (throat, chest, abdomen) and section 5's small
// spot beside the bladder: its edge is about 5 mm from the bladder wall, so
// after the PET blur it merges with the bladder's glow in a slice.
const std::vector<Lesion>& lesion_table() {
  static const std::vector<Lesion> lesions = {
      {"throat", {-25, 12, 95}, 9.0, 12.0},
      {"chest", {78, 5, 5}, 14.0, 10.0},          // in the right lung
      {"abdomen", {-25, 45, -150}, 12.0, 9.0},
      {"bladder_adjacent", {-48, 28, -218}, 5.0, 6.0},
  };
  return lesions;
}

// A shape paints one label over the samples of a row that it covers, in
// painter's order. `box` clips it exactly and bounds it; a quadric shape is
// additionally an axis-aligned ellipsoid (or, with inv_semi.z = 0, an
// elliptic cylinder along z); a classified shape decides per sample.
struct Shape {
  uint8_t label = kAir;
  Box3 box;
  bool quadric = false;
  glm::dvec3 center{0.0}, inv_semi{0.0};
  int (*classify)(const glm::dvec3&) = nullptr;  // label, or -1 for "not here"
};

Box3 all_space() { return {glm::dvec3(-kInf), glm::dvec3(kInf)}; }

Shape ellipsoid(uint8_t label, glm::dvec3 c, glm::dvec3 semi, Box3 clip = all_space()) {
  Shape s;
  s.label = label;
  s.quadric = true;
  s.center = c;
  s.inv_semi = 1.0 / semi;
  s.box = {glm::max(clip.lo, c - semi), glm::min(clip.hi, c + semi)};
  return s;
}

Shape cylinder_z(uint8_t label, glm::dvec2 c, glm::dvec2 semi, double z_lo, double z_hi) {
  Shape s = ellipsoid(label, {c, 0.0}, {semi, 1.0});
  s.inv_semi.z = 0.0;
  s.box.lo.z = z_lo;
  s.box.hi.z = z_hi;
  return s;
}

Shape box(uint8_t label, glm::dvec3 lo, glm::dvec3 hi) {
  Shape s;
  s.label = label;
  s.box = {lo, hi};
  return s;
}

Box3 above(double z) { return {glm::dvec3(-kInf, -kInf, z), glm::dvec3(kInf)}; }

// The vertebral column: its axis runs at y = -75 in the trunk and bends
// forward to y = -30 in the neck, thinning from 18 to 11 mm radius.
// Vertebral bodies (cancellous bone in a 2.5 mm cortex and end plates)
// alternate with discs: pitch 26 mm (20 mm body) below z = 40, 16 mm
// (12 mm body) in the neck.
int classify_spine(const glm::dvec3& p) {
  const double z = p.z;
  const double yc = z <= 0 ? -75.0 : z >= 90 ? -30.0 : -75.0 + z / 90 * 45;
  const double r = z <= 20 ? 18.0 : z >= 90 ? 11.0 : 18.0 - (z - 20) / 70 * 7;
  const double dy = p.y - yc;
  const double rr = std::sqrt(p.x * p.x + dy * dy);
  if (rr > r) return -1;
  double phase, body;
  if (z < 40) {
    phase = std::fmod(z + 260.0, 26.0);  // z >= -250 keeps the argument positive
    body = 20;
  } else {
    phase = std::fmod(z - 40.0, 16.0);
    body = 12;
  }
  if (phase >= body) return kDisc;
  if (rr > r - 2.5 || phase < 1.5 || phase > body - 1.5) return kCortical;
  return kCancellous;
}
const Box3 kSpineBox = {{-18, -93, -250}, {18, -19, 138}};

// Eight rib levels: 4 mm (radius) tubes along the ellipse (145, 98) mm about the
// trunk axis, dropping 0.2 mm per mm towards the front, open at the front
// (costal cartilage) and beside the spine.
constexpr double kTopRibZ = 45, kRibPitch = 15, kRibRadius = 4;
int classify_ribs(const glm::dvec3& p) {
  if (p.y > 70 || (p.y < 0 && std::fabs(p.x) < 22)) return -1;
  const double u = p.x / 145.0, v = p.y / 98.0;
  const double rho = std::sqrt(u * u + v * v);
  if (rho < 0.9 || rho > 1.1) return -1;
  // In-plane distance to the ellipse, to first order in (rho - 1).
  const double dxy = (rho - 1) * std::sqrt(p.x * p.x + p.y * p.y) / rho;
  if (std::fabs(dxy) > kRibRadius) return -1;
  const double w = p.z + 0.2 * (p.y + 98);  // the rib level's height at the back
  const double m = std::clamp(std::round((kTopRibZ - w) / kRibPitch), 0.0, 7.0);
  const double dz = w - (kTopRibZ - kRibPitch * m);
  return dxy * dxy + dz * dz <= kRibRadius * kRibRadius ? kRib : -1;
}
const Box3 kRibBox = {{-151, -104, kTopRibZ - 7 * kRibPitch - 40}, {151, 71, kTopRibZ + 7}};

// The whole patient in painter's order (later shapes win).
std::vector<Shape> anatomy() {
  std::vector<Shape> s;
  // Trunk: 340 x 240 mm elliptic cylinder, 15 mm of subcutaneous fat,
  // rounded shoulders (half-ellipsoid caps) above z = 40.
  s.push_back(cylinder_z(kFat, {0, 0}, {170, 120}, -250, 40));
  s.push_back(ellipsoid(kFat, {0, 0, 40}, {170, 120, 28}, above(40)));
  s.push_back(cylinder_z(kSoft, {0, 0}, {155, 105}, -250, 40));
  s.push_back(ellipsoid(kSoft, {0, 0, 40}, {155, 105, 18}, above(40)));
  // Neck and head.
  s.push_back(cylinder_z(kFat, {0, -10}, {52, 55}, 35, 150));
  s.push_back(cylinder_z(kSoft, {0, -10}, {46, 49}, 35, 150));
  s.push_back(ellipsoid(kSoft, {0, 0, 176}, {72, 90, 62}));
  s.push_back(cylinder_z(kAirway, {0, 20}, {9, 9}, 0, 125));
  // Abdomen: liver on the patient's right (+x), stomach and spleen on the
  // left, kidneys posterior (the right one a little lower). The lungs are
  // painted over their tops: the diaphragm's dome.
  s.push_back(ellipsoid(kLiver, organ("liver"), {80, 85, 55}));
  s.push_back(ellipsoid(kStomach, organ("stomach"), {40, 35, 35}));
  s.push_back(ellipsoid(kSpleen, organ("spleen"), {30, 40, 42}));
  s.push_back(ellipsoid(kKidney, organ("kidney_right"), {26, 24, 36}));
  s.push_back(ellipsoid(kKidney, organ("kidney_left"), {26, 24, 36}));
  // Chest.
  s.push_back(ellipsoid(kLung, {80, 0, -10}, {62, 85, 62}));
  s.push_back(ellipsoid(kLung, {-80, 0, -10}, {58, 85, 60}));  // smaller: the heart sits left
  s.push_back(ellipsoid(kMyocardium, organ("heart"), {50, 45, 42}));
  s.push_back(ellipsoid(kBlood, organ("heart"), {38, 33, 30}));
  s.push_back(cylinder_z(kBlood, {-12, -45}, {12, 12}, -175, 0));  // aorta
  // Pelvis: iliac wings, femoral heads, bladder low on the midline.
  for (double side : {-1.0, 1.0}) {
    s.push_back(ellipsoid(kPelvicBone, {side * 100, -25, -198}, {24, 48, 34}));
    s.push_back(ellipsoid(kPelvicBone, {side * 85, 10, -236}, {20, 20, 20}));
  }
  s.push_back(ellipsoid(kUrine, organ("bladder"), {40, 33, 26}));
  // Bones over the soft organs.
  Shape spine;
  spine.box = kSpineBox;
  spine.classify = classify_spine;
  s.push_back(spine);
  s.push_back(box(kRib, {-14, 88, -50}, {14, 100, 35}));  // sternum
  Shape ribs;
  ribs.box = kRibBox;
  ribs.classify = classify_ribs;
  s.push_back(ribs);
  // Skull (7 mm vault, a 6 mm base plate at z 128..134) and brain with two
  // small ventricles.
  s.push_back(ellipsoid(kCortical, {0, 0, 176}, {66, 84, 57}, above(128)));
  s.push_back(ellipsoid(kBrain, {0, 0, 176}, {59, 77, 50}, above(134)));
  for (double side : {-1.0, 1.0}) s.push_back(ellipsoid(kCsf, {side * 9, 0, 180}, {5, 20, 11}));
  // Lesions last: they replace whatever tissue they sit in.
  const std::vector<Lesion>& lesions = lesion_table();
  for (size_t n = 0; n < lesions.size(); ++n)
    s.push_back(ellipsoid(uint8_t(kTissueCount + n), lesions[n].center_mm,
                          glm::dvec3(lesions[n].radius_mm)));
  return s;
}

// Parameter interval [t0, t1] of the line p0 + t d inside the shape's box
// and quadric; false when the line misses it.
bool clip_line(const Shape& s, glm::dvec3 p0, glm::dvec3 d, double& t0, double& t1) {
  t0 = -kInf;
  t1 = kInf;
  for (int a = 0; a < 3; ++a) {
    if (std::fabs(d[a]) < 1e-12) {
      if (p0[a] < s.box.lo[a] || p0[a] > s.box.hi[a]) return false;
      continue;
    }
    double ta = (s.box.lo[a] - p0[a]) / d[a], tb = (s.box.hi[a] - p0[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (t0 > t1) return false;
  if (!s.quadric) return true;
  // |(p0 + t d - c) / semi|^2 <= 1: A t^2 + 2 B t + C <= 0.
  const glm::dvec3 q0 = (p0 - s.center) * s.inv_semi, qd = d * s.inv_semi;
  const double A = glm::dot(qd, qd), B = glm::dot(q0, qd), C = glm::dot(q0, q0) - 1;
  if (A < 1e-300) return C <= 0;  // a line along a cylinder's axis
  const double disc = B * B - A * C;
  if (disc < 0) return false;
  const double root = std::sqrt(disc);
  t0 = std::max(t0, (-B - root) / A);
  t1 = std::min(t1, (-B + root) / A);
  return t0 <= t1;
}

// Labels of the n samples p0 + i d, i = 0..n-1.
void paint_row(const std::vector<Shape>& shapes, glm::dvec3 p0, glm::dvec3 d, int n, uint8_t* out) {
  std::fill(out, out + n, uint8_t(kAir));
  for (const Shape& s : shapes) {
    double t0, t1;
    if (!clip_line(s, p0, d, t0, t1)) continue;
    const int i0 = int(std::max(0.0, std::ceil(t0)));
    const int i1 = int(std::min(double(n - 1), std::floor(t1)));
    if (i0 > i1) continue;
    if (!s.classify) {
      std::fill(out + i0, out + i1 + 1, s.label);
      continue;
    }
    for (int i = i0; i <= i1; ++i) {
      const int l = s.classify(p0 + d * double(i));
      if (l >= 0) out[i] = uint8_t(l);
    }
  }
}

// Per-label values of one modality, lesions included.
std::vector<double> suv_table() {
  std::vector<double> t;
  for (const TissueValues& v : kTissues) t.push_back(v.suv);
  for (const Lesion& l : lesion_table()) t.push_back(l.suv);
  return t;
}

// ---------------------------------------------------------------------------
// Deterministic noise: a hash of the voxel index, no global state.

uint64_t mix64(uint64_t x) {  // splitmix64's finaliser
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Roughly standard normal (sum of four uniforms, unit variance, |g| < 3.5).
double hash_gauss(uint64_t voxel, uint64_t stream) {
  const uint64_t h = mix64(voxel * 4 + stream);
  double sum = 0;
  for (int c = 0; c < 4; ++c) sum += (double((h >> (16 * c)) & 0xffff) + 0.5) / 65536.0;
  return (sum - 2.0) * std::sqrt(3.0);
}

// ---------------------------------------------------------------------------
// Grids.

PhantomGrid axis_aligned_grid(glm::ivec3 full_dims, glm::dvec3 extent_mm, double scale) {
  PhantomGrid g;
  for (int a = 0; a < 3; ++a) g.dims[a] = std::max(2, int(std::lround(full_dims[a] * scale)));
  const glm::dvec3 sp = extent_mm / glm::dvec3(g.dims);
  g.index_to_world = glm::dmat4(1.0);
  for (int a = 0; a < 3; ++a) {
    g.index_to_world[a][a] = sp[a];
    g.index_to_world[3][a] = -0.5 * (g.dims[a] - 1) * sp[a];  // box centred on the origin
  }
  return g;
}

// ---------------------------------------------------------------------------
// Volumes.

Volume make_ct(const PhantomGrid& g, const std::vector<Shape>& shapes) {
  std::vector<int16_t> hu_of;
  for (const TissueValues& v : kTissues) hu_of.push_back(int16_t(v.hu));
  for (size_t n = 0; n < lesion_table().size(); ++n) hu_of.push_back(kLesionHu);

  const glm::ivec3 n = g.dims;
  std::vector<int16_t> raw(size_t(n.x) * n.y * n.z);
  std::vector<uint8_t> labels(n.x);
  const glm::dvec3 d(g.index_to_world[0]);
  for (int k = 0; k < n.z; ++k)
    for (int j = 0; j < n.y; ++j) {
      const glm::dvec3 p0(g.index_to_world * glm::dvec4(0, j, k, 1));
      paint_row(shapes, p0, d, n.x, labels.data());
      int16_t* row = &raw[(size_t(k) * n.y + j) * n.x];
      for (int i = 0; i < n.x; ++i) row[i] = hu_of[labels[i]];
    }
  Volume v = make_volume<int16_t>("phantom CT", Modality::CT, n, g.index_to_world, raw.data());
  v.units = "HU";
  return v;
}

// One separable pass of a normalised Gaussian (sigma in voxels) along one
// axis, clamped at the edges.
void blur_axis(std::vector<float>& data, glm::ivec3 n, int axis, double sigma) {
  const int radius = std::max(1, int(std::ceil(3 * sigma)));
  std::vector<double> w(2 * radius + 1);
  double sum = 0;
  for (int r = -radius; r <= radius; ++r) sum += w[r + radius] = std::exp(-0.5 * r * r / (sigma * sigma));
  for (double& x : w) x /= sum;

  const size_t stride = axis == 0 ? 1 : axis == 1 ? size_t(n.x) : size_t(n.x) * n.y;
  const int len = n[axis];
  std::vector<float> line(len);
  const glm::ivec3 other = axis == 0 ? glm::ivec3(1, n.y, n.z)
                         : axis == 1 ? glm::ivec3(n.x, 1, n.z) : glm::ivec3(n.x, n.y, 1);
  for (int c = 0; c < other.z; ++c)
    for (int b = 0; b < other.y; ++b)
      for (int a = 0; a < other.x; ++a) {
        const size_t base = (size_t(c) * n.y + b) * n.x + a;
        for (int t = 0; t < len; ++t) line[t] = data[base + t * stride];
        for (int t = 0; t < len; ++t) {
          double acc = 0;
          for (int r = -radius; r <= radius; ++r) acc += w[r + radius] * line[std::clamp(t + r, 0, len - 1)];
          data[base + t * stride] = float(acc);
        }
      }
}

Volume make_pet(const PhantomGrid& g, const std::vector<Shape>& shapes) {
  const std::vector<double> suv = suv_table();
  const glm::ivec3 n = g.dims;
  const glm::dvec3 sp(glm::length(glm::dvec3(g.index_to_world[0])), glm::length(glm::dvec3(g.index_to_world[1])),
                      glm::length(glm::dvec3(g.index_to_world[2])));
  // Partial volume: each voxel averages sub-samples about 1.3 mm apart (at
  // least 3 per axis), so small lesions keep their total uptake at any scale.
  glm::ivec3 sub;
  for (int a = 0; a < 3; ++a) sub[a] = std::clamp(int(std::ceil(sp[a] / 1.35)), 3, 16);
  const double inv_count = 1.0 / (double(sub.x) * sub.y * sub.z);

  std::vector<float> act(size_t(n.x) * n.y * n.z);  // SUV
  std::vector<uint8_t> labels(size_t(n.x) * sub.x);
  std::vector<double> acc(n.x);
  const glm::dvec3 d = glm::dvec3(g.index_to_world[0]) / double(sub.x);
  for (int k = 0; k < n.z; ++k)
    for (int j = 0; j < n.y; ++j) {
      std::fill(acc.begin(), acc.end(), 0.0);
      for (int c = 0; c < sub.z; ++c)
        for (int b = 0; b < sub.y; ++b) {
          const double y = j - 0.5 + (b + 0.5) / sub.y, z = k - 0.5 + (c + 0.5) / sub.z;
          const glm::dvec3 p0(g.index_to_world * glm::dvec4(-0.5 + 0.5 / sub.x, y, z, 1));
          paint_row(shapes, p0, d, n.x * sub.x, labels.data());
          for (int i = 0; i < n.x; ++i)
            for (int u = 0; u < sub.x; ++u) acc[i] += suv[labels[i * sub.x + u]];
        }
      float* row = &act[(size_t(k) * n.y + j) * n.x];
      for (int i = 0; i < n.x; ++i) row[i] = float(acc[i] * inv_count);
    }

  const double sigma_mm = kPhantomPetFwhmMm / (2 * std::sqrt(2 * std::log(2.0)));
  for (int a = 0; a < 3; ++a) blur_axis(act, n, a, sigma_mm / sp[a]);

  // 5% multiplicative noise after the blur, then SUV -> Bq/ml.
  const double suv_factor = kPhantomWeightKg * 1000.0 / kPhantomInjectedDoseBq;
  for (size_t i = 0; i < act.size(); ++i) {
    const double s = std::max(0.0, act[i] * (1.0 + 0.05 * hash_gauss(i, 1)));
    act[i] = float(s / suv_factor);
  }
  Volume v = make_volume<float>("phantom PET", Modality::PT, n, g.index_to_world, act.data());
  v.units = "Bq/ml";
  v.suv_factor = suv_factor;
  return v;
}

Volume make_mr(const PhantomGrid& g, const std::vector<Shape>& shapes) {
  std::vector<double> t1_of;
  for (const TissueValues& v : kTissues) t1_of.push_back(v.t1);
  for (size_t n = 0; n < lesion_table().size(); ++n) t1_of.push_back(kLesionT1);

  const glm::ivec3 n = g.dims;
  std::vector<uint16_t> raw(size_t(n.x) * n.y * n.z);
  std::vector<uint8_t> labels(n.x);
  const glm::dvec3 d(g.index_to_world[0]);
  // Magnitude images carry Rician noise: |signal + complex Gaussian|.
  constexpr double kSigma = 8.0;
  for (int k = 0; k < n.z; ++k)
    for (int j = 0; j < n.y; ++j) {
      const glm::dvec3 p0(g.index_to_world * glm::dvec4(0, j, k, 1));
      paint_row(shapes, p0, d, n.x, labels.data());
      const size_t base = (size_t(k) * n.y + j) * n.x;
      for (int i = 0; i < n.x; ++i) {
        const double re = t1_of[labels[i]] + kSigma * hash_gauss(base + i, 2);
        const double im = kSigma * hash_gauss(base + i, 3);
        raw[base + i] = uint16_t(std::clamp(std::lround(std::sqrt(re * re + im * im)), 0L, 65535L));
      }
    }
  Volume v = make_volume<uint16_t>("phantom MR", Modality::MR, n, g.index_to_world, raw.data());
  return v;
}

}  // namespace

PhantomGrids phantom_grids(double scale) {
  if (!std::isfinite(scale) || !(scale > 0.0) || scale > 2.0) {
    std::ostringstream s;
    s << "phantom: scale " << scale << " must be in (0, 2]";
    throw Error(s.str());
  }
  PhantomGrids g;
  // CT and PET cover the same 500 x 500 x 486 mm box, as one PET/CT scanner.
  g.ct = axis_aligned_grid({512, 512, 162}, {500, 500, 486}, scale);
  g.pet = axis_aligned_grid({128, 128, 162}, {500, 500, 486}, scale);
  // MR: its own 384 x 384 x 360 mm field of view (neck to pelvis), rotated
  // 7 degrees about z and 3 about x and shifted, as a separately acquired
  // scan registered to the same patient.
  const PhantomGrid mr_axes = axis_aligned_grid({256, 256, 120}, {384, 384, 360}, scale);
  const glm::dmat4 rot = glm::rotate(glm::dmat4(1.0), glm::radians(7.0), glm::dvec3(0, 0, 1)) *
                         glm::rotate(glm::dmat4(1.0), glm::radians(3.0), glm::dvec3(1, 0, 0));
  g.mr.dims = mr_axes.dims;
  g.mr.index_to_world = glm::translate(glm::dmat4(1.0), glm::dvec3(4, -6, -65)) * rot * mr_axes.index_to_world;
  return g;
}

std::vector<Lesion> phantom_lesions() { return lesion_table(); }

glm::dvec3 phantom_organ_center_mm(const std::string& name) {
  for (const Organ& o : kOrgans)
    if (name == o.name) return o.at;
  std::string known;
  for (const Organ& o : kOrgans) known += std::string(known.empty() ? "" : ", ") + o.name;
  throw Error("phantom: unknown organ '" + name + "' (expected " + known + ")");
}

glm::dvec3 phantom_bladder_center_mm() { return phantom_organ_center_mm("bladder"); }

Phantom make_phantom(double scale) {
  const PhantomGrids grids = phantom_grids(scale);
  const std::vector<Shape> shapes = anatomy();
  Phantom p;
  p.ct = make_ct(grids.ct, shapes);
  p.pet = make_pet(grids.pet, shapes);
  p.mr = make_mr(grids.mr, shapes);
  p.lesions = lesion_table();
  p.patient_weight_kg = kPhantomWeightKg;
  p.injected_dose_bq = kPhantomInjectedDoseBq;
  return p;
}

}  // namespace closeup
