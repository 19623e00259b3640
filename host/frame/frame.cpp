#include "host/frame/frame.h"

#include <algorithm>
#include <chrono>
#include <cmath>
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
#include "kernels/shared/value_colour.h"

namespace closeup {

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// The warm-up's tiny scene: a 32 x 32 image of a 2 x 2 x 2 volume with a
// 3D and a 2D closeup, so every pass runs once with the local sizes real
// frames use; their styles are among `marches` (the closeup program's).
struct WarmScene {
  Scene scene;
  SceneVolumes vols;
};
WarmScene warm_scene(int marches) {
  static const uint8_t raw[8] = {0, 1, 2, 3, 4, 5, 6, 7};
  if (marches == 0) marches = CU_MARCH_ALL;  // as CloseupPass builds it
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
  c3.style3d = marches & CU_MARCH_MIP ? Style3D::Mip
               : marches & CU_MARCH_DVR ? Style3D::Dvr
               : marches & CU_MARCH_ISO ? Style3D::Iso
                                        : Style3D::Fusion;
  if (c3.style3d == Style3D::Fusion) {  // CU_MARCH_MULTI: two volumes
    VolumeStyle v2 = v;
    v2.name = "warm-up 2";
    s.volumes.push_back(v2);
    c3.volumes.push_back(v2.name);
  }
  if (marches & ~CU_MARCH_2D) s.closeups.push_back(c3);
  if (marches & CU_MARCH_2D) s.closeups.push_back(c2);
  for (const VolumeStyle& vs : s.volumes)
    w.vols.by_index.push_back(std::make_unique<Volume>(
        make_volume<uint8_t>(vs.name, Modality::Other, {2, 2, 2}, glm::dmat4(1.0), raw)));
  return w;
}

}  // namespace

FrameRenderer::FrameRenderer(ClContext& cl, bool count_samples, int packet, int marches)
    : cl_(cl), count_samples_(count_samples), overview_(cl, packet, true, count_samples),
      closeups_(cl, true, packet, count_samples, marches), composite_(cl), atlas_(cl) {
  warm_up(marches);
}

void FrameRenderer::invalidate() {
  displays_.key.clear();
  overview_out_.key.clear();
  layout_out_.key.clear();
  closeups_out_.key.clear();
  closeups_out_.content_keys.clear();
  closeups_out_.placed.clear();
  decorations_out_.key.clear();
  text_out_.key.clear();
  composite_.forget();
  atlas_.clear();
}

