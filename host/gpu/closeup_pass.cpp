#include "host/gpu/closeup_pass.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "host/scene/closeup_geometry.h"
#include "host/core/error.h"
#include "kernels/shared/classify.h"
#include "kernels/shared/stats.h"
#include "kernels/shared/value_colour.h"

namespace closeup {

namespace {
cu_float4 f4(glm::dvec3 v) { return cu_float4{float(v.x), float(v.y), float(v.z), 0.0f}; }
}  // namespace

double closeup_step(const Closeup& c, double step) {
  const bool composites = c.kind == CloseupKind::Volume3D && c.style3d != Style3D::Mip && c.style3d != Style3D::Iso;
  return composites ? kAdaptiveLatticeOfStep * step : step;
}

CuCloseup make_cu_closeup(const Closeup& c, const std::vector<int>& dev, const DeviceVolumes& vols,
                          const std::vector<ShownVolume>& shown, double step) {
  if (dev.empty() || dev.size() > CU_MAX_CLOSEUP_VOLUMES)
    throw Error("a closeup shows 1 to " + std::to_string(CU_MAX_CLOSEUP_VOLUMES) + " volumes");
  if (!c.center_px) throw Error("closeup has no screen domain");
  CuCloseup p{};
  const CloseupAxes ax = closeup_axes(c);
  p.center = f4(c.center_mm - vols.origin_mm());  // kernel coordinates (DeviceVolumes::origin_mm)
  p.size_mm = float(c.size_mm);
  p.right = f4(ax.right);
  p.up = f4(ax.up);
  p.forward = f4(ax.forward);
  const bool is3d = c.kind == CloseupKind::Volume3D;
  p.screen_x = float(c.center_px->x);
  p.screen_y = float(c.center_px->y);
  if (is3d) {
    p.radius_px = float(c.radius_px.value_or(0));
  } else {
    p.width_px = float(c.size_px.value_or(glm::dvec2(0)).x);
    p.height_px = float(c.size_px.value_or(glm::dvec2(0)).y);
  }
  int idx[4] = {-1, -1, -1, -1};
  double min_spacing = 1e300;
  for (size_t j = 0; j < dev.size(); ++j) {
    idx[j] = dev[j];
    min_spacing = std::min(min_spacing, double(vols.cu()[size_t(dev[j])].min_spacing_mm));
  }
  p.volumes = cu_int4{idx[0], idx[1], idx[2], idx[3]};
  p.styles = p.volumes;  // each volume as it is shown everywhere (a closeup's display may point elsewhere)
  // The host's enums take the kernels' values (kernels/shared/enums.h).
  p.kind = is3d ? CU_KIND_3D : CU_KIND_2D;
  p.style = is3d ? int(c.style3d) : int(c.style2d);
  p.volume_count = int(dev.size());
  p.mm_per_px = float(closeup_mm_per_px(c));
  p.step_mm = float(step * min_spacing);
  p.thickness_mm = float(c.thickness_mm);
  const ShownVolume& primary = shown[size_t(dev[0])];
  p.iso_value = float(c.iso_value.value_or(0.5 * (primary.window.x + primary.window.y)));
  p.opacity_cutoff = kOpacityCutoff;
  p.ghost_kappa = float(c.ghosting.kappa.value_or(kGhostKappa));
  p.ghost_falloff_mm = float(c.ghosting.falloff_mm.value_or(kGhostFalloffOfDiameter * c.size_mm));
  p.refine_bound = CU_DEFAULT_REFINE_BOUND;  // the adaptive step (kernels/shared/classify.h)
  return p;
}

CuStyle cu_style(const ShownVolume& s, int tf_offset) {
  const ShadingParams sh = s.shading.value_or(shading_defaults(s.modality));
  return CuStyle{.window_lo = float(s.window.x),
                 .window_hi = float(s.window.y),
                 .lut = int(s.lut),
                 .fused_lut = int(s.fused_lut),
                 .tf_lo = s.tf.lo,
                 .tf_hi = s.tf.hi,
                 .tf_offset = tf_offset,
                 .modality = int(s.modality),
                 .shade = sh.on ? 1 : 0,
  // CuStyle's shading fields are in CLOSEUP_SHADING_TERMS' order.
#define CLOSEUP_SHADING_STYLE(name, value) .name = float(sh.name),
                 CLOSEUP_SHADING_TERMS(CLOSEUP_SHADING_STYLE)
#undef CLOSEUP_SHADING_STYLE
                 .pad0 = 0,
                 .pad1 = 0};
}

CuValueColour value_colour(const CuCloseup& c, const std::vector<ShownVolume>& shown) {
  const int slots[CU_MAX_CLOSEUP_VOLUMES] = {c.styles.x, c.styles.y, c.styles.z, c.styles.w};
  CuStyle sts[CU_MAX_CLOSEUP_VOLUMES]{};
  const int n = std::min(c.volume_count, CU_MAX_CLOSEUP_VOLUMES);
  for (int j = 0; j < n; ++j) sts[j] = cu_style(shown.at(size_t(slots[j])), 0);
  return value_colour_of(c.kind, c.style, n, sts);
}

void mark_tiles(const CuCloseup& c, int width, int height, std::vector<uint8_t>& mark) {
  const int tx = (width + kTile - 1) / kTile, ty = (height + kTile - 1) / kTile;
  mark.resize(size_t(tx) * ty, 0);
  const double hw = c.kind == CU_KIND_3D ? c.radius_px : 0.5 * c.width_px;
  const double hh = c.kind == CU_KIND_3D ? c.radius_px : 0.5 * c.height_px;
  const int x0 = std::max(0, int(std::floor((c.screen_x - hw - 1) / kTile)));
  const int x1 = std::min(tx - 1, int(std::floor((c.screen_x + hw + 1) / kTile)));
  const int y0 = std::max(0, int(std::floor((c.screen_y - hh - 1) / kTile)));
  const int y1 = std::min(ty - 1, int(std::floor((c.screen_y + hh + 1) / kTile)));
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) mark[size_t(y) * tx + x] = 1;
}

