#include "host/frame/frame.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>

#include <unistd.h>

#include "host/core/error.h"
#include "host/frame/decorations.h"
#include "host/frame/dirty_key.h"
#include "host/frame/labels.h"
#include "host/frame/orientation.h"
#include "host/frame/text_overlay.h"
#include "host/scene/closeup_geometry.h"
#include "host/scene/display.h"
#include "kernels/shared/packet.h"

namespace closeup {

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// The warm-up's tiny scene: a 32 x 32 image of a 2 x 2 x 2 volume with a
// 3D and a 2D closeup, so every pass runs once with the local sizes real
// frames use.
struct WarmScene {
  Scene scene;
  SceneVolumes vols;
};
WarmScene warm_scene() {
  static const uint8_t raw[8] = {0, 1, 2, 3, 4, 5, 6, 7};
  WarmScene w;
  Scene& s = w.scene;
  s.image = {32, 32};
  VolumeStyle v;
  v.name = "warm-up";
  v.modality = Modality::Other;
  s.volumes = {v};
  s.overview.reference = v.name;
  Closeup c3;
  c3.kind = CloseupKind::Volume3D;
  c3.volumes = {v.name};
  c3.center_px = glm::dvec2(8, 8);
  c3.radius_px = 6;
  c3.size_mm = 2;
  Closeup c2 = c3;
  c2.kind = CloseupKind::Slice2D;
  c2.center_px = glm::dvec2(24, 24);
  c2.size_px = glm::dvec2(10, 10);
  s.closeups = {c3, c2};
  w.vols.by_index.push_back(std::make_unique<Volume>(
      make_volume<uint8_t>(v.name, Modality::Other, {2, 2, 2}, glm::dmat4(1.0), raw)));
  return w;
}

}  // namespace

FrameRenderer::FrameRenderer(ClContext& cl, bool count_samples, int packet)
    : cl_(cl), count_samples_(count_samples), overview_(cl, packet, true, count_samples),
      closeups_(cl, true, packet, count_samples),
      composite_(cl.kernel("composite.cl", "", "composite")), atlas_(cl) {
  comp_ = cl.buffer(CL_MEM_READ_ONLY, sizeof(CuComposite));
  warm_up();
}

std::unique_ptr<FrameRenderer> make_frame_renderer(ClContext& cl, bool count_samples, bool progress) {
  const auto t0 = Clock::now();
  std::mutex m;
  std::condition_variable done_cv;
  bool done = false;
  std::thread notice;
  if (progress && isatty(fileno(stdout))) {
    notice = std::thread([&] {
      std::unique_lock<std::mutex> lock(m);
      if (!done_cv.wait_for(lock, std::chrono::milliseconds(500), [&] { return done; })) {
        std::printf("building the OpenCL kernels for %s (once: they are cached)...\n", cl.info().name.c_str());
        std::fflush(stdout);
      }
    });
  }
  std::unique_ptr<FrameRenderer> r;
  try {
    r = std::make_unique<FrameRenderer>(cl, count_samples);
  } catch (...) {
    {
      std::lock_guard<std::mutex> lock(m);
      done = true;
    }
    done_cv.notify_all();
    if (notice.joinable()) notice.join();
    throw;
  }
  {
    std::lock_guard<std::mutex> lock(m);
    done = true;
  }
  done_cv.notify_all();
  if (notice.joinable()) notice.join();
  r->kernels_ms_ = ms_since(t0);
  return r;
}

void FrameRenderer::warm_up() {
  WarmScene w = warm_scene();
  Scene& s = w.scene;
  const SceneVolumes& vols = w.vols;
  FrameOptions fo;
  fo.run_layout = false;
  render(s, vols, fo);
  // Picking inside a closeup (one work-item, a local size of its own) is
  // compiled at its first use or by prepare_picking(): a first frame does
  // not wait for it.
  fo.preview = true;
  s.overview.azimuth_deg = 10;
  render(s, vols, fo);
  // Forget the tiny frame: the first real one re-uploads and re-runs.
  device_.reset();
  device_set_.clear();
  invalidate();
}

Frame FrameRenderer::render(const Scene& scene, const SceneVolumes& vols, const FrameOptions& opt) {
  Frame f;
  render_into(f, scene, vols, opt);
  return f;
}