std::unique_ptr<FrameRenderer> make_frame_renderer(ClContext& cl, bool count_samples, bool progress, int marches) {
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
    r = std::make_unique<FrameRenderer>(cl, count_samples, 0, marches);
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

void FrameRenderer::warm_up(int marches) {
  WarmScene w = warm_scene(marches);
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
  // Later frames composite only what changed, at an offset: PoCL compiles
  // that dispatch apart from one at offset zero (the renders above).
  composite_.warm_up_offset();
  // Forget the tiny frame: the first real one re-uploads and re-runs.
  device_.reset();
  device_set_.volumes.clear();
  invalidate();
}

Frame FrameRenderer::render(const Scene& scene, const SceneVolumes& vols, const FrameOptions& opt) {
  Frame f;
  render_into(f, scene, vols, opt);
  return f;
}

void FrameRenderer::render_into(Frame& f, const Scene& scene, const SceneVolumes& vols, const FrameOptions& opt) {
  f.stats = FrameStats{};
  f.quality = layout::Quality{};
  const Volume* ref = vols.get(scene, scene.overview.reference);
  if (!ref) throw Error("overview reference '" + scene.overview.reference + "' is not loaded");
  f.camera = make_overview_camera(scene.overview, *ref, scene.image.width, scene.image.height);
  // Each pass's device work (FrameStats), from the context's counters.
  PassCost mark = device_now();
  upload_volumes(scene, vols);
  f.stats.volumes = cost_since(mark);
  const auto t_displays = Clock::now();
  displays_pass(scene, vols, f);
  f.stats.displays_ms = ms_since(t_displays);
  mark = device_now();
  overview_pass(scene, opt, f);
  f.stats.overview = cost_since(mark);
  const auto t_layout = Clock::now();
  layout_pass(scene, vols, opt, f);
  f.stats.layout_ms = ms_since(t_layout);
  mark = device_now();
  closeups_pass(scene, opt, f);
  f.stats.closeups = cost_since(mark);
  const auto t_comp = Clock::now();
  mark = device_now();
  decorations_pass(*ref, opt, f);
  // A preview that keeps the closeups where they are keeps their labels:
  // only the orientation marks would turn, and the release refines them.
  if (!(opt.preview && !opt.preview_layout && !text_out_.key.empty())) {
    const auto t_text = Clock::now();
    const double labels_before = f.stats.labels_ms;
    text_pass(scene, vols, opt.keeps_figures(), f);
    f.stats.text_ms = ms_since(t_text) - (f.stats.labels_ms - labels_before);
  }
  composite_pass(f);
  f.stats.composite = cost_since(mark);
  f.stats.composite_ms = ms_since(t_comp);
  f.stats.samples_counted = count_samples_;
  if (count_samples_ && f.stats.overview_cast) {
    f.stats.overview_samples = overview_.counts();
  }
  if (count_samples_ && f.stats.closeups_cast) f.stats.closeup_samples = closeups_.counts();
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
  if (set != device_set_.volumes || !device_) {
    const auto t0 = Clock::now();
    device_.reset();
    device_ = std::make_unique<DeviceVolumes>(cl_, set);
    device_set_.volumes = set;
    ++device_set_.generation;
    // New device buffers: what was cast from the old ones is stale.
    overview_out_.key.clear();
    closeups_out_.key.clear();
    volumes_upload_ms_ = ms_since(t0);
  }
  device_set_.scene_of_device = scene_of;
}
int FrameRenderer::device_index(const Scene& scene, const std::string& name) const {
  const int si = scene_index(scene, name);
  for (size_t j = 0; j < device_set_.scene_of_device.size(); ++j)
    if (int(device_set_.scene_of_device[j]) == si) return int(j);
  throw Error("volume '" + name + "' is not loaded");
}

// Inputs: displays_key (the volumes' styles, the closeups' own displays,
// the overview's window settings). Output: how each volume is shown in each
// view, resolved before any pass casts.
void FrameRenderer::displays_pass(const Scene& scene, const SceneVolumes& vols, const Frame& f) {
  if (resolve_displays(scene, vols, device_set_, f.camera.forward, displays_)) ++runs_.displays;
}
// Inputs: the camera, the image size, the reference volume, its step,
// window and LUT, whether raw outputs are wanted and whether this is a
// preview. Output: the overview's device buffers (colours for the
// composite), its values and foreground (full-size casts only).
void FrameRenderer::overview_pass(const Scene& scene, const FrameOptions& opt, Frame& f) {
  const int W = scene.image.width, H = scene.image.height;
  OverviewOutputs& o = overview_out_;
  OverviewRequest req;
  req.volume = device_index(scene, scene.overview.reference);
  req.step = scene.overview.step;
  req.mip = scene.overview.mip;
  req.window = displays_.overview_window;
  req.lut = displays_.overview_lut;
  // The colour path (bricks below the window's floor skipped) unless the
  // raw outputs are read: colours and the foreground (values above the
  // floor) come out the same, and picking asks for its pixel (overview_at).
  req.raw = opt.read_overview;
  o.light_background = req.lut == Lut::InvertedGray;
  const int shift = opt.preview ? kPreviewShift : 0;
  f.stats.overview_shift = o.shift;  // unless it is cast now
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
  const std::string key = overview_key(cam, req);
  // The window and the LUT are applied by the composite to the kept max
  // values: a change of colour alone casts nothing. A raw cast serves a
  // colour-only frame too.
  if (o.serves(key, req)) {
    if (req.window != o.window || req.lut != o.lut) {
      o.window = req.window;
      o.lut = req.lut;
      f.stats.overview_recoloured = true;
      dirty_.add_all(W, H);
      if (o.shift == 0 && o.image.value.size() == size_t(W) * H) update_foreground(req.window);
    }
    return;
  }
  const auto t0 = Clock::now();
  overview_.run(cam, *device_, req);
  o.camera = cam;
  o.request = req;
  o.shift = shift;
  o.raw = req.raw;
  if (req.raw) {
    o.image = overview_.read();
  } else if (shift == 0) {
    o.image = OverviewImage{};
    o.image.width = W;
    o.image.height = H;
    o.image.value = overview_.read_values();
  }
  f.stats.overview_ms = ms_since(t0);
  f.stats.overview_cast = true;
  f.stats.overview_shift = shift;
  o.key = key;
  o.window = req.window;
  o.lut = req.lut;
  ++runs_.overview;
  dirty_.add_all(W, H);
  // A preview keeps the foreground (and so the layout) of the last full cast.
  if (shift > 0) return;
  update_foreground(req.window);
}
void FrameRenderer::update_foreground(glm::dvec2 window) {
  // Foreground: rays that met the volume and show more than the window's
  // floor: the body, not the volume's box.
  OverviewOutputs& o = overview_out_;
  std::vector<uint8_t> fg(o.image.value.size(), 0);
  const double lo = window.x + 0.02 * (window.y - window.x);
  for (size_t i = 0; i < fg.size(); ++i) fg[i] = o.image.value[i] > lo ? 255 : 0;
  // The layout's cost map: what the overview shows brightest in its window.
  std::vector<uint8_t> sal = overview_saliency(o.image.value, window);
  if (fg != o.foreground || sal != o.saliency) {
    o.foreground = std::move(fg);
    o.saliency = std::move(sal);
    ++o.foreground_generation;
  }
}
const OverviewImage& FrameRenderer::overview() {
  OverviewOutputs& o = overview_out_;
  if (!o.raw && device_ && o.camera.width > 0) {
    OverviewRequest exact = o.request;
    exact.raw = true;
    overview_.run(o.camera, *device_, exact);
    o.image = overview_.read();
    o.raw = true;
  }
  return o.image;
}
glm::vec4 FrameRenderer::overview_at(int x, int y, float* value) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const OverviewOutputs& o = overview_out_;
  if (value) *value = nan;
  if (!device_ || x < 0 || y < 0) return glm::vec4(nan);
  const int px = x >> o.shift, py = y >> o.shift;
  if (px >= o.camera.width || py >= o.camera.height) return glm::vec4(nan);
  if (o.raw) {
    const size_t i = size_t(py) * o.camera.width + px;
    if (value) *value = o.image.value[i];
    return o.image.position[i];
  }
  return overview_.pick(o.camera, *device_, o.request, px, py, value);
}
std::vector<glm::vec4> FrameRenderer::closeup_rgba() {
  std::vector<glm::vec4> img = closeups_.read_rgba();  // previews, and images that did not fit
  if (img.size() != closeups_out_.ids.size()) return img;
  std::vector<glm::vec4> atlas(atlas_.capacity());
  if (!atlas.empty()) cl_.read(atlas_.buffer(), atlas.size() * sizeof(glm::vec4), atlas.data());
  const int W = closeups_.width();
  for (size_t p = 0; p < img.size(); ++p) {
    const int id = closeups_out_.ids[p];
    if (id < 0) {
      img[p] = glm::vec4(0.0f);
      continue;
    }
    const cl_int4 pl = closeups_out_.placement[size_t(id)];
    if (pl.s[0] < 0) continue;
    const int w = pl.s[3] & 0xFFFF, ax = int(p % size_t(W)) - pl.s[1], ay = int(p / size_t(W)) - pl.s[2];
    const glm::vec4 kept = atlas[size_t(pl.s[0]) + size_t(ay) * size_t(w) + size_t(ax)];
    const CuValueColour& vc = closeups_out_.value_colours[size_t(id)];
    img[p] = vc.mode == CU_COLOURS_CAST ? kept : glm::vec4(value_rgb(&vc, kept.x, kept.y, glm::vec3(CU_CLOSEUP_BACKGROUND_R, CU_CLOSEUP_BACKGROUND_G, CU_CLOSEUP_BACKGROUND_B)), 1.0f);
  }
  return img;
}

