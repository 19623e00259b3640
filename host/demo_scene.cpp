#include "host/demo_scene.h"

#include "host/error.h"

namespace closeup {

Scene figure1_scene(const Phantom& ph, const std::string& ct, const std::string& pet, const std::string& mr) {
  Scene s;
  auto vol = [](const std::string& name, const std::string& path, Modality m) {
    VolumeStyle v;
    v.name = name;
    v.path = v.resolved_path = path;
    v.modality = m;
    fill_style_defaults(v);
    return v;
  };
  s.volumes = {vol("CT", ct, Modality::CT), vol("PET", pet, Modality::PT), vol("MR", mr, Modality::MR)};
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
  s.closeups = {throat, chest, abdomen, bladder, mri};
  return s;
}

}  // namespace closeup