void FrameRenderer::render_into(Frame& f, const Scene& scene, const SceneVolumes& vols, const FrameOptions& opt) {
  f.timings = FrameTimings{};
  f.stats = FrameStats{};
  f.quality = layout::Quality{};
  const Volume* ref = vols.get(scene, scene.overview.reference);
  if (!ref) throw Error("overview reference '" + scene.overview.reference + "' is not loaded");
  f.camera = make_overview_camera(scene.overview, *ref, scene.image.width, scene.image.height);
  // Each pass's device work (FrameStats), from the context's counters.
  PassCost mark = device_now();
  upload_volumes(scene, vols);
  f.stats.volumes = cost_since(mark);
  mark = device_now();
  overview_pass(scene, vols, opt, f);
  f.stats.overview = cost_since(mark);
  const auto t_layout = Clock::now();
  layout_pass(scene, vols, opt, f);
  f.timings.layout_ms = ms_since(t_layout);
  mark = device_now();
  closeups_pass(scene, vols, opt, f);
  f.stats.closeups = cost_since(mark);
  const auto t_comp = Clock::now();
  mark = device_now();
  decorations_pass(*ref, opt, f);
  // A preview that keeps the closeups where they are keeps their labels:
  // only the orientation marks would turn, and the release refines them.
  if (!(opt.preview && !opt.preview_layout && !keys_.text.empty())) text_pass(scene, vols, f);
  composite_pass(f);
  f.stats.composite = cost_since(mark);
  f.timings.composite_ms = ms_since(t_comp);
  f.stats.overview_cast = f.timings.overview_cast;
  f.stats.closeups_cast = f.timings.closeups_cast;
  f.stats.closeup_tiles = f.timings.closeup_tiles;
  f.stats.samples_counted = count_samples_;
  if (count_samples_ && f.timings.overview_cast) {
    f.stats.overview_samples = overview_.counts();
  }
  if (count_samples_ && f.timings.closeups_cast) f.stats.closeup_samples = closeups_.counts();
}

PassCost FrameRenderer::device_now() const {
  PassCost c;
  c.dispatches = cl_.dispatches();
  c.uploaded_bytes = cl_.uploaded_bytes();
  c.read_back_bytes = cl_.read_back_bytes();
  return c;
}

PassCost FrameRenderer::cost_since(const PassCost& before) const {
  const PassCost now = device_now();
  PassCost c;
  c.dispatches = now.dispatches - before.dispatches;
  c.uploaded_bytes = now.uploaded_bytes - before.uploaded_bytes;
  c.read_back_bytes = now.read_back_bytes - before.read_back_bytes;
  return c;
}

void FrameRenderer::upload_volumes(const Scene& scene, const SceneVolumes& vols) {
  std::vector<const Volume*> set;
  std::vector<size_t> scene_of;
  for (size_t i : used_volumes(scene)) {
    set.push_back(vols.by_index[i].get());
    scene_of.push_back(i);
  }
  if (set != device_set_ || !device_) {
    const auto t0 = Clock::now();
    device_.reset();
    device_ = std::make_unique<DeviceVolumes>(cl_, set);
    device_set_ = set;
    ++volumes_generation_;
    data_windows_.clear();
    // New device buffers: what was cast from the old ones is stale.
    keys_.overview.clear();
    keys_.closeups.clear();
    volumes_upload_ms_ = ms_since(t0);
  }
  scene_of_device_ = scene_of;
  if (data_windows_.size() != set.size()) {
    data_windows_.clear();
    for (const Volume* v : set) data_windows_.push_back(data_window(*v));
  }
  shown_.clear();
  for (size_t j = 0; j < set.size(); ++j) {
    VolumeStyle style = scene.volumes[scene_of[j]];
    if (!style.window) style.window = data_windows_[j];  // what shown_volume would compute
    shown_.push_back(shown_volume(style, *set[j]));
  }
}

int FrameRenderer::device_index(const Scene& scene, const std::string& name) const {
  const int si = scene_index(scene, name);
  for (size_t j = 0; j < scene_of_device_.size(); ++j)
    if (int(scene_of_device_[j]) == si) return int(j);
  throw Error("volume '" + name + "' is not loaded");
}

