#include "host/frame/frame_passes.h"

#include <cmath>
#include <limits>

#include "host/frame/dirty_key.h"
#include "host/scene/closeup_geometry.h"

namespace closeup {

bool OverviewOutputs::serves(const std::string& k, const OverviewRequest& req) const {
  const double floor = raw ? -std::numeric_limits<double>::infinity() : request.window.x;
  return k == key && (raw || !req.raw) && req.window.x >= floor;
}

std::string overview_key(const OverviewCamera& cam, const OverviewRequest& req) {
  DirtyKey k;
  k.add(cam.center).add(cam.forward).add(cam.up).add(cam.pixel_mm).add(cam.width).add(cam.height).add(cam.perspective);
  k.add(req.volume).add(req.step).add(int(req.mip));
  return k.str();
}

bool reads_window(const CuCloseup& c, const std::vector<ShownVolume>& shown, int slot) {
  // kernels/closeups.cl shade_packet: a 2D closeup or a 3D MIP keeps its
  // values (shared/value_colour.h); a 3D closeup marched by dvr_march
  // (DVR, and the blending styles with one volume) or by multi_march's
  // fusion and ghosting classifies every sample by its transfer function
  // alone; multi_march's PET-modulated CT reads the (first) PET's window and
  // fused LUT, or every volume's where none is a PET.
  if (c.kind != CU_KIND_3D || c.style == CU_3D_MIP) return false;
  const bool blends = c.style == CU_3D_FUSION || c.style == CU_3D_GHOSTING || c.style == CU_3D_PET_CT;
  if (c.style == CU_3D_DVR || (blends && c.volume_count == 1)) return false;
  if (c.style == CU_3D_FUSION || c.style == CU_3D_GHOSTING) return false;
  if (c.style != CU_3D_PET_CT) return true;
  const int slots[CU_MAX_CLOSEUP_VOLUMES] = {c.styles.x, c.styles.y, c.styles.z, c.styles.w};
  bool any_pet = false;
  for (int j = 0; j < c.volume_count && j < CU_MAX_CLOSEUP_VOLUMES; ++j)
    any_pet = any_pet || shown[size_t(slots[j])].modality == Modality::PT;
  return !any_pet || shown[size_t(slots[slot])].modality == Modality::PT;
}

std::string closeup_content_key(const CuCloseup& c, const std::vector<ShownVolume>& shown, int volumes_generation) {
  CuCloseup anywhere = c;
  anywhere.screen_x = anywhere.screen_y = 0.0f;
  // The iso value (derived from the window where the closeup gives none) is
  // read by the iso-surface alone.
  if (!(c.kind == CU_KIND_3D && c.style == CU_3D_ISO)) anywhere.iso_value = 0.0f;
  // A 2D closeup or a 3D MIP keeps values (shared/value_colour.h): of how
  // its volumes are shown it reads only which is a PET (not which style
  // entry says so, nor transfer functions or shading).
  const bool keeps_values = c.kind != CU_KIND_3D || c.style == CU_3D_MIP;
  if (keeps_values) anywhere.styles = cu_int4{0, 0, 0, 0};
  DirtyKey k;
  k.add(volumes_generation).add(anywhere);
  const int slots[CU_MAX_CLOSEUP_VOLUMES] = {c.styles.x, c.styles.y, c.styles.z, c.styles.w};
  for (int j = 0; j < c.volume_count && j < CU_MAX_CLOSEUP_VOLUMES; ++j) {
    const ShownVolume& s = shown[size_t(slots[j])];
    k.add(s.modality);
    if (keeps_values) continue;
    k.add(s.tf.lo).add(s.tf.hi);
    if (reads_window(c, shown, j)) k.add(s.window).add(s.lut).add(s.fused_lut);
    const ShadingParams sh = s.shading.value_or(shading_defaults(s.modality));
    k.add(sh.on);
#define CLOSEUP_SHADING_KEY(name, value) k.add(sh.name);
    CLOSEUP_SHADING_TERMS(CLOSEUP_SHADING_KEY)
#undef CLOSEUP_SHADING_KEY
    for (const auto& e : s.tf.entries) k.add(e);
  }
  return k.str();
}

namespace {

// Neither reads the style; a 3D closeup's volume domain is a sphere: its
// figures and label do not turn with it (a 2D closeup's slab does, and its
// height follows the rectangle's aspect).
void add_label_inputs(DirtyKey& k, const Closeup& c, const Scene& scene, int volumes_generation) {
  k.add(volumes_generation).add(c.kind).add(c.center_mm).add(c.size_mm).add(c.lesion);
  // The aspect to 1e-6: a rectangle the layout scales keeps its figures
  // though its ratio may move by an ulp.
  if (c.kind == CloseupKind::Slice2D)
    k.add(c.rotation).add(c.alignment).add(c.normal).add(c.thickness_mm).add(std::round(slice_aspect(c) * 1e6));
  for (const std::string& n : c.volumes) {
    const VolumeStyle* st = find_volume(scene, n);
    k.add(n).add(st ? st->modality : Modality::Other);
  }
  k.add(c.figures.has_value());
  if (c.figures)
    for (const std::string& fig : *c.figures) k.add(fig);
}

}  // namespace

std::string label_key(const Closeup& c, const Scene& scene, double magnification, int volumes_generation) {
  DirtyKey k;
  add_label_inputs(k, c, scene, volumes_generation);
  k.add(magnification).add(c.annotation);
  return k.str();
}

std::string figures_key(const Closeup& c, const Scene& scene, int volumes_generation) {
  DirtyKey k;
  add_label_inputs(k, c, scene, volumes_generation);
  return k.str();
}

std::string text_key(const std::vector<std::string>& labels, const std::vector<Closeup>& closeups,
                     const OverviewCamera& camera, int width, int height, int foreground_generation) {
  DirtyKey k;
  k.add(width).add(height).add(foreground_generation);  // labels keep off the foreground
  for (const std::string& l : labels) k.add(l);
  for (const Closeup& c : closeups) {
    const layout::Outline o = screen_domain(c);
    k.add(o.shape).add(o.center_px).add(o.radius_px).add(o.half_px).add(camera.project(c.center_mm));
  }
  // Orientation markers, triads and scale bars (orientation.h) go with the
  // text: they follow the views' axes and scales.
  k.add(camera.right).add(camera.up).add(camera.pixel_mm);
  for (const Closeup& c : closeups) {
    const CloseupAxes ax = closeup_axes(c);
    k.add(ax.right).add(ax.up).add(closeup_mm_per_px(c));
  }
  return k.str();
}

}  // namespace closeup