std::vector<cl_int2> marked_tiles(const std::vector<uint8_t>& mark, int width, int height) {
  const int tx = (width + kTile - 1) / kTile, ty = (height + kTile - 1) / kTile;
  std::vector<cl_int2> tiles;
  for (int y = 0; y < ty; ++y)
    for (int x = 0; x < tx; ++x)
      if (size_t(y) * tx + x < mark.size() && mark[size_t(y) * tx + x]) tiles.push_back(cl_int2{{x, y}});
  return tiles;
}

std::vector<cl_int2> covered_tiles(const std::vector<CuCloseup>& cus, int width, int height) {
  std::vector<uint8_t> mark;
  mark.resize(size_t((width + kTile - 1) / kTile) * ((height + kTile - 1) / kTile), 0);
  for (const CuCloseup& c : cus) mark_tiles(c, width, height, mark);
  return marked_tiles(mark, width, height);
}

int closeup_march(bool is3d, int style, int volume_count) {
  if (!is3d) return CU_MARCH_2D;
  if (volume_count > 1 && (style == CU_3D_FUSION || style == CU_3D_PET_CT || style == CU_3D_GHOSTING))
    return CU_MARCH_MULTI;
  return style == CU_3D_MIP ? CU_MARCH_MIP : style == CU_3D_ISO ? CU_MARCH_ISO : CU_MARCH_DVR;
}

int closeup_marches(const std::vector<Closeup>& closeups) {
  int m = 0;
  for (const Closeup& c : closeups) {
    const bool is3d = c.kind == CloseupKind::Volume3D;
    m |= closeup_march(is3d, is3d ? int(c.style3d) : int(c.style2d), int(c.volumes.size()));
  }
  return m;
}