// Inputs: the camera, the image size, the reference volume, its step,
// window and LUT, whether raw outputs are wanted and whether this is a
// preview. Output: the overview's device buffers (colours for the
// composite), its values and foreground (full-size casts only).
void FrameRenderer::overview_pass(const Scene& scene, const SceneVolumes& vols, const FrameOptions& opt, Frame& f) {
  const int W = scene.image.width, H = scene.image.height;
  const int ref_dev = device_index(scene, scene.overview.reference);
  OverviewRequest req;
  req.volume = ref_dev;
  req.step = scene.overview.step;
  req.mip = scene.overview.mip;
  req.window = overview_window(scene, vols, shown_[size_t(ref_dev)], f.camera.forward);
  req.lut = scene.overview.lut ? *scene.overview.lut : shown_[size_t(ref_dev)].lut;
  // The colour path (bricks below the window's floor skipped) unless the
  // raw outputs are read: colours and the foreground (values above the
  // floor) come out the same, and picking asks for its pixel (overview_at).
  req.raw = opt.read_overview;
  light_background_ = req.lut == Lut::InvertedGray;
  const int shift = opt.preview ? kPreviewShift : 0;
  f.timings.overview_shift = cast_shift_;  // unless it is cast now
  OverviewCamera cam = f.camera;
  if (shift > 0) {
    // Pixels 2^shift times as large, the same image plane: the reduced
    // image's pixel (x, y) covers the full image's (x << shift, y << shift)
    // block, its centre at that block's centre.
    const int w = (W + (1 << shift) - 1) >> shift, h = (H + (1 << shift) - 1) >> shift;
    const double extra_x = 0.5 * ((w << shift) - W) * cam.pixel_mm, extra_y = 0.5 * ((h << shift) - H) * cam.pixel_mm;
    cam.center += cam.right * extra_x - cam.up * extra_y;
    cam.width = w;
    cam.height = h;
    cam.pixel_mm *= double(1 << shift);
  }
  DirtyKey k;
  k.add(cam.center).add(cam.forward).add(cam.up).add(cam.pixel_mm).add(cam.width).add(cam.height).add(cam.perspective);
  k.add(req.volume).add(req.step).add(int(req.mip));
  // The window and the LUT are applied by the composite to the kept max
  // values: a change of colour alone casts nothing, unless the window's low
  // end falls below the cast's floor (values below it were not cast). A
  // raw cast serves a colour-only frame too.
  const double floor = overview_raw_ ? -std::numeric_limits<double>::infinity() : cast_request_.window.x;
  if (k.str() == keys_.overview && (overview_raw_ || !req.raw) && req.window.x >= floor) {
    if (req.window != overview_window_ || req.lut != overview_lut_) {
      overview_window_ = req.window;
      overview_lut_ = req.lut;
      f.timings.overview_recoloured = true;
      dirty_all(W, H);
      if (cast_shift_ == 0 && overview_image_.value.size() == size_t(W) * H) update_foreground(req.window);
    }
    return;
  }
  const auto t0 = Clock::now();
  overview_.run(cam, *device_, req);
  cast_camera_ = cam;
  cast_request_ = req;
  cast_shift_ = shift;
  overview_raw_ = req.raw;
  if (req.raw) {
    overview_image_ = overview_.read();
  } else if (shift == 0) {
    overview_image_ = OverviewImage{};
    overview_image_.width = W;
    overview_image_.height = H;
    overview_image_.value = overview_.read_values();
  }
  f.timings.overview_ms = ms_since(t0);
  f.timings.overview_cast = true;
  f.timings.overview_shift = shift;
  keys_.overview = k.str();
  overview_window_ = req.window;
  overview_lut_ = req.lut;
  ++runs_.overview;
  dirty_all(W, H);
  // A preview keeps the foreground (and so the layout) of the last full cast.
  if (shift > 0) return;
  update_foreground(req.window);
}

void FrameRenderer::update_foreground(glm::dvec2 window) {
  // Foreground: rays that met the volume and show more than the window's
  // floor: the body, not the volume's box.
  std::vector<uint8_t> fg(overview_image_.value.size(), 0);
  const double lo = window.x + 0.02 * (window.y - window.x);
  for (size_t i = 0; i < fg.size(); ++i) fg[i] = overview_image_.value[i] > lo ? 255 : 0;
  // The layout's cost map: what the overview shows brightest in its window.
  std::vector<uint8_t> sal = overview_saliency(overview_image_.value, window);
  if (fg != foreground_ || sal != saliency_) {
    foreground_ = std::move(fg);
    saliency_ = std::move(sal);
    ++foreground_generation_;
  }
}

const OverviewImage& FrameRenderer::overview() {
  if (!overview_raw_ && device_ && cast_camera_.width > 0) {
    OverviewRequest exact = cast_request_;
    exact.raw = true;
    overview_.run(cast_camera_, *device_, exact);
    overview_image_ = overview_.read();
    overview_raw_ = true;
  }
  return overview_image_;
}

glm::vec4 FrameRenderer::overview_at(int x, int y, float* value) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  if (value) *value = nan;
  if (!device_ || x < 0 || y < 0) return glm::vec4(nan);
  const int px = x >> cast_shift_, py = y >> cast_shift_;
  if (px >= cast_camera_.width || py >= cast_camera_.height) return glm::vec4(nan);
  if (overview_raw_) {
    const size_t i = size_t(py) * cast_camera_.width + px;
    if (value) *value = overview_image_.value[i];
    return overview_image_.position[i];
  }
  return overview_.pick(cast_camera_, *device_, cast_request_, px, py, value);
}

std::vector<glm::vec4> FrameRenderer::closeup_rgba() {
  std::vector<glm::vec4> img = closeups_.read_rgba();  // previews, and images that did not fit
  if (img.size() != ids_.size()) return img;
  std::vector<glm::vec4> atlas(atlas_.capacity());
  if (!atlas.empty()) cl_.read(atlas_.buffer(), atlas.size() * sizeof(glm::vec4), atlas.data());
  const int W = closeups_.width();
  for (size_t p = 0; p < img.size(); ++p) {
    const int id = ids_[p];
    if (id < 0) {
      img[p] = glm::vec4(0.0f);
      continue;
    }
    const cl_int4 pl = placement_host_[size_t(id)];
    if (pl.s[0] < 0) continue;
    const int w = pl.s[3] & 0xFFFF, ax = int(p % size_t(W)) - pl.s[1], ay = int(p / size_t(W)) - pl.s[2];
    img[p] = atlas[size_t(pl.s[0]) + size_t(ay) * size_t(w) + size_t(ax)];
  }
  return img;
}

void FrameRenderer::prepare_picking() {
  if (device_ && !ids_.empty()) closeups_.position_at(*device_, -1, -1);  // off the image: the kernel returns at once
}