void FrameRenderer::prepare_picking() {
  if (device_ && !closeups_out_.ids.empty()) closeups_.position_at(*device_, -1, -1);  // off the image: the kernel returns at once
}

glm::vec4 FrameRenderer::closeup_at(int x, int y) {
  if (!device_ || closeups_out_.ids.empty()) return glm::vec4(std::numeric_limits<float>::quiet_NaN());
  return closeups_.position_at(*device_, x, y);
}

// Inputs: the closeups' anchors, importances, pins and screen domains, the
// layout constants, the foreground, the labels' text. Output: the laid-out
// closeups, shrunk where their labels need room.
void FrameRenderer::layout_pass(const Scene& scene, const SceneVolumes& vols, const FrameOptions& opt, Frame& f) {
  const LayoutPassInput in{&scene, &f.camera, &overview_out_.foreground, opt.run_layout, &overview_out_.saliency};
  const std::string key = layout_key(in, overview_out_.foreground_generation);
  // A preview keeps the screen domains of the last layout (its key stays
  // old, so the next full frame lays out again).
  LayoutOutputs& l = layout_out_;
  const bool keep = opt.preview && !opt.preview_layout && l.laid_out.screen_domains.size() == scene.closeups.size();
  if (key != l.key && !keep) {
    l.laid_out = lay_out(in);
    l.key = key;
    ++runs_.layout;
  }
  f.closeups = with_screen_domains(scene.closeups, l.laid_out);
  // Room for the labels beside their closeups (a layout of its own only);
  // a preview that keeps the layout keeps the room it had.
  if (keep && l.shown.screen_domains.size() == scene.closeups.size()) {
    f.closeups = with_screen_domains(scene.closeups, l.shown);
  } else if (opt.run_layout) {
    const auto t_room = Clock::now();
    const double labels_before = f.stats.labels_ms;
    l.shown = l.label_room.update(l.laid_out, scene, f.camera, overview_out_.foreground,
                                  overview_out_.foreground_generation, [&]() -> const std::vector<std::string>& {
                                    return labels_of(scene, vols, opt.keeps_figures(), f);
                                  });
    f.closeups = with_screen_domains(scene.closeups, l.shown);
    f.stats.room_ms = ms_since(t_room) - (f.stats.labels_ms - labels_before);
  } else {
    l.shown = l.laid_out;
  }
  f.quality = l.laid_out.quality;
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

// The device entries of the laid-out closeups (errors named as in the
// session file), with the styles and iso values the display stage resolved.
std::vector<CuCloseup> FrameRenderer::device_closeups(const Scene& scene, const Frame& f) const {
  std::vector<CuCloseup> cus;
  for (size_t i = 0; i < f.closeups.size(); ++i) {
    const Closeup& c = f.closeups[i];
    std::vector<int> dev;
    for (const std::string& n : c.volumes) dev.push_back(device_index(scene, n));
    try {
      cus.push_back(make_cu_closeup(c, dev, *device_, displays_.shown, closeup_step(c, scene.overview.step)));
    } catch (const Error& e) {
      throw Error("closeups[" + std::to_string(i) + "]: " + e.what());
    }
    cus.back().styles = displays_.styles[i];
    if (!std::isnan(displays_.iso_values[i])) cus.back().iso_value = displays_.iso_values[i];
  }
  return cus;
}

// The tiles whose IDs must be cast again: those of every closeup that
// changed, moved, was added or removed, or is no longer cached, or was
// cast in image space and is coloured anew (`recoloured`: an atlas image
// is re-coloured by the composite), where it was and where it is now
// (`changed` marks the closeups now).
std::vector<cl_int2> FrameRenderer::changed_tiles(const std::vector<CuCloseup>& cus,
                                                  const std::vector<std::string>& keys,
                                                  const std::vector<bool>& placed,
                                                  const std::vector<bool>& recoloured, int width, int height,
                                                  std::vector<bool>& changed) const {
  std::vector<uint8_t> mark(size_t((width + kTile - 1) / kTile) * ((height + kTile - 1) / kTile), 0);
  changed.assign(cus.size(), false);
  for (size_t i = 0; i < std::max(keys.size(), closeups_out_.content_keys.size()); ++i) {
    const bool now = i < keys.size(), before = i < closeups_out_.content_keys.size();
    if (now && before && keys[i] == closeups_out_.content_keys[i] && cus[i].screen_x == closeups_out_.cast[i].screen_x &&
        cus[i].screen_y == closeups_out_.cast[i].screen_y &&
        (placed[i] || ((i >= closeups_out_.placed.size() || !closeups_out_.placed[i]) && !recoloured[i])))
      continue;
    if (now) changed[i] = true;
    if (before) mark_tiles(closeups_out_.cast[i], width, height, mark);
    if (now) mark_tiles(cus[i], width, height, mark);
  }
  return marked_tiles(mark, width, height);
}

// How the composite colours each closeup's image (value_colour), uploaded
// where it changed, whose pixels the composite then redraws: a change of
// window or LUT alone re-colours an image that keeps values. Returns which
// closeups are coloured anew.
std::vector<bool> FrameRenderer::update_value_colours(const std::vector<CuCloseup>& cus, int width, int height) {
  CloseupOutputs& o = closeups_out_;
  std::vector<CuValueColour> vcs;
  for (const CuCloseup& c : cus) vcs.push_back(value_colour(c, displays_.shown));
  std::vector<bool> recoloured(cus.size(), false);
  bool any = vcs.size() != o.value_colours.size() || !o.value_colour_buffer.mem();
  for (size_t i = 0; i < cus.size(); ++i) {
    recoloured[i] = i >= o.value_colours.size() || std::memcmp(&vcs[i], &o.value_colours[i], sizeof(CuValueColour)) != 0;
    if (!recoloured[i]) continue;
    any = true;
    const Box b = box_of(cus[i]);
    dirty_.add(std::max(0, b.x0), std::max(0, b.y0), std::min(width, b.x1), std::min(height, b.y1));
  }
  if (any) {
    const std::vector<CuValueColour> upload = vcs.empty() ? std::vector<CuValueColour>(1, CuValueColour{}) : vcs;
    o.value_colour_buffer.write(cl_, upload.data(), upload.size() * sizeof(CuValueColour));
    ++o.value_colour_generation;
  }
  o.value_colours = std::move(vcs);
  return recoloured;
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
void FrameRenderer::closeups_pass(const Scene& scene, const FrameOptions& opt, Frame& f) {
  const int W = scene.image.width, H = scene.image.height;
  const std::vector<ShownVolume>& shown = displays_.shown;
  const std::vector<CuCloseup> cus = device_closeups(scene, f);
  std::vector<std::string> keys;
  for (const CuCloseup& c : cus) keys.push_back(closeup_content_key(c, shown, device_set_.generation));
  size_t frame_pixels = 0;
  for (const CuCloseup& c : cus) {
    const Box b = box_of(c);
    frame_pixels += size_t(b.x1 - b.x0) * size_t(b.y1 - b.y0);
  }
  atlas_.begin_frame(frame_pixels);
  closeups_out_.placement.assign(std::max<size_t>(1, cus.size()), cl_int4{{-1, 0, 0, 0}});
  const std::vector<bool> recoloured = update_value_colours(cus, W, H);
  std::vector<bool> placed(cus.size(), false), preview(cus.size(), false), changed(cus.size(), true);
  for (size_t i = 0; i < cus.size(); ++i) {
    const Box b = box_of(cus[i]);
    const CloseupAtlas::Slot* s = atlas_.find(keys[i]);
    if (!s || s->width != b.x1 - b.x0 || s->height != b.y1 - b.y0) continue;
    placed[i] = true;
    closeups_out_.placement[i] = cl_int4{{int(s->offset), b.x0, b.y0, s->width | (s->height << 16)}};
  }
  DirtyKey all;
  all.add(W).add(H);
  const bool full = all.str() != closeups_out_.key;
  std::vector<cl_int2> id_tiles;
  if (!full) {
    id_tiles = changed_tiles(cus, keys, placed, recoloured, W, H, changed);
    if (id_tiles.empty()) {
      f.ids = closeups_out_.ids;
      return;
    }
  }
  const auto t0 = Clock::now();
  if (full) {
    closeups_.run(cus, *device_, shown, W, H, false);
    dirty_.add_all(W, H);
  } else {
    closeups_.run_ids(cus, *device_, shown, id_tiles);
    for (const cl_int2& t : id_tiles) dirty_.add(t.s[0] * kTile, t.s[1] * kTile, (t.s[0] + 1) * kTile, (t.s[1] + 1) * kTile);
  }
  closeups_out_.ids = closeups_.read_ids();  // picking, and where each closeup is on top
  if (opt.preview_closeups) {
    cast_previews(cus, full ? covered_tiles(cus, W, H) : id_tiles, placed, changed, preview, f);
  } else {
    cast_images(cus, keys, placed, W, H);
  }
  closeups_out_.placement_buffer.write(cl_, closeups_out_.placement.data(), closeups_out_.placement.size() * sizeof(cl_int4));
  f.stats.closeups_ms = ms_since(t0);
  f.stats.closeups_cast = closeups_.tile_count() > 0;
  f.stats.closeup_tiles = closeups_.tile_count();
  closeups_out_.key = all.str();
  closeups_out_.content_keys = keys;
  // A preview's closeup is not what its key says: the next full frame
  // casts it again (the refine).
  for (size_t i = 0; i < cus.size(); ++i)
    if (preview[i]) closeups_out_.content_keys[i] += "|preview";
  closeups_out_.cast = cus;
  closeups_out_.placed = std::move(placed);
  ++runs_.closeups;
  runs_.closeup_tiles += closeups_.tile_count();
  f.ids = closeups_out_.ids;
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
        const int id = closeups_out_.ids[size_t(y) * W + x];
        cast = id >= 0 && !placed[size_t(id)];
      }
    if (cast) colour_tiles.push_back(t);
  }
  for (size_t i = 0; i < cus.size(); ++i)
    if (changed[i] && !placed[i]) {
      preview[i] = true;
      closeups_out_.placement[i] = cl_int4{{CU_PLACEMENT_PREVIEW, 0, 0, 0}};
      ++f.stats.preview_closeups;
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
    closeups_out_.placement[i] = cl_int4{{int(s->offset), b.x0, b.y0, w | (h << 16)}};
    for (int ty = 0; ty * kTile < h; ++ty)
      for (int tx = 0; tx * kTile < w; ++tx) tiles.push_back(cl_int4{{int(i), tx, ty, 0}});
  }
  closeups_.run_images(*device_, tiles, closeups_out_.placement, atlas_.buffer());
  if (!unplaced.empty()) closeups_.run_colours(*device_, marked_tiles(unplaced, width, height), 0);
}

