#include "host/phantom/phantom.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <thread>

#include <glm/gtc/matrix_transform.hpp>

#include "host/core/error.h"
#include "host/phantom/random.h"

namespace closeup {
namespace {

// ---------------------------------------------------------------------------
// Tissues: one label per sample, and each modality's value per label.

enum Tissue : uint8_t {
  kAir,          // outside the body: exactly -1000 HU, no noise
  kGas,          // inside the body: airways, bowel gas
  kSkin, kFat, kMuscle, kSoft, kLung,
  kCortical, kMarrow, kDisc, kCartilage, kCord, kCsf, kGray, kWhite,
  kHeartWall, kMyocardium, kBlood, kLiver, kSpleen, kKidney, kRenalPelvis, kUreter, kUrine,
  kStomachWall, kStomachContent, kBowelWall, kBowelContent, kStool,
  kTissueCount  // lesion n has label kTissueCount + n
};

struct TissueValues {
  int hu;          // CT, Hounsfield units (portal-venous contrast: blood, liver, kidney enhance)
  double texture;  // CT, amplitude (HU) of the tissue's smooth texture
  double suv;      // PET uptake, body-weight SUV (before blur)
  double t1;       // MR, T1-weighted signal (arbitrary units, fat brightest)
};

constexpr TissueValues kTissues[kTissueCount] = {
    /* air          */ {-1000, 0, 0.0, 0},
    /* gas          */ {-990, 0, 0.0, 0},
    /* skin         */ {30, 4, 0.6, 380},
    /* fat          */ {-100, 6, 0.4, 900},
    /* muscle       */ {50, 6, 0.8, 380},
    /* soft         */ {35, 6, 0.7, 420},     // neck and visceral soft tissue
    /* lung         */ {-860, 30, 0.35, 30},
    /* cortical     */ {1200, 60, 0.4, 40},   // dark on T1
    /* marrow       */ {400, 50, 1.0, 650},   // cancellous bone, fatty marrow: bright on T1
    /* disc         */ {90, 5, 0.5, 250},
    /* cartilage    */ {120, 8, 0.5, 300},    // costal cartilage
    /* cord         */ {35, 3, 1.5, 480},
    /* csf          */ {8, 2, 0.3, 120},
    /* gray         */ {40, 3, 9.0, 420},
    /* white        */ {28, 3, 4.0, 560},     // white matter brighter than gray on T1
    /* heart wall   */ {80, 5, 1.5, 420},     // atria and right ventricle: little FDG
    /* myocardium   */ {90, 5, 5.0, 420},     // the left ventricle's wall: hot
    /* blood        */ {170, 5, 1.6, 200},    // the blood pool
    /* liver        */ {100, 5, 2.0, 600},    // a little brighter than muscle on T1
    /* spleen       */ {110, 5, 1.8, 400},
    /* kidney       */ {160, 8, 4.0, 380},
    /* renal pelvis */ {10, 2, 8.0, 100},     // urine in the collecting system
    /* ureter       */ {10, 2, 4.0, 100},     // thin: its blurred peak stays under SUV 2.5
    /* urine        */ {10, 2, 40.0, 100},    // FDG is excreted: the hottest spot
    /* stomach wall */ {60, 5, 1.8, 400},
    /* stomach cont */ {10, 3, 0.3, 120},
    /* bowel wall   */ {60, 5, 1.6, 400},
    /* bowel cont   */ {15, 4, 0.6, 150},
    /* stool        */ {-40, 40, 0.8, 300},
};
// Lesions: soft-tissue density, hypointense on T1; uptake from the lesion.
constexpr int kLesionHu = 45;
constexpr double kLesionT1 = 350;
constexpr int kLabelCount = kTissueCount + kMaxPhantomLesions;
static_assert(kLabelCount <= 64, "labels are bits of a 64-bit mask");

// ---------------------------------------------------------------------------
// Primitives: implicit shapes in world mm (RAS+: +x patient right, +y
// anterior, +z superior), each painting one label in painter's order.

constexpr double kInf = std::numeric_limits<double>::infinity();
using LabelMask = uint64_t;
constexpr LabelMask kAnyLabel = ~LabelMask(0);
constexpr LabelMask bit(int label) { return LabelMask(1) << label; }

enum class Kind : uint8_t {
  kQuadric,   // |R (p - c) / semi|^2 <= 1 within `box` (inv_semi.z = 0: a cylinder)
  kCapsule,   // within radius r0..r1 (linear along it) of the segment a..b
  kRoundBox,  // a box of half-size `semi` in the frame R, corners rounded by r0
};

struct Primitive {
  Kind kind = Kind::kQuadric;
  uint8_t label = kAir;
  LabelMask over = kAnyLabel;  // labels it may replace (vessels only in lung, ...)
  Box3 box;                    // world bounds, clipping the shape exactly
  glm::dvec3 c{0.0}, inv_semi{0.0}, semi{0.0};
  glm::dmat3 rot{1.0};         // world -> shape frame
  glm::dvec3 a{0.0}, ab{0.0};
  double inv_ab2 = 0, r0 = 0, r1 = 0;

  bool contains(const glm::dvec3& p) const {
    switch (kind) {
      case Kind::kQuadric: {
        const glm::dvec3 q = rot * (p - c) * inv_semi;
        return glm::dot(q, q) <= 1.0;
      }
      case Kind::kCapsule: {
        const glm::dvec3 ap = p - a;
        const double t = std::clamp(glm::dot(ap, ab) * inv_ab2, 0.0, 1.0);
        const glm::dvec3 e = ap - ab * t;
        const double r = r0 + (r1 - r0) * t;
        return glm::dot(e, e) <= r * r;
      }
      case Kind::kRoundBox: {
        const glm::dvec3 q = glm::abs(rot * (p - c)) - semi;
        const glm::dvec3 out = glm::max(q, glm::dvec3(0.0));
        return std::sqrt(glm::dot(out, out)) + std::min(std::max(q.x, std::max(q.y, q.z)), 0.0) <= r0;
      }
    }
    return false;
  }
};

Box3 all_space() { return {glm::dvec3(-kInf), glm::dvec3(kInf)}; }
Box3 intersect(const Box3& a, const Box3& b) { return {glm::max(a.lo, b.lo), glm::min(a.hi, b.hi)}; }
Box3 z_range(double lo, double hi) { return {glm::dvec3(-kInf, -kInf, lo), glm::dvec3(kInf, kInf, hi)}; }

// Rotation taking world vectors into a frame turned by `deg` about `axis`.
glm::dmat3 frame(double deg, glm::dvec3 axis) {
  return glm::transpose(glm::dmat3(glm::rotate(glm::dmat4(1.0), glm::radians(deg), axis)));
}

class Body {
 public:
  const std::vector<Primitive>& primitives() const { return p_; }