glm::vec4 FrameRenderer::closeup_at(int x, int y) {
  if (!device_ || ids_.empty()) return glm::vec4(std::numeric_limits<float>::quiet_NaN());
  return closeups_.position_at(*device_, x, y);
}

// Inputs: the closeups' anchors, importances, pins and screen domains, the
// layout constants, the foreground, the labels' text. Output: the laid-out
// closeups, shrunk where their labels need room.
void FrameRenderer::layout_pass(const Scene& scene, const SceneVolumes& vols, const FrameOptions& opt, Frame& f) {
  const LayoutPassInput in{&scene, &f.camera, &foreground_, opt.run_layout, &saliency_};
  const std::string key = layout_key(in, foreground_generation_);
  // A preview keeps the screen domains of the last layout (its key stays
  // old, so the next full frame lays out again).
  const bool keep = opt.preview && !opt.preview_layout && laid_out_.screen_domains.size() == scene.closeups.size();
  if (key != keys_.layout && !keep) {
    laid_out_ = lay_out(in);
    keys_.layout = key;
    ++runs_.layout;
  }
  f.closeups = with_screen_domains(scene.closeups, laid_out_);
  // Room for the labels beside their closeups (a layout of its own only).
  if (opt.run_layout)
    f.closeups = with_screen_domains(scene.closeups, label_room_.update(laid_out_, scene, f.camera, foreground_,
                                                                         foreground_generation_,
                                                                         [&]() -> const std::vector<std::string>& {
                                                                           return labels_of(scene, vols, f);
                                                                         }));
  f.quality = laid_out_.quality;
}

namespace {

// A closeup's bounding box in pixels, [x0, x1) x [y0, y1): every pixel its
// screen domain covers (as mark_tiles).
struct Box {
  int x0, y0, x1, y1;
};
Box box_of(const CuCloseup& c) {
  const double hw = c.kind == CU_KIND_3D ? c.radius_px : 0.5 * c.width_px;
  const double hh = c.kind == CU_KIND_3D ? c.radius_px : 0.5 * c.height_px;
  return {int(std::floor(c.screen_x - hw - 1)), int(std::floor(c.screen_y - hh - 1)),
          int(std::floor(c.screen_x + hw + 1)) + 1, int(std::floor(c.screen_y + hh + 1)) + 1};
}

// The tiles of the grid reduced 2^shift times per axis that cover `tiles`
// (full-size tiles), each once.
std::vector<cl_int2> reduced_tiles(const std::vector<cl_int2>& tiles, int shift) {
  std::vector<cl_int2> out;
  for (const cl_int2& t : tiles) {
    const cl_int2 r{{t.s[0] >> shift, t.s[1] >> shift}};
    bool seen = false;
    for (const cl_int2& o : out) seen = seen || (o.s[0] == r.s[0] && o.s[1] == r.s[1]);
    if (!seen) out.push_back(r);
  }
  return out;
}

}  // namespace

// The content key of every closeup: its parameter-buffer entry without its
// screen position, and how each of its volumes is shown (its own display
// overrides included).
std::vector<std::string> FrameRenderer::content_keys(const std::vector<CuCloseup>& cus,
                                                     const std::vector<ShownVolume>& shown) const {
  std::vector<std::string> keys;
  for (const CuCloseup& c : cus) {
    CuCloseup anywhere = c;
    anywhere.screen_x = anywhere.screen_y = 0.0f;
    DirtyKey k;
    k.add(volumes_generation_).add(anywhere);  // which data: the generation
    const int slots[CU_MAX_CLOSEUP_VOLUMES] = {c.styles.x, c.styles.y, c.styles.z, c.styles.w};
    for (int j = 0; j < c.volume_count && j < CU_MAX_CLOSEUP_VOLUMES; ++j) {
      const ShownVolume& s = shown[size_t(slots[j])];
      k.add(s.modality).add(s.window).add(s.lut).add(s.fused_lut).add(s.tf.lo).add(s.tf.hi);
      const ShadingParams sh = s.shading.value_or(shading_defaults(s.modality));
      k.add(sh.on).add(sh.ambient).add(sh.diffuse).add(sh.specular).add(sh.shininess).add(sh.gradient_scale);
      for (const auto& e : s.tf.entries) k.add(e);
    }
    keys.push_back(k.str());
  }
  return keys;
}

// The device entries of the laid-out closeups (errors named as in the
// session file), with the closeups' own displays in `shown`.
std::vector<CuCloseup> FrameRenderer::device_closeups(const Scene& scene, const SceneVolumes& vols, const Frame& f,
                                                      std::vector<ShownVolume>& shown) const {
  std::vector<CuCloseup> cus;
  for (size_t i = 0; i < f.closeups.size(); ++i) {
    const Closeup& c = f.closeups[i];
    std::vector<int> dev;
    for (const std::string& n : c.volumes) dev.push_back(device_index(scene, n));
    try {
      cus.push_back(make_cu_closeup(c, dev, *device_, shown_, scene.overview.step));
    } catch (const Error& e) {
      throw Error("closeups[" + std::to_string(i) + "]: " + e.what());
    }
  }
  shown = shown_;
  apply_closeup_displays(scene, vols, f.closeups, scene_of_device_, shown, cus);
  return cus;
}