CloseupPass::CloseupPass(ClContext& cl, bool brick_skip, int packet, bool count_samples, int marches)
    : cl_(cl), packet_(packet == 0 ? cl.packet() : packet) {
  if (count_samples) counters_ = std::make_unique<SampleCounters>(cl);
  options_ = march_options(packet_, brick_skip) + (counters_ ? counters_->build_option() : "");
  use_marches(marches);
  frame_ = cl.buffer(CL_MEM_READ_ONLY, sizeof(CuFrame));
  position_ = cl.buffer(CL_MEM_WRITE_ONLY, sizeof(cl_float4));
}

void CloseupPass::use_marches(int marches) {
  if (marches_ != 0 && (marches & ~marches_) == 0) return;
  // A program of some marches only when it is the first; after it, all of them.
  const int build = marches_ == 0 && marches != 0 ? marches : CU_MARCH_ALL;
  const std::string opts = options_ + (build == CU_MARCH_ALL ? "" : " -DCU_MARCHES=" + std::to_string(build));
  ids_kernel_ = cl_.kernel("closeups.cl", opts, "closeup_ids");
  closeups_kernel_ = cl_.kernel("closeups.cl", opts, "closeups");
  marches_ = build;
}

void CloseupPass::resize(int width, int height) {
  const size_t n = size_t(width) * height;
  ids_ = cl_.buffer(CL_MEM_READ_WRITE, n * sizeof(cl_int));
  rgba_ = cl_.buffer(CL_MEM_READ_WRITE, n * 4 * sizeof(float));
  // Every tile of the image: the ID pass of a full run.
  std::vector<uint8_t> all(size_t((width + kTile - 1) / kTile) * ((height + kTile - 1) / kTile), 1);
  const std::vector<cl_int2> tiles = marked_tiles(all, width, height);
  all_tiles_ = cl_.buffer(CL_MEM_READ_ONLY, tiles.size() * sizeof(cl_int2), tiles.data());
  width_ = width;
  height_ = height;
}

void CloseupPass::upload(const std::vector<CuCloseup>& cus, const std::vector<ShownVolume>& shown,
                         const DeviceVolumes& vols, size_t tile_count) {
  if (shown.size() < vols.cu().size()) throw Error("closeup pass: one ShownVolume per device volume at least");
  int marches = 0;
  for (const CuCloseup& c : cus) marches |= closeup_march(c.kind == CU_KIND_3D, c.style, c.volume_count);
  use_marches(marches);
  CuFrame& f = frame_host_;
  f = CuFrame{};
  f.background = cu_float4{CU_CLOSEUP_BACKGROUND_R, CU_CLOSEUP_BACKGROUND_G, CU_CLOSEUP_BACKGROUND_B, 1.0f};
  f.width = width_;
  f.height = height_;
  f.closeup_count = int(cus.size());
  f.tile_count = int(tile_count);
  cl_.write(frame_, sizeof f, &f);
  // Styles and the TF pool: one style per device volume, then the closeups'
  // own displays (CuCloseup::styles); first each style's table with opacity
  // per mm, then one copy per (style, step)
  // that the closeups use, with opacity corrected for that step. The prefix
  // pool holds CU_TF_ENTRIES + 1 values per table in the same order: a
  // style table's non-transparent entry counts, a step table's variation
  // (variation_prefix, the adaptive step's test).
  std::vector<CuStyle> st(shown.size());
  std::vector<glm::vec4> tf;
  std::vector<float> prefix;
  for (size_t i = 0; i < shown.size(); ++i) {
    const ShownVolume& s = shown[i];
    st[i] = cu_style(s, int(tf.size()));
    if (s.tf.entries.size() != CU_TF_ENTRIES) throw Error("closeup pass: transfer function table missing");
    tf.insert(tf.end(), s.tf.entries.begin(), s.tf.entries.end());
    prefix.insert(prefix.end(), s.tf.prefix.begin(), s.tf.prefix.end());
  }
  std::vector<CuCloseup> with_tf = cus;
  std::map<std::pair<int, float>, int> corrected;
  for (CuCloseup& c : with_tf) {
    int* slots[CU_MAX_CLOSEUP_VOLUMES] = {&c.tf_step_offsets.x, &c.tf_step_offsets.y, &c.tf_step_offsets.z,
                                          &c.tf_step_offsets.w};
    const int style_of[CU_MAX_CLOSEUP_VOLUMES] = {c.styles.x, c.styles.y, c.styles.z, c.styles.w};
    for (int j = 0; j < CU_MAX_CLOSEUP_VOLUMES; ++j) {
      *slots[j] = -1;
      if (j >= c.volume_count) continue;
      const auto key = std::make_pair(style_of[j], c.step_mm);
      auto it = corrected.find(key);
      if (it == corrected.end()) {
        it = corrected.emplace(key, int(tf.size())).first;
        const std::vector<glm::vec4> step_tf = step_corrected(shown[size_t(style_of[j])].tf, c.step_mm);
        tf.insert(tf.end(), step_tf.begin(), step_tf.end());
        const std::vector<float> variation = variation_prefix(step_tf);
        prefix.insert(prefix.end(), variation.begin(), variation.end());
      }
      *slots[j] = it->second;
    }
  }
  params_.write(cl_, with_tf.data(), with_tf.size() * sizeof(CuCloseup));
  styles_.write(cl_, st.data(), st.size() * sizeof(CuStyle));
  tf_.write(cl_, tf.data(), tf.size() * sizeof(glm::vec4));
  tf_prefix_.write(cl_, prefix.data(), prefix.size() * sizeof(float));
}