  void ellipsoid(uint8_t label, glm::dvec3 c, glm::dvec3 semi, Box3 clip = all_space(),
                 glm::dmat3 rot = glm::dmat3(1.0), LabelMask over = kAnyLabel) {
    Primitive s;
    s.kind = Kind::kQuadric;
    s.label = label;
    s.over = over;
    s.c = c;
    s.rot = rot;
    s.inv_semi = 1.0 / semi;
    // Bounds of the rotated ellipsoid: semi-extent along world axis w is
    // |R^T e_w| scaled by the semi-axes.
    glm::dvec3 ext;
    const glm::dmat3 rt = glm::transpose(rot);
    for (int w = 0; w < 3; ++w) {
      const glm::dvec3 row(rt[0][w], rt[1][w], rt[2][w]);
      ext[w] = glm::length(row * semi);
    }
    s.box = intersect(clip, {c - ext, c + ext});
    p_.push_back(s);
  }
  // An elliptic cylinder along z over [z_lo, z_hi].
  void cylinder_z(uint8_t label, glm::dvec2 c, glm::dvec2 semi, double z_lo, double z_hi,
                  LabelMask over = kAnyLabel) {
    Primitive s;
    s.kind = Kind::kQuadric;
    s.label = label;
    s.over = over;
    s.c = {c, 0.0};
    s.inv_semi = {1.0 / semi.x, 1.0 / semi.y, 0.0};
    s.box = {{c - semi, z_lo}, {c + semi, z_hi}};
    p_.push_back(s);
  }
  void capsule(uint8_t label, glm::dvec3 a, glm::dvec3 b, double ra, double rb, LabelMask over = kAnyLabel) {
    Primitive s;
    s.kind = Kind::kCapsule;
    s.label = label;
    s.over = over;
    s.a = a;
    s.ab = b - a;
    s.inv_ab2 = glm::dot(s.ab, s.ab) > 0 ? 1.0 / glm::dot(s.ab, s.ab) : 0.0;
    s.r0 = ra;
    s.r1 = rb;
    const double r = std::max(ra, rb);
    s.box = {glm::min(a, b) - r, glm::max(a, b) + r};
    p_.push_back(s);
  }
  // A tube of radius r along a polyline (one capsule per segment).
  void tube(uint8_t label, const std::vector<glm::dvec3>& pts, double r, LabelMask over = kAnyLabel) {
    for (size_t i = 0; i + 1 < pts.size(); ++i) capsule(label, pts[i], pts[i + 1], r, r, over);
  }
  void round_box(uint8_t label, glm::dvec3 c, glm::dvec3 half, double round, glm::dmat3 rot = glm::dmat3(1.0)) {
    Primitive s;
    s.kind = Kind::kRoundBox;
    s.label = label;
    s.c = c;
    s.rot = rot;
    s.semi = half - round;
    s.r0 = round;
    glm::dvec3 ext;
    const glm::dmat3 rt = glm::transpose(rot);
    for (int w = 0; w < 3; ++w) ext[w] = std::fabs(rt[0][w]) * half.x + std::fabs(rt[1][w]) * half.y + std::fabs(rt[2][w]) * half.z;
    s.box = {c - ext, c + ext};
    p_.push_back(s);
  }
  // Bone: a cortical shell `cortex` mm thick over marrow, as two shapes.
  void bone_tube(const std::vector<glm::dvec3>& pts, double r, double cortex) {
    tube(kCortical, pts, r);
    tube(kMarrow, pts, r - cortex);
  }
  void bone_ellipsoid(glm::dvec3 c, glm::dvec3 semi, double cortex, glm::dmat3 rot = glm::dmat3(1.0),
                      Box3 clip = all_space()) {
    ellipsoid(kCortical, c, semi, clip, rot);
    ellipsoid(kMarrow, c, semi - cortex, clip, rot);
  }