// The tiles whose IDs must be cast again: those of every closeup that
// changed, moved, was added or removed, or is no longer cached, where it
// was and where it is now (`changed` marks the closeups now).
std::vector<cl_int2> FrameRenderer::changed_tiles(const std::vector<CuCloseup>& cus,
                                                  const std::vector<std::string>& keys,
                                                  const std::vector<bool>& placed, int width, int height,
                                                  std::vector<bool>& changed) const {
  std::vector<uint8_t> mark(size_t((width + kTile - 1) / kTile) * ((height + kTile - 1) / kTile), 0);
  changed.assign(cus.size(), false);
  for (size_t i = 0; i < std::max(keys.size(), closeup_keys_.size()); ++i) {
    const bool now = i < keys.size(), before = i < closeup_keys_.size();
    if (now && before && keys[i] == closeup_keys_[i] && cus[i].screen_x == cast_closeups_[i].screen_x &&
        cus[i].screen_y == cast_closeups_[i].screen_y && (placed[i] || i >= placed_.size() || !placed_[i]))
      continue;
    if (now) changed[i] = true;
    if (before) mark_tiles(cast_closeups_[i], width, height, mark);
    if (now) mark_tiles(cus[i], width, height, mark);
  }
  return marked_tiles(mark, width, height);
}

// Inputs, per closeup: its content key, its screen position and its place
// in the list (its ID, and who is drawn on top); for all of them: the image
// size and the device volumes. Output: the closeup-ID buffer and each
// closeup's image: its own, whole, in the atlas (closeup_atlas.h; the
// composite places it and resolves overlaps by the IDs), or a preview in
// image space. A closeup that moved or changed re-runs the IDs of the
// tiles its old and new screen domain touch; only a closeup with no cached
// image is cast, whatever lies over it: one that moves or makes way, even
// under or over another, is not.
void FrameRenderer::closeups_pass(const Scene& scene, const SceneVolumes& vols, const FrameOptions& opt, Frame& f) {
  const int W = scene.image.width, H = scene.image.height;
  std::vector<ShownVolume> shown;
  const std::vector<CuCloseup> cus = device_closeups(scene, vols, f, shown);
  const std::vector<std::string> keys = content_keys(cus, shown);
  size_t frame_pixels = 0;
  for (const CuCloseup& c : cus) {
    const Box b = box_of(c);
    frame_pixels += size_t(b.x1 - b.x0) * size_t(b.y1 - b.y0);
  }
  atlas_.begin_frame(frame_pixels);
  placement_host_.assign(std::max<size_t>(1, cus.size()), cl_int4{{-1, 0, 0, 0}});
  std::vector<bool> placed(cus.size(), false), preview(cus.size(), false), changed(cus.size(), true);
  for (size_t i = 0; i < cus.size(); ++i) {
    const Box b = box_of(cus[i]);
    const CloseupAtlas::Slot* s = atlas_.find(keys[i]);
    if (!s || s->width != b.x1 - b.x0 || s->height != b.y1 - b.y0) continue;
    placed[i] = true;
    placement_host_[i] = cl_int4{{int(s->offset), b.x0, b.y0, s->width | (s->height << 16)}};
  }
  DirtyKey all;
  all.add(W).add(H);
  const bool full = all.str() != keys_.closeups;
  std::vector<cl_int2> id_tiles;
  if (!full) {
    id_tiles = changed_tiles(cus, keys, placed, W, H, changed);
    if (id_tiles.empty()) {
      f.ids = ids_;
      return;
    }
  }
  const auto t0 = Clock::now();
  if (full) {
    closeups_.run(cus, *device_, shown, W, H, false);
    dirty_all(W, H);
  } else {
    closeups_.run_ids(cus, *device_, shown, id_tiles);
    for (const cl_int2& t : id_tiles) dirty_.add(t.s[0] * kTile, t.s[1] * kTile, (t.s[0] + 1) * kTile, (t.s[1] + 1) * kTile);
  }
  ids_ = closeups_.read_ids();  // picking, and where each closeup is on top
  if (opt.preview_closeups) {
    cast_previews(cus, full ? covered_tiles(cus, W, H) : id_tiles, placed, changed, preview, f);
  } else {
    cast_images(cus, keys, placed, W, H);
  }
  placement_.write(cl_, placement_host_.data(), placement_host_.size() * sizeof(cl_int4));
  f.timings.closeups_ms = ms_since(t0);
  f.timings.closeups_cast = closeups_.tile_count() > 0;
  f.timings.closeup_tiles = closeups_.tile_count();
  keys_.closeups = all.str();
  closeup_keys_ = keys;
  // A preview's closeup is not what its key says: the next full frame
  // casts it again (the refine).
  for (size_t i = 0; i < cus.size(); ++i)
    if (preview[i]) closeup_keys_[i] += "|preview";
  cast_closeups_ = cus;
  placed_ = std::move(placed);
  ++runs_.closeups;
  runs_.closeup_tiles += closeups_.tile_count();
  f.ids = ids_;
}

