// The scene: plain data that the renderer, the layout, the viewer and the
// session file all read; only edits change it (docs/design.md "Top level").
#pragma once

#include <array>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "host/core/volume.h"
#include "kernels/shared/enums.h"

namespace closeup {

// All parse_* functions throw Error "unknown <what> '<s>' (expected ...)"
// for a name they don't know; names are case-sensitive.

// Values from kernels/shared/enums.h: an int(Lut) is the kernels' CuLut.
enum class Lut { Gray = CU_LUT_GRAY, InvertedGray = CU_LUT_INVERTED_GRAY, Hot = CU_LUT_HOT, Rainbow = CU_LUT_RAINBOW };
const char* lut_name(Lut l);                  // "gray", "inverted-gray", "hot", "rainbow"
Lut parse_lut(const std::string& s);          // throws Error naming the value

enum class View { Anterior, Posterior, Left, Right, Superior, Inferior };
const char* view_name(View v);                // "anterior", ..., "inferior"
View parse_view(const std::string& s);        // throws Error naming the value

// How a MIP takes the max along a ray (docs/design.md "Accuracy"): of its
// samples; of the trilinear interpolant within 0.05% of the volume's range
// (refined, the default); or exactly.
enum class MipMode { Sampled, Refined, Exact };
const char* mip_mode_name(MipMode m);         // "sampled", "refined", "exact"
MipMode parse_mip_mode(const std::string& s); // throws Error naming the value

// Transfer-function control point in data units (physical values).
struct TfPoint {
  double value;
  float r, g, b, a;                           // 0..1; a as make_tf_table reads it
};

// Shaded volume rendering of a volume in the 3D closeups' dvr, fusion,
// pet-modulated-ct and ghosting styles (kernels/shared/shading.h: Blinn-Phong
// with a headlight from the sample's world gradient). What is left empty
// takes the value below it: a closeup's override, then the volume's style,
// then shading_defaults(modality).
// The shading terms besides on/off, one list (name, default) that
// ShadingParams, Shading, their comparison and resolution, the kernels'
// CuStyle (closeup_pass.cpp) and the closeups' content keys all take:
// ambient, diffuse and specular weights, the specular exponent, and the
// gradient-magnitude opacity modulation (extinction scaled by
// min(1, |gradient| / gradient_scale), gradient in data units per mm; 0: off).
#define CLOSEUP_SHADING_TERMS(X) \
  X(ambient, 0.3)                \
  X(diffuse, 0.7)                \
  X(specular, 0.25)              \
  X(shininess, 24.0)             \
  X(gradient_scale, 0.0)

struct Shading {
  std::optional<bool> on;
#define CLOSEUP_SHADING_OPTIONAL(name, value) std::optional<double> name;
  CLOSEUP_SHADING_TERMS(CLOSEUP_SHADING_OPTIONAL)
#undef CLOSEUP_SHADING_OPTIONAL
  bool empty() const {
#define CLOSEUP_SHADING_UNSET(name, value) &&!name
    return !on CLOSEUP_SHADING_TERMS(CLOSEUP_SHADING_UNSET);
#undef CLOSEUP_SHADING_UNSET
  }
};
struct ShadingParams {
  bool on = false;
#define CLOSEUP_SHADING_FIELD(name, value) double name = value;
  CLOSEUP_SHADING_TERMS(CLOSEUP_SHADING_FIELD)
#undef CLOSEUP_SHADING_FIELD
  bool operator==(const ShadingParams& o) const {
#define CLOSEUP_SHADING_EQUAL(name, value) &&name == o.name
    return on == o.on CLOSEUP_SHADING_TERMS(CLOSEUP_SHADING_EQUAL);
#undef CLOSEUP_SHADING_EQUAL
  }
};
// On for CT, MR and other anatomy, off for PET (its uptake has no surfaces
// worth lighting); the same terms for all.
ShadingParams shading_defaults(Modality m);
// `s`'s settings over `base`.
ShadingParams resolve_shading(ShadingParams base, const Shading& s);

// How a volume is shown wherever it appears (overview, closeups).
struct VolumeStyle {
  std::string name;                           // the volume's name in the scene
  std::string path;                           // as given (absolute or session-relative)
  // Absolute, lexically normalised path that `path` names. Filled by the
  // session loader; when empty, `path` is taken relative to the current
  // directory (a scene built from command-line arguments).
  std::string resolved_path;
  // Registration (optional): a 4x4 text matrix or ITK .tfm/.txt file mapping
  // this volume's world to the reference world (host/transform_io.h).
  std::string transform, resolved_transform;
  Modality modality = Modality::Other;
  std::optional<glm::dvec2> window;           // lo < hi in data units; empty = derive from data
  // The window preset it was given by (window_preset.h), "" for numbers: a
  // fixed preset also sets `window`; "auto" leaves it empty, and each view
  // derives it from the values it shows. `window`, when set, is what is shown.
  std::string window_preset;
  std::optional<Lut> lut;                     // shown alone (overview, slice, MIP)
  // LUT when this volume is blended over another one (fusion, fused slice):
  // PET is read as hot-on-gray, while its overview MIP reads best inverted.
  std::optional<Lut> fused_lut;
  std::vector<TfPoint> tf;                    // sorted by value; empty = derive from data
  Shading shading;                            // 3D closeups; empty = shading_defaults(modality)
  // The time point (Scene::timepoints) whose study this volume belongs to;
  // 0 in a scene of one study.
  size_t timepoint = 0;
};

// Defaults per modality, filled in by the session loader where a volume
// gives no window, lut, fused_lut or tf:
//   CT: window [-160, 240] HU (soft tissue), gray, fused gray, and
//       default_tf(CT, window) (transfer_function.h): soft tissue faint,
//       bone opaque.
//   PT: no window (values are SUV when the data has an SUV factor, else
//       its stored units, which only the data knows: the renderer derives
//       the window, SUV 0..7 or the value range), inverted-gray, fused hot,
//       no TF (the renderer takes default_tf(PT, derived window)).
//   MR, other: no window, no TF (both derived from the data), gray, fused gray.
// The returned style has empty name and path.
VolumeStyle default_style(Modality m);
// Fills in whatever `style` leaves empty from default_style(style.modality).
void fill_style_defaults(VolumeStyle& style);

struct OverviewSettings {
  std::string reference;                      // volume name the overview shows
  View view = View::Anterior;
  double azimuth_deg = 0.0, elevation_deg = 0.0;
  std::optional<double> fov_mm;               // default: reference box diagonal
  std::optional<glm::dvec3> center_mm;        // default: reference box centre
  double step = 0.5;                          // in units of the smallest spacing
  // Default: PT: the PET's window (a fixed SUV scale); others: from the
  // MIP's own values (window_preset.h auto).
  std::optional<glm::dvec2> window;
  std::string window_preset;                  // as VolumeStyle::window_preset
  std::optional<Lut> lut;
  bool perspective = false;
  MipMode mip = MipMode::Refined;
};

// Overview camera orientation (docs/design.md "Overview camera") as the
// quaternion (w, x, y, z) that maps camera axes (right = +X, up = +Y,
// forward = -Z) to world: the rotation a new 3D closeup starts with.
glm::dvec4 overview_rotation(const OverviewSettings& o);

enum class CloseupKind { Slice2D, Volume3D };
// Values from kernels/shared/enums.h (CuStyle3D, CuStyle2D).
enum class Style3D {
  Mip = CU_3D_MIP,
  Dvr = CU_3D_DVR,
  Iso = CU_3D_ISO,
  Fusion = CU_3D_FUSION,
  PetModulatedCt = CU_3D_PET_CT,
  Ghosting = CU_3D_GHOSTING
};
enum class Style2D { Slice = CU_2D_SLICE, Mip = CU_2D_MIP, Mean = CU_2D_MEAN, Fused = CU_2D_FUSED };
enum class Alignment { Axial, Coronal, Sagittal, Oblique };

const char* closeup_kind_name(CloseupKind k);        // "2d", "3d"
CloseupKind parse_closeup_kind(const std::string& s);
const char* style3d_name(Style3D s);                 // "mip", "dvr", "iso", "fusion",
Style3D parse_style3d(const std::string& s);         // "pet-modulated-ct", "ghosting"
const char* style2d_name(Style2D s);                 // "slice", "mip", "mean", "fused"
Style2D parse_style2d(const std::string& s);
// Every name, as messages list them: "mip, dvr, ... or ghosting".
std::string style3d_names();
std::string style2d_names();
const char* alignment_name(Alignment a);             // "axial", "coronal", "sagittal", "oblique"
Alignment parse_alignment(const std::string& s);

// Slice normal of an axis-aligned 2D closeup (docs/design.md "2D closeup"):
// axial (0,0,1), coronal (0,1,0), sagittal (1,0,0). Oblique has none of its
// own: throws Error.
glm::dvec3 alignment_normal(Alignment a);

// How one closeup shows one of its volumes where that differs from the
// volume's own style (the paper gives each closeup its own style
// variables); what is left empty comes from the volume's style.
struct DisplayOverride {
  std::optional<glm::dvec2> window;           // data units, as VolumeStyle::window
  std::string window_preset;                  // as VolumeStyle::window_preset
  std::optional<Lut> lut;                     // shown alone
  std::vector<TfPoint> tf;                    // empty: the volume's (or its default for this window)
  Shading shading;                            // over the volume's shading
  // (The iso value, `display.V.iso` in the session, is Closeup::iso_value.)
  bool empty() const { return !window && window_preset.empty() && !lut && tf.empty() && shading.empty(); }
};

// Ghosting of a 3D closeup (kernels/shared/shading.h ghost_factor): the
// context's extinction is scaled by (1 - |n . v|)^kappa, faded out with the
// distance from the closeup's centre (the focus) over falloff_mm. Empty:
// kappa kGhostKappa, falloff the sphere's diameter (host/gpu/closeup_pass.h).
struct Ghosting {
  std::optional<double> kappa;                // >= 0
  std::optional<double> falloff_mm;           // > 0
};

// Where a closeup stands in the hotspot reading: `closeup
// hotspots --out` proposes every candidate lesion as a closeup (Candidate);
// in the viewer the reader accepts it (Accepted) or rejects it, which
// removes the closeup (undo brings it back). None: not a hotspot closeup.
// Session key "hotspot": "candidate" | "accepted" (absent for None).
enum class HotspotReview { None, Candidate, Accepted };

struct Closeup {
  CloseupKind kind = CloseupKind::Volume3D;
  std::vector<std::string> volumes;           // names, in the scene's volumes
  Style3D style3d = Style3D::Mip;
  Style2D style2d = Style2D::Slice;
  glm::dvec3 center_mm{0.0};                  // anchor = volume centre
  double size_mm = 60.0;                      // 3D: sphere diameter; 2D: shown width
  glm::dvec4 rotation{1, 0, 0, 0};            // 3D: unit quaternion w, x, y, z (camera -> world)
  Alignment alignment = Alignment::Axial;     // 2D
  glm::dvec3 normal{0, 0, 1};                 // 2D: unit normal (derived unless oblique)
  double thickness_mm = 0.0;                  // 2D slab thickness (0 = single sample)
  std::optional<double> iso_value;            // 3D iso style: data units
  Ghosting ghosting;                          // 3D ghosting style
  double importance = 0.5;                    // (0, 1]
  // Screen domain (optional until laid out): 3D circle centre + radius,
  // 2D rectangle centre + size, all in pixels.
  std::optional<glm::dvec2> center_px;
  std::optional<double> radius_px;
  std::optional<glm::dvec2> size_px;
  // How much the layout shrank it below its importance's size
  // (layout::Item::squeeze); the next layout starts from it while the
  // screen domain is kept. Saved (key "squeeze", when below 1) so that a
  // reopened session lays out to the same picture.
  double squeeze = 1.0;
  bool pinned = false;                        // the layout leaves its screen domain alone
  std::string annotation;                     // free text shown next to the closeup
  HotspotReview hotspot = HotspotReview::None;
  // Per volume name (one of `volumes`): this closeup's own display.
  std::map<std::string, DisplayOverride> display;
  // The PET figures its label shows (host/analysis/quantitation.h), any of
  // kLabelFigures in this order; unset: {"suvmax"}; empty: none.
  std::optional<std::vector<std::string>> figures;
  // Follow-up reading: the lesion this closeup shows ("L1", as in
  // Scene::response), shared by a baseline closeup and its follow-up twin
  // (the closeup of the same lesion on the other time point's volumes);
  // empty: not a lesion of the response.
  std::string lesion;
};

// Names a closeup's `figures` may hold.
inline const std::vector<std::string> kLabelFigures = {"suvmax", "suvpeak", "suvmean", "mtv", "tlg", "domain_suvmax"};

struct ImageSettings {
  int width = 1024, height = 1024;
};

// Global constants of the layout's force model (paper section 3.2), stored
// with the session so that a report reopens with the same layout.
struct LayoutConstants {
  double c_c = 1.0;            // centering force, relative to the image size
  double c_d = 1.0;            // repulsion between closeups, relative to the image size
  double c_a = 1.0;            // attraction to the anchor, relative to the image size
  // Closeup size (2D: width, 3D: diameter) as a fraction of the smaller image
  // side, at importance -> 0 and at importance 1.
  double min_size_frac = 0.08;
  double max_size_frac = 0.22;
};

// One study of the patient (docs/design.md "Time points"): a follow-up
// reading holds the baseline, then the follow-up. Each volume names its
// time point (VolumeStyle::timepoint) and keeps its own SUV tags (dose,
// uptake time and weight differ between scans).
struct TimePoint {
  std::string name;                           // "baseline", "follow-up"
  // Registration of this study to the first one's world, for all its
  // volumes (an ITK transform file or a 4x4 matrix, host/io/transform_io.h);
  // empty for the first time point. As VolumeStyle::transform.
  std::string transform, resolved_transform;
};

// One lesion's figures at one time point, in ResponseSummary::units.
struct LesionFigures {
  bool present = false;                       // a hotspot above that scan's PERCIST threshold
  double suvmax = 0, suvpeak = 0, mtv_ml = 0, tlg = 0;
};

// One lesion of the response (host/analysis/response.h LesionResponse).
struct LesionChange {
  std::string lesion;                         // "L1", ...: the closeups' `lesion`
  std::string status;                         // "matched", "new", "gone"
  LesionFigures baseline, follow_up;
  // Changes in % (follow-up vs baseline); empty where the baseline figure is 0.
  std::optional<double> suvmax_change_pct, suvpeak_change_pct, mtv_change_pct, tlg_change_pct;
  std::string category;                       // PERCIST 1.0: "CMR", "PMR", "SMD", "PMD"
};

// The response of the follow-up to the baseline as `closeup compare`
// measured it, kept with the session so that the viewer's panel, the labels
// and the report show the figures that were read. Empty: no response.
struct ResponseSummary {
  std::string units;                          // "SUL" or "SUVbw"
  std::string patient;                        // PERCIST category of the patient (or "NE")
  std::optional<double> hottest_change_pct;   // the hottest-lesion rule's SULpeak change
  std::vector<LesionChange> lesions;
  bool empty() const { return patient.empty() && lesions.empty(); }
};

struct Scene {
  // The studies, in reading order; empty: one study (a version-1 session).
  std::vector<TimePoint> timepoints;
  std::vector<VolumeStyle> volumes;
  ImageSettings image;
  OverviewSettings overview;
  std::vector<Closeup> closeups;
  LayoutConstants layout;
  // The SUV a PET is shown in (host/io/suv.h): "bw", "lbm" (SUL,
  // Janmahasatian), "lbm-james" or "bsa"; session key "suv".
  std::string suv = "bw";
  ResponseSummary response;
};

// The volume with this name, or nullptr.
const VolumeStyle* find_volume(const Scene& scene, const std::string& name);

// The time point a closeup shows: its first volume's (0 when unknown).
size_t closeup_timepoint(const Scene& scene, const Closeup& c);
// The index of c's twin (same lesion, other time point), or -1.
int find_twin(const Scene& scene, size_t c);
// The response row of a lesion, or nullptr.
const LesionChange* find_lesion(const Scene& scene, const std::string& lesion);

}  // namespace closeup