 private:
  std::vector<Primitive> p_;
};

// ---------------------------------------------------------------------------
// The anatomy as data: one table of parts in painter's order, each a shape
// of one tissue, with the generators (spine, ribs, the lungs' vessel and
// airway trees) as rows of their own. Coordinates are world mm (RAS+) of
// the patient's right side for mirrored rows; a run of mirrored rows is
// painted for the left side (x negated, turns about z reversed), then for
// the right, as one anatomical pair.

enum class Form : uint8_t {
  kEllipsoid,      // c, semi-axes `size`, clipped to z_lo..z_hi, turned
  kCylinderZ,      // an elliptic cylinder: c.xy, semi-axes size.xy, over z_lo..z_hi
  kTube,           // radius r along `path`
  kRoundBox,       // half-size `size`, corners rounded by r
  kBoneEllipsoid,  // cortex `cortex` mm thick over marrow
  kBoneTube,
  kSpine,          // generators (code below)
  kRibs,
  kLungTrees,
};

struct Part {
  Form form = Form::kEllipsoid;
  uint8_t label = kAir;
  const char* name = nullptr;     // others use its centre or path by this name
  const char* at = nullptr;       // the centre (or path) of the named part
  glm::dvec3 c{0.0};
  glm::dvec3 size{0.0};
  std::vector<glm::dvec3> path{};
  double r = 0;
  double cortex = 0;
  double z_lo = -kInf, z_hi = kInf;
  double turn_deg = 0;            // the shape's frame turned about `axis`
  glm::dvec3 axis{0, 0, 1};
  LabelMask over = kAnyLabel;     // the labels it may replace
  bool mirrored = false;
};

// Blood vessels pass through everything but the airways.
constexpr LabelMask kVesselOver = kAnyLabel & ~(bit(kGas) | bit(kCartilage));
constexpr double kTrunkTopZ = 45;  // the trunk's cylinder ends here; rounded shoulders above

using F = Form;
const std::vector<Part> kParts = {
    // Trunk: a 340 x 240 mm elliptic cylinder with rounded shoulders: 2 mm
    // skin, 15 mm subcutaneous fat, a 12 mm muscle wall, visceral soft tissue.
    {.form = F::kCylinderZ, .label = kSkin, .size = {170, 120, 0}, .z_lo = -250, .z_hi = kTrunkTopZ},
    {.label = kSkin, .c = {0, 0, kTrunkTopZ}, .size = {170, 120, 35}, .z_lo = kTrunkTopZ},
    {.form = F::kCylinderZ, .label = kFat, .size = {168, 118, 0}, .z_lo = -250, .z_hi = kTrunkTopZ},
    {.label = kFat, .c = {0, 0, kTrunkTopZ}, .size = {168, 118, 33}, .z_lo = kTrunkTopZ},
    {.form = F::kCylinderZ, .label = kMuscle, .size = {153, 103, 0}, .z_lo = -250, .z_hi = kTrunkTopZ},
    {.label = kMuscle, .c = {0, 0, kTrunkTopZ}, .size = {153, 103, 31}, .z_lo = kTrunkTopZ},
    {.form = F::kCylinderZ, .label = kSoft, .size = {141, 91, 0}, .z_lo = -250, .z_hi = kTrunkTopZ},
    {.label = kSoft, .c = {0, 0, kTrunkTopZ}, .size = {141, 91, 29}, .z_lo = kTrunkTopZ},
    // Erector spinae and psoas.
    {.form = F::kCylinderZ, .label = kMuscle, .c = {38, -88, 0}, .size = {26, 18, 0}, .z_lo = -230,
     .z_hi = kTrunkTopZ + 20, .mirrored = true},
    {.label = kMuscle, .c = {42, -45, -175}, .size = {17, 17, 60}, .z_lo = -250, .z_hi = -120, .mirrored = true},
    // Neck and head: skin, fat, muscle; scalp over the skull.
    {.form = F::kCylinderZ, .label = kSkin, .c = {0, -10, 0}, .size = {54, 57, 0}, .z_lo = 35, .z_hi = 150},
    {.form = F::kCylinderZ, .label = kFat, .c = {0, -10, 0}, .size = {52, 55, 0}, .z_lo = 35, .z_hi = 150},
    {.form = F::kCylinderZ, .label = kMuscle, .c = {0, -10, 0}, .size = {46, 49, 0}, .z_lo = 35, .z_hi = 150},
    {.form = F::kCylinderZ, .label = kSoft, .size = {34, 32, 0}, .z_lo = 35, .z_hi = 150},
    {.label = kSkin, .name = "head", .c = {0, 0, 176}, .size = {72, 90, 62}},
    {.label = kFat, .at = "head", .size = {70, 88, 60}},
    // Airway: trachea (cartilage ring, air) down to the carina; the oesophagus behind it.
    {.form = F::kTube, .label = kCartilage, .name = "trachea", .path = {{0, 14, 135}, {0, 14, 70}, {0, 4, 35}, {0, -2, 15}},
     .r = 10.5},
    {.form = F::kTube, .label = kGas, .at = "trachea", .r = 8.5},
    {.form = F::kTube, .label = kMuscle, .path = {{0, -12, 125}, {0, -14, 60}, {-4, -28, 10}, {-8, -22, -70}}, .r = 6.5},
    // Abdomen: liver on the patient's right (+x), stomach (gas over its
    // content) and spleen on the left, kidneys posterior (the right one a
    // little lower) with their renal pelvis and ureters down to the
    // bladder. The lungs are painted over their tops: the diaphragm's dome.
    {.label = kLiver, .name = "liver", .c = {65, 10, -90}, .size = {80, 85, 55}},
    {.label = kStomachWall, .name = "stomach", .c = {-60, 40, -90}, .size = {40, 35, 35}},
    {.label = kStomachContent, .at = "stomach", .size = {35, 30, 30}},
    {.label = kGas, .at = "stomach", .size = {35, 30, 30}, .z_lo = -72, .over = bit(kStomachContent)},
    {.label = kSpleen, .name = "spleen", .c = {-100, -35, -90}, .size = {30, 40, 42}},
    {.label = kKidney, .name = "kidney_left", .c = {-62, -55, -118}, .size = {24, 22, 36}, .turn_deg = -20},
    {.label = kRenalPelvis, .c = {-51, -51, -118}, .size = {8, 7, 14}},
    {.form = F::kTube, .label = kUreter, .path = {{-46, -49, -124}, {-44, -42, -158}, {-38, -30, -190}, {-30, -5, -206},
                                                  {-20, 25, -212}}, .r = 2.5},
    {.label = kKidney, .name = "kidney_right", .c = {62, -55, -128}, .size = {24, 22, 36}, .turn_deg = 20},
    {.label = kRenalPelvis, .c = {51, -51, -128}, .size = {8, 7, 14}},
    {.form = F::kTube, .label = kUreter, .path = {{46, -49, -134}, {44, -42, -168}, {38, -30, -190}, {30, -5, -206},
                                                  {20, 25, -212}}, .r = 2.5},
    // Bowel: ascending, transverse and descending colon (wall, stool, gas)
    // framing loops of small bowel (wall over fluid content).
    {.form = F::kTube, .label = kBowelWall, .name = "colon",
     .path = {{88, 5, -205}, {92, 10, -150}, {80, 55, -140}, {0, 72, -150}, {-85, 55, -140}, {-98, 10, -160}, {-90, 5, -205}},
     .r = 17},
    {.form = F::kTube, .label = kStool, .at = "colon", .r = 14},
    {.form = F::kTube, .label = kGas, .at = "colon", .r = 14, .over = bit(kStool)},
    {.label = kStool, .c = {-95, 8, -185}, .size = {16, 16, 30}, .over = bit(kGas)},
    {.form = F::kTube, .label = kBowelWall, .name = "small_bowel",
     .path = {{55, 50, -162}, {-55, 50, -160}, {-55, 20, -172}, {55, 22, -175}, {60, 55, -185}, {-50, 58, -190},
              {-40, 25, -198}, {40, 25, -196}},
     .r = 10},
    {.form = F::kTube, .label = kBowelContent, .at = "small_bowel", .r = 8},
    // Chest: lungs (the left smaller: the heart sits left), the heart with
    // its four chambers (the left ventricle's wall hot), the great vessels.
    {.label = kLung, .name = "lung_right", .c = {80, 0, -10}, .size = {58, 85, 62}},
    {.label = kLung, .name = "lung_left", .c = {-80, 0, -10}, .size = {56, 85, 60}},
    {.label = kHeartWall, .c = {-20, 30, -30}, .size = {50, 45, 42}},
    {.label = kMyocardium, .name = "left_ventricle", .c = {-32, 28, -34}, .size = {31, 31, 37}, .over = bit(kHeartWall)},
    {.label = kBlood, .at = "left_ventricle", .size = {20, 20, 26}},
    {.label = kBlood, .c = {8, 45, -32}, .size = {18, 12, 24}},    // right ventricle
    {.label = kBlood, .c = {-15, 2, -8}, .size = {20, 12, 13}},    // left atrium
    {.label = kBlood, .c = {26, 18, -14}, .size = {14, 14, 18}},   // right atrium
    {.form = F::kTube, .label = kBlood, .name = "aorta",
     .path = {{-8, 22, -18}, {-5, 26, 20}, {-8, 12, 38}, {-14, -12, 36}, {-15, -25, 20}, {-15, -25, -140}, {-12, -28, -185}},
     .r = 11, .over = kVesselOver},
    // Iliac and renal arteries, from the aorta (left, then right).
    {.form = F::kTube, .label = kBlood, .path = {{-12, -28, -185}, {-40, -22, -212}, {-72, 8, -243}}, .r = 6, .over = kVesselOver},
    {.form = F::kTube, .label = kBlood, .path = {{-14, -26, -120}, {-48, -50, -118}}, .r = 3.5, .over = kVesselOver},
    {.form = F::kTube, .label = kBlood, .path = {{-12, -28, -185}, {40, -22, -212}, {72, 8, -243}}, .r = 6, .over = kVesselOver},
    {.form = F::kTube, .label = kBlood, .path = {{-14, -26, -128}, {48, -50, -128}}, .r = 3.5, .over = kVesselOver},
    // The arch's branches: right carotid and subclavian (from one trunk), left carotid, left subclavian.
    {.form = F::kTube, .label = kBlood, .path = {{-4, 18, 40}, {16, 10, 55}, {36, 0, 65}, {38, -5, 140}}, .r = 5, .over = kVesselOver},
    {.form = F::kTube, .label = kBlood, .path = {{16, 10, 55}, {70, 0, 58}, {125, -5, 50}}, .r = 5, .over = kVesselOver},
    {.form = F::kTube, .label = kBlood, .path = {{-11, 5, 40}, {-35, 0, 62}, {-38, -5, 140}}, .r = 5, .over = kVesselOver},
    {.form = F::kTube, .label = kBlood, .path = {{-15, -8, 40}, {-70, -2, 58}, {-125, -5, 50}}, .r = 5, .over = kVesselOver},
    {.form = F::kTube, .label = kBlood, .path = {{45, 8, 140}, {46, 8, 62}, {20, 25, 40}}, .r = 6, .over = kVesselOver,
     .mirrored = true},  // jugulars
    {.form = F::kTube, .label = kBlood, .path = {{22, -30, -200}, {22, -28, -100}, {26, 18, -30}}, .r = 12,
     .over = kVesselOver},  // inferior vena cava
    {.form = F::kTube, .label = kBlood, .path = {{-14, -28, -110}, {-10, 10, -118}, {10, 30, -128}}, .r = 4,
     .over = kVesselOver},  // celiac / mesenteric
    {.form = F::kTube, .label = kBlood, .path = {{30, -12, -100}, {55, -25, -88}, {95, -20, -70}}, .r = 7,
     .over = bit(kLiver)},  // portal vein in the liver
    {.form = F::kTube, .label = kBlood, .path = {{8, 45, -20}, {0, 40, 5}, {0, 25, 12}}, .r = 12,
     .over = kVesselOver},  // pulmonary trunk
    {.form = F::kLungTrees},
    // Pelvis: iliac wings, femoral heads and necks, pubic rami; the
    // sacrum; sigmoid and rectum; the bladder (wall over urine) low on the midline.
    {.form = F::kBoneEllipsoid, .c = {100, -30, -192}, .size = {42, 9, 38}, .cortex = 2.0, .z_lo = -230, .turn_deg = -35,
     .mirrored = true},
    {.form = F::kBoneEllipsoid, .name = "femoral_head", .c = {92, 10, -236}, .size = {22, 22, 22}, .cortex = 2.5,
     .mirrored = true},
    {.form = F::kBoneTube, .path = {{92, 10, -236}, {125, 0, -250}}, .r = 15, .cortex = 2.5, .mirrored = true},
    {.form = F::kBoneTube, .path = {{80, 20, -232}, {40, 55, -240}, {6, 66, -240}}, .r = 8, .cortex = 2.0, .mirrored = true},
    {.form = F::kBoneEllipsoid, .c = {0, -72, -212}, .size = {38, 14, 32}, .cortex = 2.0, .turn_deg = -25, .axis = {1, 0, 0}},
    {.form = F::kTube, .label = kBowelWall, .name = "rectum", .path = {{-80, 5, -205}, {-40, -20, -215}, {0, -42, -228}, {0, -42, -250}},
     .r = 14},
    {.form = F::kTube, .label = kStool, .at = "rectum", .r = 11},
    {.label = kMuscle, .name = "bladder", .c = {0, 35, -212}, .size = {43, 36, 29}},
    {.label = kUrine, .at = "bladder", .size = {40, 33, 26}},
    // Bones over the soft organs: spine, ribs, sternum, clavicles,
    // scapulae (a thin plate on the posterior chest wall facing back and
    // out, its spine and acromion reaching the clavicle).
    {.form = F::kSpine},
    {.form = F::kRibs},
    {.form = F::kRoundBox, .label = kCortical, .name = "sternum", .c = {0, 96, -5}, .size = {14, 6, 45}, .r = 3},
    {.form = F::kRoundBox, .label = kMarrow, .at = "sternum", .size = {12, 4, 43}, .r = 2},
    {.form = F::kBoneTube, .path = {{18, 92, 44}, {60, 86, 50}, {100, 55, 56}, {128, 20, 56}}, .r = 6, .cortex = 2,
     .mirrored = true},
    {.form = F::kBoneEllipsoid, .c = {92, -92, 5}, .size = {38, 5, 48}, .cortex = 1.5, .turn_deg = 28, .mirrored = true},
    {.form = F::kBoneTube, .path = {{58, -104, 38}, {110, -88, 46}, {132, -40, 54}, {128, 20, 56}}, .r = 5, .cortex = 1.5,
     .mirrored = true},
    // Skull: the vault with diploe (cortex, marrow, cortex) over CSF; the
    // brain, gray matter over white, with two ventricles.
    {.label = kCortical, .at = "head", .size = {66, 84, 57}, .z_lo = 128},
    {.label = kMarrow, .at = "head", .size = {64.2, 82.2, 55.2}, .z_lo = 128},
    {.label = kCortical, .at = "head", .size = {62.6, 80.6, 53.6}, .z_lo = 128},
    {.label = kCsf, .at = "head", .size = {60.5, 78.5, 51.5}, .z_lo = 134},
    {.label = kGray, .at = "head", .size = {59, 77, 50}, .z_lo = 135},
    {.label = kWhite, .at = "head", .size = {51, 68, 42}, .z_lo = 142},
    {.label = kCsf, .c = {9, 0, 180}, .size = {5, 20, 11}, .mirrored = true},
};
const std::vector<Part>& parts() { return kParts; }

const Part& part(const std::string& name) {
  for (const Part& p : parts())
    if (p.name && name == p.name) return p;
  throw Error("phantom: no part '" + name + "'");
}

// ---------------------------------------------------------------------------
// The skeleton's layout, shared by the shapes and the named points.

// 24 vertebrae (C1-C7, T1-T12, L1-L5) from the skull base down: pitch 12 mm
// in the neck, 14 in the thorax, 17 in the lumbar spine (the body is
// shortened: 486 mm from vertex to pelvis, every organ at a plausible size).
struct Vertebra {
  double z_top, z_bottom;   // its level, disc included (the disc is below the body)
  double y;                 // body centre (the column bends forward in the neck)
  double rb;                // body radius (y; x is 1.15 rb)
};
constexpr double kSpineTopZ = 135;
std::vector<Vertebra> vertebrae() {
  std::vector<Vertebra> v;
  double z = kSpineTopZ;
  for (int n = 0; n < 24; ++n) {
    const double pitch = n < 7 ? 12 : n < 19 ? 14 : 17;
    const double mid = z - 0.5 * pitch;
    const double y = mid <= 10 ? -60.0 : mid >= 90 ? -32.0 : -60.0 + (mid - 10) / 80 * 28;
    const double rb = n < 7 ? 10.0 : n < 19 ? 12.0 + 0.4 * (n - 7) : 17.0;
    v.push_back({z, z - pitch, y, rb});
    z -= pitch;
  }
  return v;
}
// The vertebral body of a level: above its disc (the lowest quarter of its pitch).
double body_z(const Vertebra& v) { return v.z_top - 0.375 * (v.z_top - v.z_bottom); }
double body_half_height(const Vertebra& v) { return 0.375 * (v.z_top - v.z_bottom); }

// Rib n (0 = the first) on one side (+1 patient right): a tube along the
// chest wall from the transverse process of its thoracic vertebra, dropping
// towards the front; ribs 1-7 reach the sternum through costal cartilage,
// 8-10 end at the costal margin, 11-12 float.
std::vector<glm::dvec3> rib_path(const std::vector<Vertebra>& spine, int n, double side) {
  const Vertebra& v = spine[7 + n];
  const double zb = body_z(v) + 2;
  const double grow = std::min(1.0, 0.45 + 0.18 * n);  // the cage widens down to rib 4
  const double ax = 142 * grow, by = 96 * std::min(1.0, 0.6 + 0.12 * n);
  const double y0 = -96 + by - 4;                       // every rib starts at the back
  const double theta0 = std::asin(std::min(0.9, 30.0 / ax));
  const double theta_end = n < 7 ? glm::radians(150.0) : n < 10 ? glm::radians(135.0 - 5 * (n - 7))
                         : glm::radians(n == 10 ? 95.0 : 70.0);
  std::vector<glm::dvec3> pts;
  pts.push_back({side * 22, v.y - v.rb - 4, zb});  // the rib's head at the transverse process
  const int steps = 14;
  for (int s = 0; s <= steps; ++s) {
    const double th = theta0 + (theta_end - theta0) * s / steps;
    pts.push_back({side * ax * std::sin(th), y0 - by * std::cos(th), zb - 20 * (1 - std::cos(th))});
  }
  return pts;
}
constexpr double kRibRadius = 4.0;

// ---------------------------------------------------------------------------
// Named points and lesions.

struct Organ {
  std::string name;
  glm::dvec3 at;
};
// Points well inside each structure (see phantom_organ_center_mm).
const std::vector<Organ>& organ_table() {
  static const std::vector<Organ> organs = [] {
    const std::vector<Vertebra> spine = vertebrae();
    const Vertebra &l3 = spine[21], &t8 = spine[14];
    const glm::dvec3 rib6 = rib_path(spine, 5, 1.0)[8];  // right sixth rib, on its side
    // Points of a part: its centre (or a point of its path) moved by `off`.
    auto in = [](const char* name, glm::dvec3 off = glm::dvec3(0.0)) { return part(name).c + off; };
    auto on = [](const char* name, int point, glm::dvec3 off = glm::dvec3(0.0)) { return part(name).path[point] + off; };
    return std::vector<Organ>{
        {"brain", in("head", {0, 35, 9})},            // white matter, clear of the ventricles
        {"skull", in("head", {64.8, 0, 0})},          // the vault's outer table, on its side
        {"heart", in("left_ventricle")},              // the left ventricle's blood pool
        {"myocardium", in("left_ventricle", {-25.5, 0, 0})},  // the left ventricle's lateral wall
        {"lung_right", {60, 15, -35}},                // clear of vessels and bronchi (by search)
        {"lung_left", {-60, -50, 0}},
        {"liver", in("liver")},
        {"stomach", in("stomach")},
        {"spleen", in("spleen")},
        {"kidney_right", in("kidney_right", {8, 0, 0})},  // parenchyma, lateral of the renal pelvis
        {"kidney_left", in("kidney_left", {-8, 0, 0})},
        {"bladder", in("bladder")},
        {"aorta", on("aorta", 4, {0, 0, -100})},       // the descending aorta
        {"vertebra", {0, l3.y, body_z(l3)}},          // mid-body of L3
        {"fat", {0, 110.5, -100}},                    // anterior abdominal subcutaneous fat
        {"soft_tissue", {0, 96, -100}},               // anterior abdominal wall muscle
        {"disc", {0, l3.y, 0.5 * (l3.z_bottom + body_z(l3) - body_half_height(l3))}},  // L3/L4
        {"spinal_cord", {0, t8.y - t8.rb - (0.45 * t8.rb + 2.5), body_z(t8)}},
        {"rib", rib6},
        {"sternum", in("sternum")},
        {"femoral_head", in("femoral_head")},         // the right one
        {"trachea", on("trachea", 0, {0, 0, -35})},
        {"colon", on("colon", 3)},                    // gas in the transverse colon
    };
  }();
  return organs;
}

// Figure 1's three tumours (throat, chest, abdomen) and section 5's small
// spot beside the bladder: its edge is about 3 mm from the bladder wall, so
// after the PET blur it merges with the bladder's glow in a slice.
const std::vector<Lesion>& lesion_table() {
  static const std::vector<Lesion> lesions = {
      {"throat", {-25, 12, 95}, 9.0, 12.0},     // beside the trachea, in front of the cervical spine
      {"chest", {78, 5, 5}, 14.0, 10.0},        // in the right lung
      {"abdomen", {-38, -10, -150}, 12.0, 9.0}, // para-aortic, between the left kidney and the spine
      {"bladder_adjacent", {-48, 28, -218}, 5.0, 6.0},
  };
  return lesions;
}

// ---------------------------------------------------------------------------
// The anatomy.

void add_ribs(Body& b, const std::vector<Vertebra>& spine) {
  for (int n = 0; n < 12; ++n)
    for (double side : {-1.0, 1.0}) {
      const std::vector<glm::dvec3> pts = rib_path(spine, n, side);
      const double r = n == 0 ? 3.5 : kRibRadius;
      b.bone_tube(pts, r, 1.5);
      const glm::dvec3 end = pts.back();
      if (n < 7) {
        b.capsule(kCartilage, end, {side * 15, 94, end.z - 4}, r, r);
      } else if (n < 10) {
        b.capsule(kCartilage, end, {side * (45 + 8 * (n - 7)), 82 - 6 * (n - 7), end.z + 12}, r, r * 0.8);
      }
    }
}

void add_spine(Body& b, const std::vector<Vertebra>& spine) {
  // The spinal canal (CSF around the cord) runs through every arch.
  std::vector<glm::dvec3> canal;
  std::vector<double> canal_r;
  for (const Vertebra& v : spine) {
    const double rc = 0.45 * v.rb + 2.5;
    const double zc = body_z(v), hh = body_half_height(v);
    const double cy = v.y - v.rb - rc;  // canal centre behind the body
    // Body: cortex and end plates over marrow; the disc below it.
    b.cylinder_z(kCortical, {0, v.y}, {1.15 * v.rb, v.rb}, zc - hh, zc + hh);
    b.cylinder_z(kMarrow, {0, v.y}, {1.15 * v.rb - 2.5, v.rb - 2.5}, zc - hh + 1.5, zc + hh - 1.5);
    b.cylinder_z(kDisc, {0, v.y}, {1.15 * v.rb - 0.5, v.rb - 0.5}, v.z_bottom, zc - hh);
    // Arch: pedicles and lamina as a ring round the canal, the canal painted after.
    b.cylinder_z(kCortical, {0, cy}, {rc + 4, rc + 4}, zc - 0.6 * hh, zc + 0.6 * hh);
    // Spinous process, down and back; transverse processes to each side.
    const double len = v.rb * 1.3;
    b.capsule(kCortical, {0, cy - rc - 2, zc}, {0, cy - rc - 2 - len, zc - 0.6 * len}, 3.5, 3.0);
    b.capsule(kMarrow, {0, cy - rc - 2, zc}, {0, cy - rc - 2 - len, zc - 0.6 * len}, 1.8, 1.4);
    for (double side : {-1.0, 1.0}) {
      const glm::dvec3 root{side * (rc + 2), cy, zc}, tip{side * (rc + 2 + 1.2 * v.rb), cy - 6, zc + 1};
      b.capsule(kCortical, root, tip, 3.5, 3.0);
      b.capsule(kMarrow, root, tip, 1.8, 1.4);
    }
    canal.push_back({0, cy, v.z_top});
    canal_r.push_back(rc);
  }
  for (size_t i = 0; i + 1 < canal.size(); ++i) {
    b.capsule(kCsf, canal[i], canal[i + 1], canal_r[i], canal_r[i + 1], bit(kCortical) | bit(kSoft) | bit(kMuscle) | bit(kFat) | bit(kMarrow));
    b.capsule(kCord, canal[i], canal[i + 1], 0.5 * canal_r[i], 0.5 * canal_r[i + 1], bit(kCsf));
  }
}

// A branching tree of tubes (lung vessels, bronchi) from `root` along `dir`:
// each segment splits in two, turning away from its parent by about 30
// degrees, thinning by 0.75; painted only over lung (with `wall` around it
// when wall > 0).
void add_tree(Body& b, SplitMix64& rng, glm::dvec3 root, glm::dvec3 dir, double len, double r, int depth,
              uint8_t label, double wall, glm::dvec3 lung_c, glm::dvec3 lung_semi) {
  const glm::dvec3 end = root + dir * len;
  if (wall > 0) b.capsule(kSoft, root, end, r + wall, 0.75 * r + wall, bit(kLung));
  b.capsule(label, root, end, r, 0.75 * r, bit(kLung) | bit(kSoft));
  if (depth == 0) return;
  // A perpendicular direction, turned about dir by a hashed angle.
  const glm::dvec3 t0 = glm::normalize(glm::cross(dir, std::fabs(dir.z) < 0.9 ? glm::dvec3(0, 0, 1) : glm::dvec3(1, 0, 0)));
  const glm::dvec3 t1 = glm::cross(dir, t0);
  const double phi = rng.uniform(0.0, 2 * 3.141592653589793);
  const glm::dvec3 perp = std::cos(phi) * t0 + std::sin(phi) * t1;
  for (double s : {-1.0, 1.0}) {
    const double turn = glm::radians(rng.uniform(22.0, 38.0));
    glm::dvec3 d = glm::normalize(std::cos(turn) * dir + s * std::sin(turn) * perp);
    // Branches that would leave the lung turn back towards its centre.
    const glm::dvec3 probe = (end + d * len * 0.8 - lung_c) / lung_semi;
    if (glm::dot(probe, probe) > 0.8) d = glm::normalize(d + 0.8 * glm::normalize(lung_c - end));
    add_tree(b, rng, end, d, len * rng.uniform(0.7, 0.85), 0.75 * r, depth - 1, label, wall, lung_c, lung_semi);
  }
}

// The lungs' trees: main bronchi from the carina, pulmonary arteries from
// the trunk, each branching inside its lung (only over lung: the tree stops
// at the pleura), from a fixed seed.
void add_lung_trees(Body& b) {
  SplitMix64 rng(0x5EED0FC10E5Eull);
  for (double side : {-1.0, 1.0}) {
    const Part& lung = part(side > 0 ? "lung_right" : "lung_left");
    const glm::dvec3 hilum{side * 45, -5, 0};
    b.capsule(kCartilage, {0, -2, 15}, hilum, 7.5, 6.5);
    b.capsule(kGas, {0, -2, 15}, hilum, 5.5, 4.5);
    b.capsule(kBlood, {0, 25, 12}, hilum + glm::dvec3(0, 12, -2), 9, 7, kVesselOver & ~bit(kMyocardium));
    for (const glm::dvec3& d : {glm::dvec3(side, 0, 0.8), glm::dvec3(side, 0.4, -0.6), glm::dvec3(side, -0.6, -0.5)}) {
      add_tree(b, rng, hilum + glm::dvec3(0, 12, -2), glm::normalize(d), 32, 5.5, 5, kBlood, 0, lung.c, lung.size);
      add_tree(b, rng, hilum, glm::normalize(d + glm::dvec3(0, -0.3, 0)), 28, 4.0, 3, kGas, 1.2, lung.c, lung.size);
    }
  }
}

// One part of the table on one side (+1: as written; -1: mirrored to the
// patient's left: x negated, turns about z reversed).
void add_part(Body& b, const Part& p, double side) {
  const Part* base = p.at ? &part(p.at) : nullptr;
  auto placed = [&](glm::dvec3 v) { return p.mirrored ? glm::dvec3(side * v.x, v.y, v.z) : v; };
  const glm::dvec3 c = placed(base ? base->c : p.c);
  std::vector<glm::dvec3> path = base && p.path.empty() ? base->path : p.path;
  for (glm::dvec3& q : path) q = placed(q);
  const glm::dmat3 rot = p.turn_deg == 0 ? glm::dmat3(1.0) : frame((p.mirrored ? side : 1.0) * p.turn_deg, p.axis);
  const Box3 clip = z_range(p.z_lo, p.z_hi);
  switch (p.form) {
    case Form::kEllipsoid: b.ellipsoid(p.label, c, p.size, clip, rot, p.over); break;
    case Form::kCylinderZ: b.cylinder_z(p.label, {c.x, c.y}, {p.size.x, p.size.y}, p.z_lo, p.z_hi, p.over); break;
    case Form::kTube: b.tube(p.label, path, p.r, p.over); break;
    case Form::kRoundBox: b.round_box(p.label, c, p.size, p.r, rot); break;
    case Form::kBoneEllipsoid: b.bone_ellipsoid(c, p.size, p.cortex, rot, clip); break;
    case Form::kBoneTube: b.bone_tube(path, p.r, p.cortex); break;
    default: break;  // generators: anatomy() runs them
  }
}

// The table painted in order (a run of mirrored rows left, then right),
// the generators at their rows, the lesions last: they replace whatever
// tissue they sit in.
Body anatomy(const std::vector<Lesion>& lesions) {
  Body b;
  const std::vector<Vertebra> spine = vertebrae();
  const std::vector<Part>& table = parts();
  for (size_t i = 0; i < table.size();) {
    const Part& p = table[i];
    size_t end = i + 1;
    if (p.form == Form::kSpine) {
      add_spine(b, spine);
    } else if (p.form == Form::kRibs) {
      add_ribs(b, spine);
    } else if (p.form == Form::kLungTrees) {
      add_lung_trees(b);
    } else if (!p.mirrored) {
      add_part(b, p, 1.0);
    } else {
      while (end < table.size() && table[end].mirrored) ++end;
      for (double side : {-1.0, 1.0})
        for (size_t k = i; k < end; ++k) add_part(b, table[k], side);
    }
    i = end;
  }
  for (size_t n = 0; n < lesions.size(); ++n)
    b.ellipsoid(uint8_t(kTissueCount + n), lesions[n].center_mm, glm::dvec3(lesions[n].radius_mm));
  return b;
}

// ---------------------------------------------------------------------------
// Painting: labels along rows of samples, in painter's order.

// Parameter interval [t0, t1] of the line p0 + t d inside the box (and the
// quadric, for a quadric); false when the line misses it.
bool clip_line(const Primitive& s, glm::dvec3 p0, glm::dvec3 d, double& t0, double& t1) {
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
  if (s.kind != Kind::kQuadric) return true;
  // |R (p0 + t d - c) / semi|^2 <= 1: A t^2 + 2 B t + C <= 0.
  const glm::dvec3 q0 = s.rot * (p0 - s.c) * s.inv_semi, qd = s.rot * d * s.inv_semi;
  const double A = glm::dot(qd, qd), B = glm::dot(q0, qd), C = glm::dot(q0, q0) - 1;
  if (A < 1e-300) return C <= 0;  // a line along a cylinder's axis
  const double disc = B * B - A * C;
  if (disc < 0) return false;
  const double root = std::sqrt(disc);
  t0 = std::max(t0, (-B - root) / A);
  t1 = std::min(t1, (-B + root) / A);
  return t0 <= t1;
}

// The primitives whose bounds meet `region`, in painter's order.
std::vector<const Primitive*> cull(const Body& body, const Box3& region) {
  std::vector<const Primitive*> out;
  for (const Primitive& p : body.primitives())
    if (glm::all(glm::lessThanEqual(p.box.lo, region.hi)) && glm::all(glm::lessThanEqual(region.lo, p.box.hi)))
      out.push_back(&p);
  return out;
}

// Labels of the n samples p0 + i d, i = 0..n-1.
void paint_row(const std::vector<const Primitive*>& shapes, glm::dvec3 p0, glm::dvec3 d, int n, uint8_t* out) {
  std::fill(out, out + n, uint8_t(kAir));
  for (const Primitive* s : shapes) {
    double t0, t1;
    if (!clip_line(*s, p0, d, t0, t1)) continue;
    const int i0 = int(std::max(0.0, std::ceil(t0)));
    const int i1 = int(std::min(double(n - 1), std::floor(t1)));
    const bool exact = s->kind == Kind::kQuadric;
    for (int i = i0; i <= i1; ++i)
      if ((s->over >> out[i] & 1) && (exact || s->contains(p0 + d * double(i)))) out[i] = s->label;
  }
}

// Runs f(k) for k = 0..n-1 on the machine's cores. Each k writes only its
// own slice, so the result does not depend on the number of threads.
template <class F>
void parallel_slices(int n, F&& f) {
  const int threads = std::clamp(int(std::thread::hardware_concurrency()), 1, 16);
  std::atomic<int> next{0};
  auto work = [&] {
    for (int k; (k = next.fetch_add(1)) < n;) f(k);
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
}

// World bounds of the samples p(i, j) = o + i di + j dj, i < ni, j < nj.
Box3 sample_bounds(glm::dvec3 o, glm::dvec3 di, glm::dvec3 dj, int ni, int nj) {
  Box3 b{o, o};
  for (int c = 1; c < 4; ++c) {
    const glm::dvec3 p = o + di * double((c & 1) ? ni - 1 : 0) + dj * double((c & 2) ? nj - 1 : 0);
    b.lo = glm::min(b.lo, p);
    b.hi = glm::max(b.hi, p);
  }
  return b;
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
// `salt` 0 is the baseline scan's noise; another scan of the patient adds
// its own salt, so its noise is independent.
double hash_gauss(uint64_t voxel, uint64_t stream, uint64_t salt = 0) {
  const uint64_t h = mix64(voxel * 4 + stream + salt);
  double sum = 0;
  for (int c = 0; c < 4; ++c) sum += (double((h >> (16 * c)) & 0xffff) + 0.5) / 65536.0;
  return (sum - 2.0) * std::sqrt(3.0);
}

// Smooth texture in [-1, 1]: value noise on a 6 mm lattice fixed in world
// space (the same tissue pattern at every scale), interpolated with a smooth
// step. Evaluated a row at a time along +x (the CT's rows): the lattice's
// y and z weights are the row's, so each lattice column is hashed once.
constexpr double kTextureMm = 6.0;
double lattice_value(int64_t x, int64_t y, int64_t z) {
  const uint64_t key = uint64_t(x) | (uint64_t(y) << 21) | (uint64_t(z) << 42);
  return double(mix64(key) >> 11) * 0x1.0p-52 - 1.0;
}
double smooth(double f) { return f * f * (3.0 - 2.0 * f); }
void texture_row(glm::dvec3 p0, double dx, int n, double* out) {
  const glm::dvec3 g0 = p0 / kTextureMm + 1000.0;  // positive lattice coordinates inside the box
  const double fy = g0.y - std::floor(g0.y), fz = g0.z - std::floor(g0.z);
  const double wy = smooth(fy), wz = smooth(fz);
  const int64_t y = int64_t(std::floor(g0.y)), z = int64_t(std::floor(g0.z));
  auto column = [&](int64_t x) {
    return (1 - wz) * ((1 - wy) * lattice_value(x, y, z) + wy * lattice_value(x, y + 1, z)) +
           wz * ((1 - wy) * lattice_value(x, y, z + 1) + wy * lattice_value(x, y + 1, z + 1));
  };
  int64_t cell = std::numeric_limits<int64_t>::min();
  double v0 = 0, v1 = 0;
  for (int i = 0; i < n; ++i) {
    const double gx = g0.x + i * dx / kTextureMm;
    const int64_t x = int64_t(std::floor(gx));
    if (x != cell) {
      v0 = x == cell + 1 ? v1 : column(x);
      v1 = column(x + 1);
      cell = x;
    }
    const double w = smooth(gx - double(x));
    out[i] = (1 - w) * v0 + w * v1;
  }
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
// A scan: the body placed in the scanner by the study's pose. Rows of
// samples in the scan's world are painted as the rows of the body's frame
// they map to (a rigid pose keeps lines straight and spacings equal).

struct Scan {
  Body body;
  bool posed = false;                 // false: the body's frame is the scan's world
  glm::dmat4 to_body{1.0};            // scan world -> body, the pose's inverse
  uint64_t salt = 0;                  // the noise's (hash_gauss)
  std::vector<double> suv;            // per label: uptake before blur

  glm::dvec3 point(const glm::dvec3& p) const { return posed ? glm::dvec3(to_body * glm::dvec4(p, 1.0)) : p; }
  glm::dvec3 direction(const glm::dvec3& d) const { return posed ? glm::dvec3(to_body * glm::dvec4(d, 0.0)) : d; }
  // The primitives that may meet a box of the scan's world.
  std::vector<const Primitive*> shapes(const Box3& world) const {
    if (!posed) return cull(body, world);
    Box3 b{glm::dvec3(kInf), glm::dvec3(-kInf)};
    for (int c = 0; c < 8; ++c) {
      const glm::dvec3 corner((c & 1) ? world.hi.x : world.lo.x, (c & 2) ? world.hi.y : world.lo.y,
                              (c & 4) ? world.hi.z : world.lo.z);
      b.lo = glm::min(b.lo, point(corner));
      b.hi = glm::max(b.hi, point(corner));
    }
    return cull(body, b);
  }
  void paint(const std::vector<const Primitive*>& shapes, glm::dvec3 p0, glm::dvec3 d, int n, uint8_t* out) const {
    paint_row(shapes, point(p0), direction(d), n, out);
  }
};

Scan make_scan(const PhantomStudy& study) {
  if (int(study.lesions.size()) > kMaxPhantomLesions)
    throw Error("phantom: " + std::to_string(study.lesions.size()) + " lesions, at most " +
                std::to_string(kMaxPhantomLesions));
  const glm::dmat3 r(study.pose);
  const glm::dmat3 err = glm::transpose(r) * r - glm::dmat3(1.0);
  double worst = 0;
  for (int c = 0; c < 3; ++c) worst = std::max(worst, glm::length(err[c]));
  const glm::dvec4 last(study.pose[0][3], study.pose[1][3], study.pose[2][3], study.pose[3][3]);
  if (worst > 1e-9 || glm::determinant(r) < 0 || last != glm::dvec4(0, 0, 0, 1))
    throw Error("phantom: the study's pose is not a rigid transform");
  Scan s;
  s.body = anatomy(study.lesions);
  s.posed = study.pose != glm::dmat4(1.0);
  s.to_body = glm::inverse(study.pose);
  s.salt = study.noise_stream == 0 ? 0 : mix64(study.noise_stream);
  for (const TissueValues& v : kTissues) s.suv.push_back(v.suv);
  for (const Lesion& l : study.lesions) s.suv.push_back(l.suv);
  return s;
}

// ---------------------------------------------------------------------------
// Volumes.

// CT (axis-aligned: its rows run along +x): the label's HU, its texture and 10 HU of voxel noise (none in the air
// outside the body), clamped to the int16 scanner range.
constexpr double kCtNoiseHu = 10.0;
Volume make_ct(const PhantomGrid& g, const Scan& scan) {
  const glm::ivec3 n = g.dims;
  std::vector<int16_t> raw(size_t(n.x) * n.y * n.z);
  const glm::dvec3 di(g.index_to_world[0]), dj(g.index_to_world[1]);
  parallel_slices(n.z, [&](int k) {
    const glm::dvec3 o(g.index_to_world * glm::dvec4(0, 0, k, 1));
    const std::vector<const Primitive*> shapes = scan.shapes(sample_bounds(o, di, dj, n.x, n.y));
    std::vector<uint8_t> labels(n.x);
    std::vector<double> tex_row(n.x);
    for (int j = 0; j < n.y; ++j) {
      const glm::dvec3 p0 = o + dj * double(j);
      scan.paint(shapes, p0, di, n.x, labels.data());
      texture_row(p0, di.x, n.x, tex_row.data());
      const size_t base = (size_t(k) * n.y + j) * n.x;
      for (int i = 0; i < n.x; ++i) {
        const int l = labels[i];
        if (l == kAir) {
          raw[base + i] = -1000;
          continue;
        }
        double hu = kLesionHu, tex = 5;
        if (l < kTissueCount) hu = kTissues[l].hu, tex = kTissues[l].texture;
        hu += tex * tex_row[i] + kCtNoiseHu * hash_gauss(base + i, 0, scan.salt);
        raw[base + i] = int16_t(std::clamp(std::lround(hu), -1024L, 3071L));
      }
    }
  });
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

// PET: partial-volume uptake, the scanner's PSF, then noise whose variance
// is proportional to the value (Poisson-like counts): sigma = sqrt(c * SUV),
// c chosen for 5% at SUV 2.5 (7.9% at SUV 1, 1.3% in the bladder).
constexpr double kPetNoiseGain = 0.05 * 0.05 * 2.5;
Volume make_pet(const PhantomGrid& g, const Scan& scan, const PhantomStudy& study) {
  const std::vector<double>& suv = scan.suv;
  const glm::ivec3 n = g.dims;
  const glm::dvec3 sp(glm::length(glm::dvec3(g.index_to_world[0])), glm::length(glm::dvec3(g.index_to_world[1])),
                      glm::length(glm::dvec3(g.index_to_world[2])));
  // Partial volume: each voxel averages sub-samples about 1.3 mm apart (at
  // least 3 per axis), so small lesions keep their total uptake at any scale.
  glm::ivec3 sub;
  for (int a = 0; a < 3; ++a) sub[a] = std::clamp(int(std::ceil(sp[a] / 1.35)), 3, 16);
  const double inv_count = 1.0 / (double(sub.x) * sub.y * sub.z);

  std::vector<float> act(size_t(n.x) * n.y * n.z);  // SUV
  const glm::dvec3 d = glm::dvec3(g.index_to_world[0]) / double(sub.x);
  parallel_slices(n.z, [&](int k) {
    const glm::dvec3 lo(g.index_to_world * glm::dvec4(-0.5, -0.5, k - 0.5, 1));
    const glm::dvec3 hi(g.index_to_world * glm::dvec4(n.x - 0.5, n.y - 0.5, k + 0.5, 1));
    const std::vector<const Primitive*> shapes = scan.shapes({glm::min(lo, hi), glm::max(lo, hi)});
    std::vector<uint8_t> labels(size_t(n.x) * sub.x);
    std::vector<double> acc(n.x);
    for (int j = 0; j < n.y; ++j) {
      std::fill(acc.begin(), acc.end(), 0.0);
      for (int c = 0; c < sub.z; ++c)
        for (int b = 0; b < sub.y; ++b) {
          const double y = j - 0.5 + (b + 0.5) / sub.y, z = k - 0.5 + (c + 0.5) / sub.z;
          const glm::dvec3 p0(g.index_to_world * glm::dvec4(-0.5 + 0.5 / sub.x, y, z, 1));
          scan.paint(shapes, p0, d, n.x * sub.x, labels.data());
          for (int i = 0; i < n.x; ++i)
            for (int u = 0; u < sub.x; ++u) acc[i] += suv[labels[i * sub.x + u]];
        }
      float* row = &act[(size_t(k) * n.y + j) * n.x];
      for (int i = 0; i < n.x; ++i) row[i] = float(acc[i] * inv_count);
    }
  });

  const double sigma_mm = kPhantomPetFwhmMm / (2 * std::sqrt(2 * std::log(2.0)));
  for (int a = 0; a < 3; ++a) blur_axis(act, n, a, sigma_mm / sp[a]);

  const double suv_factor = study.weight_kg * 1000.0 / study.dose_at_scan_bq;
  for (size_t i = 0; i < act.size(); ++i) {
    const double mean = std::max(0.0, double(act[i]));
    const double s = std::max(0.0, mean + std::sqrt(kPetNoiseGain * mean) * hash_gauss(i, 1, scan.salt));
    act[i] = float(s / suv_factor);
  }
  Volume v = make_volume<float>("phantom PET", Modality::PT, n, g.index_to_world, act.data());
  v.units = "Bq/ml";
  v.suv_factor = suv_factor;
  v.patient = study.patient;
  return v;
}

Volume make_mr(const PhantomGrid& g, const Scan& scan) {
  const glm::ivec3 n = g.dims;
  std::vector<uint16_t> raw(size_t(n.x) * n.y * n.z);
  const glm::dvec3 di(g.index_to_world[0]), dj(g.index_to_world[1]);
  // Magnitude images carry Rician noise: |signal + complex Gaussian|.
  constexpr double kSigma = 8.0;
  parallel_slices(n.z, [&](int k) {
    const glm::dvec3 o(g.index_to_world * glm::dvec4(0, 0, k, 1));
    const std::vector<const Primitive*> shapes = scan.shapes(sample_bounds(o, di, dj, n.x, n.y));
    std::vector<uint8_t> labels(n.x);
    for (int j = 0; j < n.y; ++j) {
      scan.paint(shapes, o + dj * double(j), di, n.x, labels.data());
      const size_t base = (size_t(k) * n.y + j) * n.x;
      for (int i = 0; i < n.x; ++i) {
        const double t1 = labels[i] < kTissueCount ? kTissues[labels[i]].t1 : kLesionT1;
        const double re = t1 + kSigma * hash_gauss(base + i, 2, scan.salt);
        const double im = kSigma * hash_gauss(base + i, 3, scan.salt);
        raw[base + i] = uint16_t(std::clamp(std::lround(std::sqrt(re * re + im * im)), 0L, 65535L));
      }
    }
  });
  return make_volume<uint16_t>("phantom MR", Modality::MR, n, g.index_to_world, raw.data());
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
  for (const Organ& o : organ_table())
    if (name == o.name) return o.at;
  std::string known;
  for (const Organ& o : organ_table()) known += (known.empty() ? "" : ", ") + o.name;
  throw Error("phantom: unknown organ '" + name + "' (expected " + known + ")");
}

glm::dvec3 phantom_bladder_center_mm() { return phantom_organ_center_mm("bladder"); }

PhantomStudy baseline_study() {
  PhantomStudy s;
  s.lesions = lesion_table();
  return s;
}

Phantom make_phantom_study(const PhantomStudy& study, double scale) {
  const PhantomGrids grids = phantom_grids(scale);
  const Scan scan = make_scan(study);
  Phantom p;
  p.ct = make_ct(grids.ct, scan);
  p.pet = make_pet(grids.pet, scan, study);
  if (study.with_mr) p.mr = make_mr(grids.mr, scan);
  p.lesions = study.lesions;
  for (Lesion& l : p.lesions) l.center_mm = glm::dvec3(study.pose * glm::dvec4(l.center_mm, 1.0));
  p.patient_weight_kg = study.weight_kg;
  p.injected_dose_bq = study.dose_at_scan_bq;
  return p;
}

Phantom make_phantom(double scale) { return make_phantom_study(baseline_study(), scale); }

}  // namespace closeup