// A preview: the closeups that changed and have no image, at every
// 2^kPreviewShift-th pixel per axis of the tiles showing them (the
// reduced grid's tiles over `tiles`), in image space; the composite
// interpolates.
void FrameRenderer::cast_previews(const std::vector<CuCloseup>& cus, const std::vector<cl_int2>& tiles,
                                  const std::vector<bool>& placed, const std::vector<bool>& changed,
                                  std::vector<bool>& preview, Frame& f) {
  const int W = f.camera.width, H = f.camera.height;
  std::vector<cl_int2> colour_tiles;
  for (const cl_int2& t : tiles) {
    bool cast = false;
    for (int y = t.s[1] * kTile; y < std::min(H, (t.s[1] + 1) * kTile) && !cast; ++y)
      for (int x = t.s[0] * kTile; x < std::min(W, (t.s[0] + 1) * kTile) && !cast; ++x) {
        const int id = ids_[size_t(y) * W + x];
        cast = id >= 0 && !placed[size_t(id)];
      }
    if (cast) colour_tiles.push_back(t);
  }
  for (size_t i = 0; i < cus.size(); ++i)
    if (changed[i] && !placed[i]) {
      preview[i] = true;
      placement_host_[i] = cl_int4{{CU_PLACEMENT_PREVIEW, 0, 0, 0}};
      ++f.timings.preview_closeups;
    }
  closeups_.run_colours(*device_, reduced_tiles(colour_tiles, kPreviewShift), kPreviewShift);
}

// Full quality: every closeup with no image gets a rectangle in the atlas
// and is cast into it whole. One that does not fit (the atlas holds twice
// the frame's closeup pixels, so none should) is cast in image space.
void FrameRenderer::cast_images(const std::vector<CuCloseup>& cus, const std::vector<std::string>& keys,
                                std::vector<bool>& placed, int width, int height) {
  std::vector<cl_int4> tiles;
  std::vector<uint8_t> unplaced;
  for (size_t i = 0; i < cus.size(); ++i) {
    if (placed[i]) continue;
    const Box b = box_of(cus[i]);
    const int w = b.x1 - b.x0, h = b.y1 - b.y0;
    const CloseupAtlas::Slot* s = atlas_.reserve(keys[i], w, h);
    if (!s) {
      mark_tiles(cus[i], width, height, unplaced);
      continue;
    }
    placed[i] = true;
    placement_host_[i] = cl_int4{{int(s->offset), b.x0, b.y0, w | (h << 16)}};
    for (int ty = 0; ty * kTile < h; ++ty)
      for (int tx = 0; tx * kTile < w; ++tx) tiles.push_back(cl_int4{{int(i), tx, ty, 0}});
  }
  closeups_.run_images(*device_, tiles, placement_host_, atlas_.buffer());
  if (!unplaced.empty()) closeups_.run_colours(*device_, marked_tiles(unplaced, width, height), 0);
}

void FrameRenderer::decorations_pass(const Volume& reference, const FrameOptions& opt, const Frame& f) {
  const DecorationInputs in =
      decoration_inputs(f.closeups, f.camera, reference.world_bounds(), light_background_, opt.fade_behind);
  const std::string key = decorations_key(in);
  if (key == keys_.decorations) return;
  std::vector<CuDecoration> decos = make_decorations(in);
  decos_.write(cl_, decos.data(), decos.size() * sizeof(CuDecoration));
  // The composite redraws where a decoration was or is now. A border is
  // drawn only where its closeup is on top (by index), so a change in the
  // count redraws every decoration's place.
  const bool recount = decos.size() != decorations_.size();
  for (size_t i = 0; i < std::max(decos.size(), decorations_.size()); ++i) {
    const bool now = i < decos.size(), before = i < decorations_.size();
    if (!recount && std::memcmp(&decos[i], &decorations_[i], sizeof(CuDecoration)) == 0) continue;
    if (now)
      for (const DecorationBox& b : decoration_boxes(decos[i])) dirty_.add(b.x0, b.y0, b.x1, b.y1);
    if (before)
      for (const DecorationBox& b : decoration_boxes(decorations_[i])) dirty_.add(b.x0, b.y0, b.x1, b.y1);
  }
  decorations_ = std::move(decos);
  keys_.decorations = key;
  ++runs_.decorations;
}