void CloseupPass::cast(const DeviceVolumes& vols, size_t id_tiles, const ClMem& id_tile_list,
                       const std::vector<cl_int2>& colour_tiles) {
  // A tile is one work-group: CU_TILE x CU_TILE pixels, one per work-item
  // for the IDs, in packets of PW x PH rays for the colours.
  set_args(ids_kernel_.get(), frame_, params_.mem(), id_tile_list, ids_);
  if (id_tiles > 0) run_2d(cl_, ids_kernel_.get(), id_tiles * kTile, kTile, kTile, kTile);
  std::vector<cl_int4> tiles;
  tiles.reserve(colour_tiles.size());
  for (const cl_int2& t : colour_tiles) tiles.push_back(cl_int4{{-1, t.s[0], t.s[1], 0}});
  colours(vols, tiles, rgba_);
}

void CloseupPass::colours(const DeviceVolumes& vols, const std::vector<cl_int4>& tiles, const ClMem& atlas) {
  tiles_ = tiles.size();
  counts_ = SampleCounts{};
  if (tiles.empty()) return;
  colour_tiles_buf_.write(cl_, tiles.data(), tiles.size() * sizeof(cl_int4));
  if (!targets_buf_.mem()) targets_buf_.write(cl_, nullptr, 0);
  set_args(closeups_kernel_.get(), frame_, params_.mem(), ids_, colour_tiles_buf_.mem(), targets_buf_.mem(),
           vols.params(), styles_.mem(), vols.voxels(), vols.bricks(), tf_.mem(), tf_prefix_.mem(), rgba_, atlas);
  if (counters_) {
    set_arg(closeups_kernel_.get(), CU_CLOSEUPS_COUNTS_ARG, counters_->mem());
    counters_->zero(cl_);
  }
  const size_t ix = kTile / CU_PACKET_WIDTH(packet_), iy = kTile / CU_PACKET_HEIGHT(packet_);
  run_2d(cl_, closeups_kernel_.get(), tiles.size() * ix, iy, ix, iy);
  if (counters_) counts_ = counters_->read(cl_);
}

void CloseupPass::run(const std::vector<CuCloseup>& cus, const DeviceVolumes& vols,
                      const std::vector<ShownVolume>& shown, int width, int height, bool colours) {
  if (width != width_ || height != height_) resize(width, height);
  const std::vector<cl_int2> tiles = covered_tiles(cus, width, height);
  upload(cus, shown, vols, tiles.size());
  // Colours outside the closeups' tiles are 0; cleared on the device.
  const cl_float zero = 0.0f;
  CLOSEUP_CL(clEnqueueFillBuffer(cl_.queue(), rgba_.get(), &zero, sizeof zero, 0,
                                 size_t(width) * height * 4 * sizeof(float), 0, nullptr, nullptr));
  const size_t all = size_t((width + kTile - 1) / kTile) * ((height + kTile - 1) / kTile);
  cast(vols, all, all_tiles_, colours ? tiles : std::vector<cl_int2>{});
}

