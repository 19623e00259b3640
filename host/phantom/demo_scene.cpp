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
  const glm::dvec4 q = overview_rotation(s.overview);
  auto lesion = [&](const std::string& name) {
    for (const Lesion& l : ph.lesions)
      if (l.name == name) return l;
    throw Error("phantom has no lesion '" + name + "'");
  };
  Closeup throat;
  throat.kind = CloseupKind::Volume3D;
  throat.volumes = {"CT", "PET"};
  throat.style3d = Style3D::Ghosting;
  throat.center_mm = lesion("throat").center_mm;
  throat.size_mm = 70;
  throat.rotation = q;
  throat.importance = 0.8;
  throat.annotation = "throat: hot nodule";
  Closeup chest;
  chest.kind = CloseupKind::Slice2D;
  chest.volumes = {"CT", "PET"};
  chest.style2d = Style2D::Fused;
  chest.alignment = Alignment::Axial;
  chest.normal = alignment_normal(Alignment::Axial);
  chest.center_mm = lesion("chest").center_mm;
  chest.size_mm = 110;
  chest.importance = 0.9;
  chest.annotation = "right lung mass";
  Closeup abdomen;
  abdomen.kind = CloseupKind::Volume3D;
  abdomen.volumes = {"CT", "PET"};
  abdomen.style3d = Style3D::PetModulatedCt;
  abdomen.center_mm = lesion("abdomen").center_mm;
  abdomen.size_mm = 60;
  abdomen.rotation = q;
  abdomen.importance = 0.7;
  Closeup bladder;
  bladder.kind = CloseupKind::Volume3D;
  bladder.volumes = {"PET"};
  bladder.style3d = Style3D::Mip;
  bladder.center_mm = 0.5 * (lesion("bladder_adjacent").center_mm + phantom_bladder_center_mm());
  bladder.size_mm = 80;
  bladder.rotation = q;
  bladder.importance = 0.5;
  bladder.annotation = "spot beside bladder";
  Closeup mri;
  mri.kind = CloseupKind::Slice2D;
  mri.volumes = {"MR"};
  mri.style2d = Style2D::Slice;
  mri.alignment = Alignment::Coronal;
  mri.normal = alignment_normal(Alignment::Coronal);
  mri.center_mm = lesion("abdomen").center_mm;
  mri.size_mm = 90;
  mri.importance = 0.6;
  // The chest lesion's slice twice, side by side, each closeup with its own
  // CT window (Closeup::display): lung and bone.
  auto ct_window = [&](const std::string& preset, const std::string& note) {
    Closeup c;
    c.kind = CloseupKind::Slice2D;
    c.volumes = {"CT"};
    c.style2d = Style2D::Slice;
    c.alignment = Alignment::Axial;
    c.normal = alignment_normal(Alignment::Axial);
    c.center_mm = lesion("chest").center_mm;
    c.size_mm = 140;
    c.importance = 0.55;
    const WindowPreset& p = window_preset(preset, Modality::CT);
    c.display["CT"].window = p.range;
    c.display["CT"].window_preset = p.name;
    c.annotation = note;
    return c;
  };
  s.closeups = {throat, chest, abdomen, bladder, mri, ct_window("lung", "lung window"), ct_window("bone", "bone window")};
  return s;
}

}  // namespace closeup