const std::vector<std::string>& FrameRenderer::labels_of(const Scene& scene, const SceneVolumes& vols, const Frame& f) {
  // What closeup_label reads: the closeup's volume domain or slab, its
  // style, volumes (their modalities, and which data: the generation),
  // figures, annotation and magnification.
  labels_.resize(f.closeups.size());
  label_keys_.resize(f.closeups.size());
  std::vector<size_t> stale;  // the closeups whose label must be made again
  std::vector<std::string> stale_keys;
  for (size_t i = 0; i < f.closeups.size(); ++i) {
    const Closeup& c = f.closeups[i];
    const double magnification = closeup_magnification(c, f.camera);
    DirtyKey k;
    k.add(volumes_generation_).add(c.kind).add(c.style3d).add(c.style2d).add(c.center_mm).add(c.size_mm);
    k.add(c.rotation).add(c.alignment).add(c.normal).add(c.thickness_mm).add(magnification).add(c.annotation);
    for (const std::string& n : c.volumes) {
      const VolumeStyle* st = find_volume(scene, n);
      k.add(n).add(st ? st->modality : Modality::Other);
    }
    k.add(c.figures.has_value());
    if (c.figures)
      for (const std::string& fig : *c.figures) k.add(fig);
    std::string key = k.str();
    if (key == label_keys_[i]) continue;
    stale.push_back(i);
    stale_keys.push_back(std::move(key));
  }
  // A label's PET figures sum over the closeup's voxels: the labels are
  // made on as many threads as the host has cores (a first frame makes all).
  const size_t threads = std::min<size_t>(stale.size(), std::max(1u, std::thread::hardware_concurrency()));
  std::vector<std::exception_ptr> failed(threads);
  auto make = [&](size_t t) {
    try {
      for (size_t j = t; j < stale.size(); j += threads) {
        const Closeup& c = f.closeups[stale[j]];
        labels_[stale[j]] = closeup_label(c, scene, vols, closeup_magnification(c, f.camera));
      }
    } catch (...) {
      failed[t] = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  for (size_t t = 1; t < threads; ++t) pool.emplace_back(make, t);
  if (threads > 0) make(0);
  for (std::thread& t : pool) t.join();
  for (const std::exception_ptr& e : failed)
    if (e) std::rethrow_exception(e);
  for (size_t j = 0; j < stale.size(); ++j) label_keys_[stale[j]] = std::move(stale_keys[j]);
  return labels_;
}

// Inputs: the labels' text, the screen domains, the image size. Output:
// the text coverage layer on the device.
void FrameRenderer::text_pass(const Scene& scene, const SceneVolumes& vols, const Frame& f) {
  const int W = scene.image.width, H = scene.image.height;
  const std::vector<std::string>& labels = labels_of(scene, vols, f);
  DirtyKey k;
  k.add(W).add(H).add(foreground_generation_);  // labels keep off the foreground
  for (const std::string& l : labels) k.add(l);
  for (const Closeup& c : f.closeups) {
    const layout::Outline o = screen_domain(c);
    k.add(o.shape).add(o.center_px).add(o.radius_px).add(o.half_px).add(f.camera.project(c.center_mm));
  }
  // Orientation markers, triads and scale bars (orientation.h) go with the
  // text: they follow the views' axes and scales.
  k.add(f.camera.right).add(f.camera.up).add(f.camera.pixel_mm);
  for (const Closeup& c : f.closeups) {
    const CloseupAxes ax = closeup_axes(c);
    k.add(ax.right).add(ax.up).add(closeup_mm_per_px(c));
  }
  if (k.str() == keys_.text) return;
  const OrientationMarks marks = orientation_marks(f.camera, f.closeups, W, H, label_font_px(W, H));
  std::vector<TextRun> runs = label_runs(labels, f.closeups, W, H, foreground_, f.camera);
  runs.insert(runs.end(), marks.runs.begin(), marks.runs.end());
  // Only where a run or segment changed is re-rasterised, uploaded (its
  // rows) and composited again.
  const size_t n = size_t(W) * H;
  if (W != text_width_ || H != text_height_) {
    text_ = cl_.buffer(CL_MEM_READ_ONLY, n * 2);
    text_width_ = W;
    text_height_ = H;
  }
  const std::vector<PixelRect> changed = text_layer_.update(W, H, runs, marks.segments);
  const std::vector<uint8_t>& text = text_layer_.pixels();
  for (const PixelRect& r : changed) {
    const size_t row = size_t(W) * 2;
    cl_.write(text_, size_t(r.y1 - r.y0) * row, &text[size_t(r.y0) * row], size_t(r.y0) * row);
    dirty_.add(r.x0, r.y0, r.x1, r.y1);
  }
  keys_.text = k.str();
  ++runs_.text;
}

// Inputs: the outputs of every pass above (by how often each has run), the
// overview's resolution and the palette. Output: the RGBA8 image.
void FrameRenderer::composite_pass(Frame& f) {
  const int W = f.camera.width, H = f.camera.height;
  DirtyKey k;
  k.add(W).add(H).add(light_background_).add(cast_shift_).add(overview_window_).add(overview_lut_);
  k.add(runs_.overview).add(runs_.closeups).add(runs_.decorations).add(runs_.text);
  if (k.str() != keys_.composite) {
    const decoration_style::Palette& pal = palette(light_background_);
    CuComposite comp{};
    comp.width = W;
    comp.height = H;
    comp.overview_shift = cast_shift_;
    comp.window_lo = float(overview_window_.x);
    comp.window_hi = float(overview_window_.y);
    comp.lut = int(overview_lut_);
    comp.background = pal.background;
    comp.fan_rgba = pal.fan;
    comp.text_rgba = decoration_style::kTextRgba;
    cl_.write(comp_, sizeof comp, &comp);
    if (out_shared_ && (W != out_width_ || H != out_height_))
      throw Error("the shared output image is " + std::to_string(out_width_) + "x" + std::to_string(out_height_) +
                  ", the frame " + std::to_string(W) + "x" + std::to_string(H));
    if (W != out_width_ || H != out_height_) {
      out_ = cl_.image_rgba8(W, H);
      out_width_ = W;
      out_height_ = H;
      dirty_all(W, H);
    }
    if (keys_.composite.empty() || (!out_shared_ && rgba_.size() != size_t(W) * H * 4)) dirty_all(W, H);
    // Only the rectangles the passes changed: every other pixel of the
    // image (and of the read-back copy) keeps what the last composite wrote.
    // In CU_TILE-pixel steps (the work-group), clipped to the image.
    std::vector<Rect> rects;
    for (const Rect& r : dirty_.rects) {
      const Rect c{std::max(0, r.x0) / CU_TILE * CU_TILE, std::max(0, r.y0) / CU_TILE * CU_TILE, std::min(W, r.x1),
                   std::min(H, r.y1)};
      if (c.x1 > c.x0 && c.y1 > c.y0) rects.push_back(c);
    }
    dirty_ = Region{};
    if (tiles_for_.x != runs_.decorations || tiles_for_.y != W || tiles_for_.z != H) {
      const DecorationTiles t = decoration_tiles(decorations_, W, H);
      tile_first_.write(cl_, t.first.data(), t.first.size() * sizeof(int));
      tile_decos_.write(cl_, t.list.data(), t.list.size() * sizeof(int));
      tiles_for_ = glm::ivec3(runs_.decorations, W, H);
    }
    set_args(composite_.get(), comp_, decos_.mem(), tile_first_.mem(), tile_decos_.mem(), overview_.rgba_buffer(),
             overview_.value_buffer(), closeups_.ids(), closeups_.rgba(), text_, placement_.mem(), atlas_.buffer(), out_);
    if (!rects.empty()) {
      if (out_shared_) cl_.acquire_gl(out_);  // the GL texture itself: nothing crosses the bus
      for (const Rect& r : rects) {
        const size_t offset[2] = {size_t(r.x0), size_t(r.y0)};
        const size_t global[2] = {size_t(r.x1 - r.x0 + CU_TILE - 1) / CU_TILE * CU_TILE,
                                  size_t(r.y1 - r.y0 + CU_TILE - 1) / CU_TILE * CU_TILE};
        const size_t local[2] = {CU_TILE, CU_TILE};
        cl_.enqueue(composite_.get(), 2, offset, global, local);
        f.timings.composite_pixels += size_t(r.x1 - r.x0) * size_t(r.y1 - r.y0);
      }
      if (out_shared_) cl_.release_gl(out_);
      cl_.finish();
      if (out_shared_) {
        rgba_.clear();
      } else {
        rgba_.resize(size_t(W) * H * 4);
        for (const Rect& r : rects) cl_.read_image_rect(out_, r.x0, r.y0, r.x1 - r.x0, r.y1 - r.y0, W, rgba_.data());
      }
    }
    keys_.composite = k.str();
    ++runs_.composite;
  }
  f.rgba = rgba_;
}

void FrameRenderer::Region::add(int ax0, int ay0, int ax1, int ay1) {
  if (ax0 >= ax1 || ay0 >= ay1) return;
  // Merged with every rectangle it overlaps or nearly touches (within a
  // work-group: apart, the two would be rounded into the same groups
  // anyway), so the rectangles stay disjoint and few; past kMaxRects, one
  // bounding box (a dispatch per rectangle costs too).
  constexpr int kNear = 16;
  constexpr size_t kMaxRects = 16;
  Rect r{ax0, ay0, ax1, ay1};
  for (bool merged = true; merged;) {
    merged = false;
    for (size_t i = 0; i < rects.size(); ++i) {
      const Rect& o = rects[i];
      if (o.x0 <= r.x1 + kNear && r.x0 <= o.x1 + kNear && o.y0 <= r.y1 + kNear && r.y0 <= o.y1 + kNear) {
        r = Rect{std::min(r.x0, o.x0), std::min(r.y0, o.y0), std::max(r.x1, o.x1), std::max(r.y1, o.y1)};
        rects.erase(rects.begin() + std::ptrdiff_t(i));
        merged = true;
        break;
      }
    }
  }
  rects.push_back(r);
  if (rects.size() > kMaxRects) {
    Rect b = rects[0];
    for (const Rect& o : rects)
      b = Rect{std::min(b.x0, o.x0), std::min(b.y0, o.y0), std::max(b.x1, o.x1), std::max(b.y1, o.y1)};
    rects = {b};
  }
}

void FrameRenderer::share_output(ClMem image, int width, int height) {
  out_ = std::move(image);
  out_width_ = width;
  out_height_ = height;
  out_shared_ = true;
  keys_.composite.clear();
}

}  // namespace closeup