void CloseupPass::run_tiles(const std::vector<CuCloseup>& cus, const DeviceVolumes& vols,
                            const std::vector<ShownVolume>& shown, int width, int height,
                            const std::vector<cl_int2>& tiles) {
  if (width != width_ || height != height_) return run(cus, vols, shown, width, height);
  upload(cus, shown, vols, tiles.size());
  tiles_buf_.write(cl_, tiles.data(), tiles.size() * sizeof(cl_int2));
  // The kernel writes every pixel of its tiles, 0 off the closeups, so the
  // tiles a closeup left are cleared too.
  cast(vols, tiles.size(), tiles_buf_.mem(), tiles);
}

void CloseupPass::run_ids(const std::vector<CuCloseup>& cus, const DeviceVolumes& vols,
                          const std::vector<ShownVolume>& shown, const std::vector<cl_int2>& tiles) {
  if (width_ == 0) throw Error("closeup pass: run_ids before the first run");
  upload(cus, shown, vols, 0);
  id_tiles_buf_.write(cl_, tiles.data(), tiles.size() * sizeof(cl_int2));
  tiles_ = 0;
  counts_ = SampleCounts{};
  if (tiles.empty()) return;
  set_args(ids_kernel_.get(), frame_, params_.mem(), id_tiles_buf_.mem(), ids_);
  run_2d(cl_, ids_kernel_.get(), tiles.size() * kTile, kTile, kTile, kTile);
}

void CloseupPass::run_colours(const DeviceVolumes& vols, const std::vector<cl_int2>& colour_tiles, int preview_shift) {
  if (preview_shift != frame_host_.preview_shift) {
    frame_host_.preview_shift = preview_shift;
    cl_.write(frame_, sizeof frame_host_, &frame_host_);
  }
  cast(vols, 0, all_tiles_, colour_tiles);
}

void CloseupPass::run_images(const DeviceVolumes& vols, const std::vector<cl_int4>& tiles,
                             const std::vector<cl_int4>& targets, const ClMem& atlas) {
  if (frame_host_.preview_shift != 0) {
    frame_host_.preview_shift = 0;
    cl_.write(frame_, sizeof frame_host_, &frame_host_);
  }
  targets_buf_.write(cl_, targets.data(), targets.size() * sizeof(cl_int4));
  colours(vols, tiles, atlas);
}

glm::vec4 CloseupPass::position_at(const DeviceVolumes& vols, int px, int py) {
  if (width_ == 0) return glm::vec4(std::numeric_limits<float>::quiet_NaN());
  if (!position_kernel_) position_kernel_ = cl_.kernel("closeups.cl", options_, "closeup_position");
  set_args(position_kernel_.get(), frame_, params_.mem(), ids_, vols.params(), styles_.mem(), vols.voxels(),
           vols.bricks(), tf_.mem(), cl_int(px), cl_int(py), position_);
  const size_t one = 1;
  cl_.enqueue(position_kernel_.get(), 1, nullptr, &one, &one);
  glm::vec4 p;
  cl_.read(position_, sizeof p, &p);
  // Kernel coordinates are relative to the volumes' origin.
  return glm::vec4(glm::dvec3(p) + vols.origin_mm(), p.w);
}

std::vector<int> CloseupPass::read_ids() {
  std::vector<int> v(size_t(width_) * height_);
  cl_.read(ids_, v.size() * sizeof(int), v.data());
  return v;
}

std::vector<glm::vec4> CloseupPass::read_rgba() {
  std::vector<glm::vec4> v(size_t(width_) * height_);
  cl_.read(rgba_, v.size() * sizeof(glm::vec4), v.data());
  return v;
}

}  // namespace closeup
