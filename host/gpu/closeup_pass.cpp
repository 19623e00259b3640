#include "host/gpu/closeup_pass.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "host/scene/closeup_geometry.h"
#include "host/core/error.h"

namespace closeup {

namespace {
cu_float4 f4(glm::dvec3 v) { return cu_float4{float(v.x), float(v.y), float(v.z), 0.0f}; }
}  // namespace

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
  p.ghost_context = kGhostContext;
  return p;
}

std::vector<cl_int2> covered_tiles(const std::vector<CuCloseup>& cus, int width, int height) {
  const int tx = (width + kTile - 1) / kTile, ty = (height + kTile - 1) / kTile;
  std::vector<uint8_t> mark(size_t(tx) * ty, 0);
  for (const CuCloseup& c : cus) {
    const double hw = c.kind == CU_KIND_3D ? c.radius_px : 0.5 * c.width_px;
    const double hh = c.kind == CU_KIND_3D ? c.radius_px : 0.5 * c.height_px;
    const int x0 = std::max(0, int(std::floor((c.screen_x - hw - 1) / kTile)));
    const int x1 = std::min(tx - 1, int(std::floor((c.screen_x + hw + 1) / kTile)));
    const int y0 = std::max(0, int(std::floor((c.screen_y - hh - 1) / kTile)));
    const int y1 = std::min(ty - 1, int(std::floor((c.screen_y + hh + 1) / kTile)));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) mark[size_t(y) * tx + x] = 1;
  }
  std::vector<cl_int2> tiles;
  for (int y = 0; y < ty; ++y)
    for (int x = 0; x < tx; ++x)
      if (mark[size_t(y) * tx + x]) tiles.push_back(cl_int2{{x, y}});
  return tiles;
}

CloseupPass::CloseupPass(ClContext& cl, bool brick_skip, int packet)
    : cl_(cl), packet_(packet == 0 ? cl.packet() : packet) {
  const std::string opts = march_options(packet_, brick_skip);
  ids_kernel_ = cl.kernel("closeups.cl", opts, "closeup_ids");
  closeups_kernel_ = cl.kernel("closeups.cl", opts, "closeups");
  frame_ = cl.buffer(CL_MEM_READ_ONLY, sizeof(CuFrame));
}

void CloseupPass::run(const std::vector<CuCloseup>& cus, const DeviceVolumes& vols,
                      const std::vector<ShownVolume>& shown, int width, int height) {
  if (shown.size() < vols.cu().size()) throw Error("closeup pass: one ShownVolume per device volume at least");
  const size_t n = size_t(width) * height;
  if (width != width_ || height != height_) {
    ids_ = cl_.buffer(CL_MEM_READ_WRITE, n * sizeof(cl_int));
    rgba_ = cl_.buffer(CL_MEM_READ_WRITE, n * 4 * sizeof(float));
    width_ = width;
    height_ = height;
  }
  // Pixels outside every closeup stay 0: filled on the device rather than
  // copied from a fresh 16 MB host vector each frame (which dominated cheap
  // styles' pass time).
  const cl_float4 zero{};
  CLOSEUP_CL(clEnqueueFillBuffer(cl_.queue(), rgba_.get(), &zero, sizeof zero, 0, n * sizeof zero, 0, nullptr, nullptr));
  const std::vector<cl_int2> tiles = covered_tiles(cus, width, height);
  tiles_ = tiles.size();
  CuFrame f{};
  f.background = cu_float4{CU_CLOSEUP_BACKGROUND_R, CU_CLOSEUP_BACKGROUND_G, CU_CLOSEUP_BACKGROUND_B, 1.0f};
  f.width = width;
  f.height = height;
  f.closeup_count = int(cus.size());
  f.tile_count = int(tiles.size());
  cl_.write(frame_, sizeof f, &f);
  // Styles and the TF pool: one style per device volume, then the closeups'
  // own displays (CuCloseup::styles); first each style's table with opacity
  // per mm, then one copy per (style, step)
  // that the closeups use, with opacity corrected for that step.
  std::vector<CuStyle> st(shown.size());
  std::vector<glm::vec4> tf;
  std::vector<float> prefix;
  for (size_t i = 0; i < shown.size(); ++i) {
    const ShownVolume& s = shown[i];
    st[i] = CuStyle{float(s.window.x), float(s.window.y), int(s.lut), int(s.fused_lut), s.tf.lo, s.tf.hi,
                    int(tf.size()), int(s.modality)};
    if (s.tf.entries.size() != CU_TF_ENTRIES) throw Error("closeup pass: transfer function table missing");
    tf.insert(tf.end(), s.tf.entries.begin(), s.tf.entries.end());
    prefix.insert(prefix.end(), s.tf.prefix.begin(), s.tf.prefix.end());
  }
  std::vector<CuCloseup> with_tf = cus;
  std::map<std::pair<int, float>, int> corrected;
  for (CuCloseup& c : with_tf) {
    int* slots[4] = {&c.tf_step_offsets.x, &c.tf_step_offsets.y, &c.tf_step_offsets.z, &c.tf_step_offsets.w};
    const int vols_of[4] = {c.styles.x, c.styles.y, c.styles.z, c.styles.w};  // the style each slot uses
    for (int j = 0; j < 4; ++j) {
      *slots[j] = -1;
      if (j >= c.volume_count) continue;
      const auto key = std::make_pair(vols_of[j], c.step_mm);
      auto it = corrected.find(key);
      if (it == corrected.end()) {
        it = corrected.emplace(key, int(tf.size())).first;
        for (const glm::vec4& e : step_corrected(shown[size_t(vols_of[j])].tf, c.step_mm)) tf.push_back(e);
      }
      *slots[j] = it->second;
    }
  }
  params_ = cl_.buffer(CL_MEM_READ_ONLY, std::max<size_t>(1, with_tf.size()) * sizeof(CuCloseup),
                       with_tf.empty() ? nullptr : with_tf.data());

  styles_ = cl_.buffer(CL_MEM_READ_ONLY, st.size() * sizeof(CuStyle), st.data());
  tf_ = cl_.buffer(CL_MEM_READ_ONLY, tf.size() * sizeof(glm::vec4), tf.data());
  tf_prefix_ = cl_.buffer(CL_MEM_READ_ONLY, prefix.size() * sizeof(float), prefix.data());

  set_args(ids_kernel_.get(), frame_, params_, ids_);
  run_2d(cl_, ids_kernel_.get(), size_t(width), size_t(height), kTile, kTile);
  if (tiles.empty()) return;
  tiles_buf_ = cl_.buffer(CL_MEM_READ_ONLY, tiles.size() * sizeof(cl_int2), tiles.data());
  set_args(closeups_kernel_.get(), frame_, params_, ids_, tiles_buf_, vols.params(), styles_, vols.voxels(),
           vols.bricks(), tf_, tf_prefix_, rgba_);
  // A tile is one work-group: CU_TILE x CU_TILE pixels, in packets of PW x PH rays.
  const size_t ix = kTile / CU_PACKET_WIDTH(packet_), iy = kTile / CU_PACKET_HEIGHT(packet_);
  run_2d(cl_, closeups_kernel_.get(), tiles.size() * ix, iy, ix, iy);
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