void FrameRenderer::decorations_pass(const Volume& reference, const FrameOptions& opt, const Frame& f) {
  const DecorationInputs in = decoration_inputs(f.closeups, f.camera, reference.world_bounds(),
                                                overview_out_.light_background, opt.fade_behind);
  const std::string key = decorations_key(in);
  DecorationOutputs& d = decorations_out_;
  if (key == d.key) return;
  std::vector<CuDecoration> decos = make_decorations(in);
  d.buffer.write(cl_, decos.data(), decos.size() * sizeof(CuDecoration));
  // The composite redraws where a decoration was or is now. A border is
  // drawn only where its closeup is on top (by index), so a change in the
  // count redraws every decoration's place.
  const bool recount = decos.size() != d.decorations.size();
  for (size_t i = 0; i < std::max(decos.size(), d.decorations.size()); ++i) {
    const bool now = i < decos.size(), before = i < d.decorations.size();
    if (!recount && std::memcmp(&decos[i], &d.decorations[i], sizeof(CuDecoration)) == 0) continue;
    if (now)
      for (const DecorationBox& b : decoration_boxes(decos[i])) dirty_.add(b.x0, b.y0, b.x1, b.y1);
    if (before)
      for (const DecorationBox& b : decoration_boxes(d.decorations[i])) dirty_.add(b.x0, b.y0, b.x1, b.y1);
  }
  d.decorations = std::move(decos);
  d.key = key;
  ++runs_.decorations;
}
const std::vector<std::string>& FrameRenderer::labels_of(const Scene& scene, const SceneVolumes& vols,
                                                        bool keep_figures, Frame& f) {
  const auto t0 = Clock::now();
  TextOutputs& t = text_out_;
  const size_t n = f.closeups.size();
  t.labels.resize(n), t.label_keys.resize(n), t.figures.resize(n), t.figure_keys.resize(n);
  std::vector<size_t> stale;  // the closeups whose PET figures must be made again
  std::vector<std::string> stale_keys;
  for (size_t i = 0; i < n; ++i) {
    std::string key = figures_key(f.closeups[i], scene, device_set_.generation);
    if (key == t.figure_keys[i] || (keep_figures && !t.figure_keys[i].empty())) continue;
    stale.push_back(i);
    stale_keys.push_back(std::move(key));
  }
  // A label's PET figures sum over the closeup's voxels: they are made on
  // as many threads as the host has cores (a first frame makes all).
  const size_t threads = std::min<size_t>(stale.size(), std::max(1u, std::thread::hardware_concurrency()));
  std::vector<std::exception_ptr> failed(threads);
  auto make = [&](size_t th) {
    try {
      for (size_t j = th; j < stale.size(); j += threads)
        t.figures[stale[j]] = closeup_figures(f.closeups[stale[j]], scene, vols);
    } catch (...) {
      failed[th] = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  for (size_t th = 1; th < threads; ++th) pool.emplace_back(make, th);
  if (threads > 0) make(0);
  for (std::thread& th : pool) th.join();
  for (const std::exception_ptr& e : failed)
    if (e) std::rethrow_exception(e);
  for (size_t j = 0; j < stale.size(); ++j) t.figure_keys[stale[j]] = std::move(stale_keys[j]);
  for (size_t i = 0; i < n; ++i) {
    const Closeup& c = f.closeups[i];
    const double mag = closeup_magnification(c, f.camera);
    std::string key = label_key(c, scene, mag, device_set_.generation) + '\x1f' + t.figures[i];
    if (key == t.label_keys[i]) continue;
    t.labels[i] = closeup_label(c, scene, mag, t.figures[i]);
    t.label_keys[i] = std::move(key);
  }
  f.stats.labels_ms += ms_since(t0);
  return t.labels;
}
// Inputs: the labels' text, the screen domains, the image size. Output:
// the text coverage layer on the device.
void FrameRenderer::text_pass(const Scene& scene, const SceneVolumes& vols, bool keep_figures, Frame& f) {
  const int W = scene.image.width, H = scene.image.height;
  const std::vector<std::string>& labels = labels_of(scene, vols, keep_figures, f);
  const std::vector<uint8_t>& foreground = overview_out_.foreground;
  TextOutputs& t = text_out_;
  std::string key = text_key(labels, f.closeups, f.camera, W, H, overview_out_.foreground_generation);
  if (key == t.key) return;
  const OrientationMarks marks = orientation_marks(f.camera, f.closeups, W, H, label_font_px(W, H));
  std::vector<TextRun> runs = label_runs(labels, f.closeups, W, H, foreground, f.camera);
  runs.insert(runs.end(), marks.runs.begin(), marks.runs.end());
  // Only where a run or segment changed is re-rasterised, uploaded (its
  // rows) and composited again.
  const size_t n = size_t(W) * H;
  if (W != t.width || H != t.height) {
    t.buffer = cl_.buffer(CL_MEM_READ_ONLY, n * 2);
    t.width = W;
    t.height = H;
  }
  const std::vector<PixelRect> changed = t.layer.update(W, H, runs, marks.segments);
  const std::vector<uint8_t>& text = t.layer.pixels();
  for (const PixelRect& r : changed) {
    const size_t row = size_t(W) * 2;
    cl_.write(t.buffer, size_t(r.y1 - r.y0) * row, &text[size_t(r.y0) * row], size_t(r.y0) * row);
    dirty_.add(r.x0, r.y0, r.x1, r.y1);
  }
  t.key = std::move(key);
  ++runs_.text;
}
// Inputs: the outputs of every pass above (by how often each has run), the
// overview's resolution and the palette. Output: the RGBA8 image.
void FrameRenderer::composite_pass(Frame& f) {
  const int W = f.camera.width, H = f.camera.height;
  const OverviewOutputs& o = overview_out_;
  const decoration_style::Palette& pal = palette(o.light_background);
  CuComposite comp{};
  comp.width = W;
  comp.height = H;
  comp.overview_shift = o.shift;
  comp.window_lo = float(o.window.x);
  comp.window_hi = float(o.window.y);
  comp.lut = int(o.lut);
  comp.background = pal.background;
  comp.fan_rgba = pal.fan;
  comp.text_rgba = decoration_style::kTextRgba;
  const std::string key =
      CompositePass::key(comp, {o.light_background, runs_.overview, runs_.closeups, runs_.decorations, runs_.text,
                                closeups_out_.value_colour_generation});
  if (composite_.stale(key)) {
    DecorationOutputs& d = decorations_out_;
    if (d.tiles_for != glm::ivec3(runs_.decorations, W, H)) {
      const DecorationTiles t = decoration_tiles(d.decorations, W, H);
      composite_.set_decoration_tiles(t.first, t.list);
      d.tiles_for = glm::ivec3(runs_.decorations, W, H);
    }
    const CompositeLayers layers{&d.buffer.mem(), &overview_.rgba_buffer(), &overview_.value_buffer(), &closeups_.ids(),
                                 &closeups_.rgba(), &text_out_.buffer, &closeups_out_.placement_buffer.mem(),
                                 &atlas_.buffer(), &closeups_out_.value_colour_buffer.mem()};
    f.stats.composite_pixels = composite_.run(key, comp, layers, dirty_);
    ++runs_.composite;
  }
  f.rgba = composite_.rgba();
}

void FrameRenderer::share_output(ClMem image, int width, int height) { composite_.share_output(std::move(image), width, height); }
}  // namespace closeup
