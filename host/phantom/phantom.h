// The built-in phantom: a deterministic synthetic PET/CT/MR patient for the
// demo, the tests and the benchmarks (STYLE.md: one set of phantoms feeds
// all three). It reproduces the paper's data set (section 4: CT 512x512x162,
// PET 128x128x162) with the three tumours of its Figure 1 (throat, chest,
// abdomen) and a small spot beside the bladder (section 5).
//
// Anatomy is built from implicit shapes in world space (RAS+ mm, docs/design.md:
// +x patient right, +y anterior, +z superior), painted in a fixed order:
// ellipsoids and elliptic cylinders, capsules along polylines (ribs,
// vessels, airways, bowel) and rounded boxes, each with a CT, PET and T1
// value. The body has skin, subcutaneous fat and muscle; a skull with
// diploe over gray and white matter; 24 vertebrae (bodies, discs, arches,
// spinous and transverse processes, the canal with the cord); 12 pairs of
// ribs with costal cartilage, sternum, clavicles, scapulae; a pelvis with
// sacrum, pubic rami and femoral heads; trachea and main bronchi; lungs with
// branching vessels and bronchi; a heart with four chambers, the aorta and
// its main branches, venae cavae; liver with the portal vein, spleen,
// stomach, kidneys with renal pelvis and ureters, bladder, small bowel and
// colon. The CT is contrast-enhanced (portal-venous phase: blood ~170 HU).
// So the liver lies at world +x and the heart at -x, and an anterior view
// shows the liver on the image left. The same patient in mm at every scale;
// only the voxel counts change. Values are deterministic bit for bit: noise
// and texture are integer hashes of the voxel and of world positions, the
// vessel trees come from a fixed SplitMix64 seed, and the slices generated
// on several threads are each written by one thread from the same inputs.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "host/core/volume.h"

namespace closeup {

// A hot spot of the phantom: a uniform sphere of uptake before the PET blur.
struct Lesion {
  std::string name;         // "throat", "chest", "abdomen", "bladder_adjacent"
  glm::dvec3 center_mm;     // world, RAS+ mm
  double radius_mm;         // > 0
  double suv;               // true body-weight SUV inside the sphere (before blur)
};

struct Phantom {
  Volume ct;                // HU, stored exactly (int16 source)
  Volume pet;               // Bq/ml, modality PT; SUV = value * pet.suv_factor
  Volume mr;                // T1-like, uint16 source, rotated and shifted grid
  std::vector<Lesion> lesions;
  double patient_weight_kg = 0;
  double injected_dose_bq = 0;   // decay-corrected to the scan time
};

// Patient and scan parameters behind the PET's body-weight SUV factor:
// suv_factor = weight in g / dose in Bq.
constexpr double kPhantomWeightKg = 75.0;
constexpr double kPhantomInjectedDoseBq = 370e6;
// Full width at half maximum (mm) of the PET point-spread function, an
// isotropic Gaussian applied as three separable 1D passes on the PET grid.
constexpr double kPhantomPetFwhmMm = 6.0;

// Grid of one phantom volume: what make_phantom(scale) will give it.
struct PhantomGrid {
  glm::ivec3 dims{0};
  glm::dmat4 index_to_world{1.0};
};
struct PhantomGrids {
  PhantomGrid ct, pet, mr;
};

// The grids at a scale, without generating any data. At scale 1: CT
// 512x512x162 at 0.977x0.977x3 mm and PET 128x128x162 at 3.906x3.906x3 mm,
// both axis-aligned (i along +x, j along +y, k along +z) over the same box
// centred on the world origin; MR 256x256x120 at 1.5x1.5x3 mm, rotated 7
// degrees about z and 3 about x, centred on (4, -6, -65): it covers neck to
// pelvis (z about -245..115), not the head. Each axis has round(n * scale)
// voxels (at least 2) spread over the same extent in mm. Throws Error unless
// 0 < scale <= 2.
PhantomGrids phantom_grids(double scale = 1.0);

// The true lesions (the same list make_phantom returns).
std::vector<Lesion> phantom_lesions();

// Centre (world mm) of a named structure, well inside it, for placing
// closeups and for tests: "brain" (white matter), "heart" (the left
// ventricle's blood pool), "myocardium" (the left ventricle's lateral wall),
// "lung_right", "lung_left", "liver", "stomach", "spleen", "kidney_right",
// "kidney_left" (parenchyma), "bladder", "aorta", "vertebra" (mid-body of
// L3), "skull" (the vault's outer table, on its side), "fat" (anterior
// abdominal subcutaneous fat), "soft_tissue" (anterior abdominal wall
// muscle). Throws Error naming the organ when unknown.
glm::dvec3 phantom_organ_center_mm(const std::string& organ);
glm::dvec3 phantom_bladder_center_mm();

// One scan of the phantom's patient: where the body lies in the scanner,
// which lesions it carries and the figures behind its SUV. The body is
// defined in the baseline scan's world; `pose` maps it into this scan's
// world (identity: the baseline, where patient and scanner worlds agree).
struct PhantomStudy {
  glm::dmat4 pose{1.0};                 // body (baseline world) -> this scan's world, rigid
  std::vector<Lesion> lesions;          // centres in the body's frame (baseline world)
  double weight_kg = kPhantomWeightKg;
  double dose_at_scan_bq = kPhantomInjectedDoseBq;  // injected dose decayed to the scan time
  PatientBody patient;                  // the PET's PatientWeight/Size/Sex (0: unknown)
  uint64_t noise_stream = 0;            // 0: the baseline's noise; others draw independent noise
  bool with_mr = true;                  // false: PET/CT only (mr left empty)
};

// The baseline scan: identity pose, phantom_lesions(), the constants above,
// patient size and sex unknown (the demo's scan).
PhantomStudy baseline_study();

// Generates the three volumes, the slices spread over the machine's cores.
Phantom make_phantom(double scale = 1.0);
// The same for any scan of the patient: make_phantom(scale) is
// make_phantom_study(baseline_study(), scale) bit for bit. The lesions the
// result lists are in the scan's world (pose applied). Throws Error for a
// pose that is not rigid or more than kMaxPhantomLesions lesions.
Phantom make_phantom_study(const PhantomStudy& study, double scale = 1.0);
constexpr int kMaxPhantomLesions = 8;

}  // namespace closeup
