#include "host/phantom/demo_scene.h"

#include <filesystem>

#include <glm/gtc/matrix_transform.hpp>

#include "host/core/error.h"
#include "host/io/image_io.h"
#include "host/io/nifti_io.h"
#include "host/io/suv.h"
#include "host/io/transform_io.h"
#include "host/scene/window_preset.h"

namespace closeup {

namespace fs = std::filesystem;

glm::dmat4 phantom_mr_misregistration() {
  const glm::dmat4 rx = glm::rotate(glm::dmat4(1.0), glm::radians(4.0), glm::dvec3(1, 0, 0));
  const glm::dmat4 rz = glm::rotate(glm::dmat4(1.0), glm::radians(2.0), glm::dvec3(0, 0, 1));
  return glm::translate(glm::dmat4(1.0), glm::dvec3(6, -5, 9)) * rz * rx;
}

PhantomFiles write_phantom_files(const Phantom& ph, const std::string& dir, bool compress) {
  ensure_directory(dir);
  const std::string ext = compress ? ".nii.gz" : ".nii";
  auto at = [&](const std::string& f) { return fs::absolute(fs::path(dir) / f).lexically_normal().string(); };
  PhantomFiles f{at("ct" + ext), at("pet" + ext), at("mr" + ext), at("mr_to_ct.tfm")};
  save_nifti(ph.ct, f.ct);
  // The PET file is in SUV (the phantom's SUV factor applied), as a PET
  // reads on a workstation; its header records units SUVbw.
  Volume pet = ph.pet;
  express_in_suv(pet);
  save_nifti(pet, f.pet);
  Volume mr = ph.mr;
  mr.index_to_world = phantom_mr_misregistration() * mr.index_to_world;
  save_nifti(mr, f.mr);
  // registration maps the MRI file's world back to the patient (CT) world.
  save_itk_transform(glm::inverse(phantom_mr_misregistration()), f.mr_transform);
  return f;
}

namespace {

// Camera (closeup rotation) looking from a named side, turned by azimuth
// (counter-clockwise about +z seen from above) and elevation (positive
// looks down), as the overview's camera is set.
glm::dvec4 view_rotation(View v, double azimuth_deg, double elevation_deg) {
  OverviewSettings o;
  o.view = v;
  o.azimuth_deg = azimuth_deg;
  o.elevation_deg = elevation_deg;
  return overview_rotation(o);
}

}  // namespace

Scene figure1_scene(const Phantom& ph, const PhantomFiles& files) {
  Scene s;
  auto vol = [](const std::string& name, const std::string& path, Modality m) {
    VolumeStyle v;
    v.name = name;
    v.path = v.resolved_path = path;
    v.modality = m;
    fill_style_defaults(v);
    return v;
  };
  s.volumes = {vol("CT", files.ct, Modality::CT), vol("PET", files.pet, Modality::PT), vol("MR", files.mr, Modality::MR)};
  s.volumes[2].transform = s.volumes[2].resolved_transform = files.mr_transform;
  s.image = {1024, 1024};
  s.overview.reference = "PET";
  auto lesion = [&](const std::string& name) {
    for (const Lesion& l : ph.lesions)
      if (l.name == name) return l;
    throw Error("phantom has no lesion '" + name + "'");
  };
  auto closeup_3d = [](Style3D style, glm::dvec3 center, double size, glm::dvec4 rotation, double importance,
                       const std::string& note) {
    Closeup c;
    c.kind = CloseupKind::Volume3D;
    c.volumes = {"CT", "PET"};
    c.style3d = style;
    c.center_mm = center;
    c.size_mm = size;
    c.rotation = rotation;
    c.importance = importance;
    c.annotation = note;
    return c;
  };
  auto closeup_2d = [](std::vector<std::string> volumes, Style2D style, Alignment a, glm::dvec3 center, double size,
                       double importance, const std::string& note) {
    Closeup c;
    c.kind = CloseupKind::Slice2D;
    c.volumes = std::move(volumes);
    c.style2d = style;
    c.alignment = a;
    c.normal = alignment_normal(a);
    c.center_mm = center;
    c.size_mm = size;
    c.importance = importance;
    c.annotation = note;
    return c;
  };
  auto ct_window = [](Closeup c, const std::string& preset) {
    const WindowPreset& p = window_preset(preset, Modality::CT);
    c.display["CT"].window = p.range;
    c.display["CT"].window_preset = p.name;
    return c;
  };
  // 3D closeups, each looking at its lesion where its anatomy shows best
  // (ghosting: the CT's surfaces fade where they face the viewer and stay at
  // silhouettes, so the uptake inside shows through): the throat node from
  // the front left, beside the trachea with the cervical spine behind it;
  // the chest mass from the right and in front, inside the rib cage among
  // the lung's vessels; the para-aortic node from behind on the left,
  // between the left kidney, the psoas and the spine (PET-modulated CT);
  // the spot beside the bladder from the front and above, beside the
  // bladder's wall, and once more as a PET MIP, which separates it from
  // the bladder's glow (section 5). The 2D closeups use the windows that
  // suit them: the abdomen fused over the CT's own soft-tissue window, the
  // chest slice in a lung window of its own, the coronal MRI through the
  // para-aortic node beside the psoas and the spine.
  // The order is part of the demo's interface: the viewer tests address
  // closeups by index (0, 2, 3: 3D; 1: the fused slice; 5: a CT window of
  // its own; 6: the PET MIP).
  // Every closeup is centred on its lesion's centre in the phantom's lesion
  // table, so each label's figures are that lesion's.
  const Lesion throat = lesion("throat"), chest = lesion("chest"), abdomen = lesion("abdomen");
  const glm::dvec3 bladder_spot = lesion("bladder_adjacent").center_mm;
  Closeup pet_mip = closeup_3d(Style3D::Mip, bladder_spot, 80, view_rotation(View::Anterior, 0, 0), 0.45,
                               "spot beside bladder (PET)");
  pet_mip.volumes = {"PET"};
  // The chest closeup's CT shows the lung's contrast-filled vessels (about
  // 170 HU, transparent in the default CT transfer function) in red under
  // the bone, and leaves lung and soft tissue clear.
  Closeup chest_3d = closeup_3d(Style3D::Ghosting, chest.center_mm, 110,
                                view_rotation(View::Right, 30, 10), 0.9, "right lung mass");
  chest_3d.display["CT"].tf = {{-1000, 0, 0, 0, 0},          {90, 0, 0, 0, 0},
                               {140, 0.9f, 0.3f, 0.25f, 0.25f}, {210, 0.95f, 0.4f, 0.3f, 0.35f},
                               {260, 0.95f, 0.92f, 0.85f, 0.25f}, {1200, 1, 1, 0.95f, 0.6f}};
  s.closeups = {
      closeup_3d(Style3D::Ghosting, throat.center_mm, 80,
                 view_rotation(View::Anterior, 45, 15), 0.8, "throat: hot node"),
      closeup_2d({"CT", "PET"}, Style2D::Fused, Alignment::Axial, abdomen.center_mm, 120, 0.7,
                 "abdomen, soft-tissue window"),
      closeup_3d(Style3D::PetModulatedCt, abdomen.center_mm, 100,
                 view_rotation(View::Posterior, -50, 20), 0.7, "para-aortic node"),
      closeup_3d(Style3D::Ghosting, bladder_spot, 100, view_rotation(View::Anterior, 0, 35), 0.55,
                 "spot beside bladder"),
      closeup_2d({"MR"}, Style2D::Slice, Alignment::Coronal, abdomen.center_mm, 110, 0.5,
                 "T1 MRI"),
      ct_window(closeup_2d({"CT"}, Style2D::Slice, Alignment::Axial, chest.center_mm, 140, 0.6, "lung window"), "lung"),
      pet_mip,
      chest_3d,
  };
  return s;
}

}  // namespace closeup
