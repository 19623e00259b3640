#include "host/scene/scene.h"
#include "host/scene/window_preset.h"

#include <cmath>

#include <glm/gtc/quaternion.hpp>

#include "host/scene/camera.h"
#include "host/core/error.h"
#include "host/scene/transfer_function.h"

namespace closeup {

namespace {

// One table per enum keeps names and parsing in step.
template <class E, size_t N>
struct NameTable {
  const char* what;                           // "lut", "view", ... for messages
  std::array<std::pair<E, const char*>, N> entries;

  const char* name(E e) const {
    for (const auto& [value, text] : entries)
      if (value == e) return text;
    return "?";
  }
  E parse(const std::string& s) const {
    for (const auto& [value, text] : entries)
      if (s == text) return value;
    throw Error("unknown " + std::string(what) + " '" + s + "' (expected " + names() + ")");
  }
  std::string names() const {
    std::string list;
    for (size_t i = 0; i < N; ++i) {
      if (i) list += i + 1 == N ? " or " : ", ";
      list += entries[i].second;
    }
    return list;
  }
};

constexpr NameTable<Lut, 4> kLuts{
    "lut",
    {{{Lut::Gray, "gray"}, {Lut::InvertedGray, "inverted-gray"}, {Lut::Hot, "hot"},
      {Lut::Rainbow, "rainbow"}}}};

constexpr NameTable<View, 6> kViews{
    "view",
    {{{View::Anterior, "anterior"}, {View::Posterior, "posterior"}, {View::Left, "left"},
      {View::Right, "right"}, {View::Superior, "superior"}, {View::Inferior, "inferior"}}}};

constexpr NameTable<MipMode, 3> kMipModes{
    "MIP mode", {{{MipMode::Sampled, "sampled"}, {MipMode::Refined, "refined"}, {MipMode::Exact, "exact"}}}};

constexpr NameTable<CloseupKind, 2> kKinds{
    "closeup kind", {{{CloseupKind::Slice2D, "2d"}, {CloseupKind::Volume3D, "3d"}}}};

constexpr NameTable<Style3D, 6> kStyles3D{
    "3D style",
    {{{Style3D::Mip, "mip"}, {Style3D::Dvr, "dvr"}, {Style3D::Iso, "iso"},
      {Style3D::Fusion, "fusion"}, {Style3D::PetModulatedCt, "pet-modulated-ct"},
      {Style3D::Ghosting, "ghosting"}}}};

constexpr NameTable<Style2D, 4> kStyles2D{
    "2D style",
    {{{Style2D::Slice, "slice"}, {Style2D::Mip, "mip"}, {Style2D::Mean, "mean"},
      {Style2D::Fused, "fused"}}}};

constexpr NameTable<Alignment, 4> kAlignments{
    "alignment",
    {{{Alignment::Axial, "axial"}, {Alignment::Coronal, "coronal"},
      {Alignment::Sagittal, "sagittal"}, {Alignment::Oblique, "oblique"}}}};

}  // namespace

const char* lut_name(Lut l) { return kLuts.name(l); }
Lut parse_lut(const std::string& s) { return kLuts.parse(s); }
const char* view_name(View v) { return kViews.name(v); }
View parse_view(const std::string& s) { return kViews.parse(s); }
const char* mip_mode_name(MipMode m) { return kMipModes.name(m); }
MipMode parse_mip_mode(const std::string& s) { return kMipModes.parse(s); }
const char* closeup_kind_name(CloseupKind k) { return kKinds.name(k); }
CloseupKind parse_closeup_kind(const std::string& s) { return kKinds.parse(s); }
const char* style3d_name(Style3D s) { return kStyles3D.name(s); }
Style3D parse_style3d(const std::string& s) { return kStyles3D.parse(s); }
const char* style2d_name(Style2D s) { return kStyles2D.name(s); }
Style2D parse_style2d(const std::string& s) { return kStyles2D.parse(s); }
std::string style3d_names() { return kStyles3D.names(); }
std::string style2d_names() { return kStyles2D.names(); }
const char* alignment_name(Alignment a) { return kAlignments.name(a); }
Alignment parse_alignment(const std::string& s) { return kAlignments.parse(s); }

glm::dvec3 alignment_normal(Alignment a) {
  switch (a) {
    case Alignment::Axial: return {0, 0, 1};
    case Alignment::Coronal: return {0, 1, 0};
    case Alignment::Sagittal: return {1, 0, 0};
    case Alignment::Oblique: break;
  }
  throw Error("an oblique 2D closeup has no derived normal: it must be given");
}

ShadingParams shading_defaults(Modality m) {
  ShadingParams p;
  p.on = m != Modality::PT;
  return p;
}

ShadingParams resolve_shading(ShadingParams p, const Shading& s) {
  if (s.on) p.on = *s.on;
#define CLOSEUP_SHADING_OVER(name, value) \
  if (s.name) p.name = *s.name;
  CLOSEUP_SHADING_TERMS(CLOSEUP_SHADING_OVER)
#undef CLOSEUP_SHADING_OVER
  return p;
}

VolumeStyle default_style(Modality m) {
  VolumeStyle s;
  s.modality = m;
  switch (m) {
    case Modality::CT:
      // W400/L40: the usual soft-tissue window.
      s.window = glm::dvec2(-160.0, 240.0);
      s.lut = Lut::Gray;
      s.fused_lut = Lut::Gray;
      // One CT default for the whole program: air clear, soft tissue faint,
      // bone opaque (transfer_function.cpp).
      s.tf = default_tf(Modality::CT, *s.window);
      break;
    case Modality::PT:
      s.lut = Lut::InvertedGray;
      s.fused_lut = Lut::Hot;
      break;
    case Modality::MR:
    case Modality::Other:
      s.lut = Lut::Gray;
      s.fused_lut = Lut::Gray;
      break;
  }
  return s;
}

void fill_style_defaults(VolumeStyle& style) {
  const VolumeStyle d = default_style(style.modality);
  if (!style.window && style.window_preset != kAutoWindow) style.window = d.window;
  if (!style.lut) style.lut = d.lut;
  if (!style.fused_lut) style.fused_lut = d.fused_lut;
  if (style.tf.empty()) style.tf = d.tf;
}

glm::dvec4 overview_rotation(const OverviewSettings& o) {
  glm::dvec3 f2, u2, right;
  overview_axes(o, f2, u2, right);
  // Columns are the images of camera +X, +Y, +Z (= -forward).
  const glm::dmat3 m(right, u2, -f2);
  const glm::dquat q = glm::normalize(glm::quat_cast(m));
  return {q.w, q.x, q.y, q.z};
}

const VolumeStyle* find_volume(const Scene& scene, const std::string& name) {
  for (const VolumeStyle& v : scene.volumes)
    if (v.name == name) return &v;
  return nullptr;
}

size_t closeup_timepoint(const Scene& scene, const Closeup& c) {
  const VolumeStyle* v = c.volumes.empty() ? nullptr : find_volume(scene, c.volumes.front());
  return v ? v->timepoint : 0;
}

int find_twin(const Scene& scene, size_t c) {
  const Closeup& a = scene.closeups.at(c);
  if (a.lesion.empty()) return -1;
  const size_t t = closeup_timepoint(scene, a);
  for (size_t i = 0; i < scene.closeups.size(); ++i)
    if (i != c && scene.closeups[i].lesion == a.lesion && closeup_timepoint(scene, scene.closeups[i]) != t)
      return int(i);
  return -1;
}

const LesionChange* find_lesion(const Scene& scene, const std::string& lesion) {
  for (const LesionChange& l : scene.response.lesions)
    if (l.lesion == lesion) return &l;
  return nullptr;
}

}  // namespace closeup
