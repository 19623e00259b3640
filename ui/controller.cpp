#include "ui/controller.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include <glm/gtc/quaternion.hpp>

#include "host/core/error.h"
#include "host/frame/cine.h"
#include "host/frame/decoration_style.h"
#include "host/frame/layout_pass.h"
#include "host/scene/session.h"
#include "layout/geometry.h"
#include "layout/layout.h"
#include "ui/trackball.h"
#include "host/scene/twins.h"

namespace closeup::ui {

namespace {

// Below this many px between press and release a left press is a click.
constexpr double kClickSlopPx = 3.0;
// Degrees of overview rotation per px of drag.
constexpr double kOverviewDegPerPx = 0.4;
// One wheel step magnifies a 3D closeup by 1 / kMagnifyStep.
constexpr double kMagnifyStep = 0.85;
constexpr double kImportanceStep = 0.05;
// A press this close to an anchor marker's centre grabs the anchor (the
// marker's radius, its 1 px ring and a pixel of slack).
constexpr double kAnchorGrabPx = decoration_style::kMarkerPx + 2.0;

// The closeup-ID buffer at a window pixel: -1 outside closeups or the image.
int id_at(const ShownFrame& s, double x, double y) {
  const int W = s.frame->camera.width, H = s.frame->camera.height;
  const int px = int(std::floor(x)), py = int(std::floor(y));
  if (px < 0 || py < 0 || px >= W || py >= H) return -1;
  const size_t i = size_t(py) * W + px;
  if (i >= s.frame->ids.size()) return -1;
  const int id = s.frame->ids[i];
  return id >= 0 && size_t(id) < s.frame->closeups.size() ? id : -1;
}

const Style3D kStyles3D[] = {Style3D::Mip, Style3D::Dvr, Style3D::Iso, Style3D::Fusion, Style3D::PetModulatedCt,
                             Style3D::Ghosting};
const Style2D kStyles2D[] = {Style2D::Slice, Style2D::Mip, Style2D::Mean, Style2D::Fused};
const Style2D kSlabModes[] = {Style2D::Slice, Style2D::Mip, Style2D::Mean};
const Lut kLuts[] = {Lut::Gray, Lut::InvertedGray, Lut::Hot, Lut::Rainbow};
const View kViews[] = {View::Anterior, View::Posterior, View::Left, View::Right, View::Superior, View::Inferior};

template <class T, size_t N>
T next_of(const T (&all)[N], T now) {
  for (size_t i = 0; i < N; ++i)
    if (all[i] == now) return all[(i + 1) % N];
  return all[0];
}

// Removes the last UTF-8 character.
void pop_utf8(std::string& s) {
  while (!s.empty()) {
    const unsigned char c = static_cast<unsigned char>(s.back());
    s.pop_back();
    if ((c & 0xC0) != 0x80) break;
  }
}

}  // namespace

Closeup default_closeup(const Scene& scene, const glm::dvec3& anchor_mm) {
  Closeup c;
  c.volumes = {scene.overview.reference};
  c.center_mm = anchor_mm;
  c.rotation = overview_rotation(scene.overview);
  const VolumeStyle* ref = find_volume(scene, scene.overview.reference);
  const Modality m = ref ? ref->modality : Modality::Other;
  if (m == Modality::PT || m == Modality::CT) {
    c.kind = CloseupKind::Volume3D;
    c.style3d = m == Modality::PT ? Style3D::Mip : Style3D::Dvr;
    c.size_mm = 60.0;
  } else {
    c.kind = CloseupKind::Slice2D;
    c.style2d = Style2D::Slice;
    c.alignment = Alignment::Axial;
    c.normal = alignment_normal(Alignment::Axial);
    c.size_mm = 90.0;
  }
  return c;
}

Controller::Controller(Scene scene, SceneVolumes volumes, std::string session_path)
    : scene_(std::move(scene)), volumes_(std::move(volumes)), session_path_(std::move(session_path)) {}

FrameOptions Controller::frame_options() const {
  FrameOptions fo;
  fo.preview = previewing();
  fo.preview_closeups = previewing_closeups();
  fo.preview_layout = playing_;
  fo.fade_behind = playing_;
  // While a closeup is dragged, the drag's own layout (LayoutSession) has
  // placed every closeup: the frame shows them there instead of laying
  // them out again; the release lays the whole set out.
  fo.run_layout = drag_ != Drag::Move;
  return fo;
}

void Controller::rest() {
  if (!scrolling_) return;
  scrolling_ = false;
  changed_ = true;
}

bool Controller::take_changed() { return std::exchange(changed_, false); }

void Controller::begin_edit() {
  undo_.push(scene_);
  changed_ = true;
  error_.clear();
}

void Controller::refuse_last_edit(const std::string& why) {
  std::string line = why;
  if (before_open_) {
    line = session_path_ + ": " + why;  // the session that was opened
    scene_ = std::move(before_open_->scene);
    volumes_ = std::move(before_open_->volumes);
    session_path_ = std::move(before_open_->session_path);
    undo_ = std::move(before_open_->undo);
    selected_ = before_open_->selected;
    before_open_.reset();
  } else {
    undo_.revert(scene_);
  }
  if (selected_ >= int(scene_.closeups.size())) selected_ = -1;
  drag_ = Drag::None;
  playing_ = false;
  error_ = line;
  changed_ = true;
}

void Controller::adopt_layout(const ShownFrame& s) {
  if (s.frame->closeups.size() != scene_.closeups.size()) return;
  for (size_t i = 0; i < scene_.closeups.size(); ++i) {
    const Closeup& shown = s.frame->closeups[i];
    Closeup& c = scene_.closeups[i];
    c.center_px = shown.center_px;
    c.radius_px = shown.radius_px;
    c.size_px = shown.size_px;
    c.squeeze = shown.squeeze;
  }
}

Closeup* Controller::selected_closeup() {
  return selected_ >= 0 && size_t(selected_) < scene_.closeups.size() ? &scene_.closeups[size_t(selected_)] : nullptr;
}

std::optional<glm::dvec2> Controller::current_window(const VolumeStyle& style) const {
  if (style.window) return style.window;
  const Volume* v = volumes_.get(scene_, style.name);
  if (!v) return std::nullopt;
  return shown_volume(style, *v).window;
}

void Controller::handle(const InputEvent& e, const ShownFrame& s) {
  before_open_.reset();  // a session opened before this event has been rendered
  // While typing, the mouse edits nothing: the entry belongs to one closeup.
  const bool mouse = e.type == EventType::Press || e.type == EventType::Move || e.type == EventType::Release ||
                     e.type == EventType::DoubleClick || e.type == EventType::Scroll;
  if (entry_ != Entry::None && mouse) return;
  // The cine stops on any input but a hover, a wait or a view toggle; its
  // own key stops it and does nothing else.
  if (playing_ && e.type != EventType::Move && e.type != EventType::WaitFrames && e.type != EventType::Release &&
      !(e.type == EventType::Key && !e.mods.ctrl && (e.key == "h" || e.key == "F1" || e.key == "t" || e.key == "i"))) {
    stop_cine();
    if (e.type == EventType::Key && e.key == "Space" && !e.mods.ctrl) return;
  }
  // Any input but the wheel (or a hover) ends a run of wheel steps: its
  // frame refines them.
  if (e.type != EventType::Scroll && !(e.type == EventType::Move && drag_ == Drag::None)) rest();
  const int edited = twins_linked_ ? edited_closeup(e, s) : -1;
  const size_t closeups_before = scene_.closeups.size();
  dispatch(e, s);
  if (edited < 0 || scene_.closeups.size() != closeups_before) return;
  if (follow_twin(scene_, size_t(edited))) changed_ = true;
  // A twin set aside (one time point shown) follows as well.
  for (Closeup& c : aside_)
    if (!c.lesion.empty() && c.lesion == scene_.closeups[size_t(edited)].lesion)
      copy_view(scene_.closeups[size_t(edited)], c);
}

int Controller::edited_closeup(const InputEvent& e, const ShownFrame& s) const {
  switch (e.type) {
    case EventType::Move:
    case EventType::Release:
      return drag_ == Drag::RotateCloseup || drag_ == Drag::Pan || drag_ == Drag::MoveAnchor ? drag_closeup_ : -1;
    case EventType::Scroll:
    case EventType::DoubleClick:
      return e.mods.shift ? -1 : id_at(s, e.x, e.y);
    case EventType::Key: return e.mods.ctrl ? -1 : selected_;
    default: return -1;
  }
}

void Controller::toggle_link() {
  twins_linked_ = !twins_linked_;
  // Linking again: the twin takes the selected closeup's view.
  if (!twins_linked_ || selected_ < 0) return;
  Scene linked = scene_;
  if (!follow_twin(linked, size_t(selected_))) return;
  begin_edit();
  scene_ = std::move(linked);
}

Scene Controller::full_scene() const {
  Scene full = scene_;
  if (time_view_ == TimeView::Both) return full;
  full.overview.reference = both_reference_;
  for (const Closeup& c : aside_) {
    const size_t tp = closeup_timepoint(full, c);
    bool present = false;  // an undo past the toggle may have brought it back
    size_t twin = full.closeups.size();
    for (size_t i = 0; i < full.closeups.size(); ++i) {
      if (full.closeups[i].lesion != c.lesion) continue;
      if (closeup_timepoint(full, full.closeups[i]) == tp) present = true;
      else twin = i;
    }
    if (present) continue;
    // Beside its twin: the baseline before, the follow-up after.
    const size_t at = twin == full.closeups.size() ? twin : tp == 0 ? twin : twin + 1;
    full.closeups.insert(full.closeups.begin() + ptrdiff_t(at), c);
  }
  return full;
}

void Controller::show_both() {
  scene_ = full_scene();
  aside_.clear();
  time_view_ = TimeView::Both;
}

void Controller::cycle_time_view() {
  if (scene_.timepoints.size() < 2) {
    error_ = "f shows the baseline or the follow-up of a follow-up reading (closeup compare); this session holds one study";
    return;
  }
  const TimeView next = time_view_ == TimeView::Both       ? TimeView::Baseline
                        : time_view_ == TimeView::Baseline ? TimeView::FollowUp
                                                           : TimeView::Both;
  show_both();
  selected_ = -1;
  changed_ = true;
  if (next == TimeView::Both) return;
  time_view_ = next;
  both_reference_ = scene_.overview.reference;
  const size_t tp = next == TimeView::Baseline ? 0 : 1;
  std::vector<Closeup> shown;
  for (const Closeup& c : scene_.closeups)
    (c.lesion.empty() || closeup_timepoint(scene_, c) == tp ? shown : aside_).push_back(c);
  scene_.closeups = std::move(shown);
  // The overview of that time point: its volume of the reference's modality.
  const VolumeStyle* ref = find_volume(scene_, both_reference_);
  if (ref && ref->timepoint != tp)
    if (const std::string other = counterpart_volume(scene_, ref->name, tp); !other.empty())
      scene_.overview.reference = other;
}

void Controller::dispatch(const InputEvent& e, const ShownFrame& s) {
  switch (e.type) {
    case EventType::Press: press(e, s); break;
    case EventType::Move: move(e, s); break;
    case EventType::Release:
      if (drag_ != Drag::None && e.button == drag_button_) {
        move(e, s);
        // The end of a drag refines its preview frames.
        if (drag_edited_ || previewing()) changed_ = true;
        drag_ = Drag::None;
        layout_.reset();
      }
      break;
    case EventType::DoubleClick: double_click(e, s); break;
    case EventType::Scroll: scroll(e, s); break;
    case EventType::Key: key(e, s); break;
    case EventType::Text:
      if (entry_ != Entry::None) entry_text_ += e.text;
      break;
    case EventType::WaitFrames: break;
  }
}

void Controller::press(const InputEvent& e, const ShownFrame& s) {
  if (drag_ != Drag::None) return;  // a second button during a drag
  const glm::dvec2 p(e.x, e.y);
  press_px_ = last_px_ = p;
  drag_edited_ = false;
  drag_button_ = e.button;
  const int id = id_at(s, e.x, e.y);
  if (e.button == Button::Left && e.mods.ctrl) {
    // Window/level of the selected closeup's first volume, or of the overview.
    const Closeup* c = selected_closeup();
    window_volume_ = c && !c->volumes.empty() ? scene_index(scene_, c->volumes[0]) : -1;
    const VolumeStyle* style = window_volume_ >= 0 ? &scene_.volumes[size_t(window_volume_)]
                                                   : find_volume(scene_, scene_.overview.reference);
    std::optional<glm::dvec2> w = window_volume_ < 0 && scene_.overview.window ? scene_.overview.window
                                  : style ? current_window(*style) : std::nullopt;
    // The overview starts from the window it shows (its MIP's, for non-PET).
    if (window_volume_ < 0 && !scene_.overview.window && style && s.frame)
      if (const Volume* v = volumes_.get(scene_, style->name))
        w = overview_window(scene_, volumes_, shown_volume(*style, *v), s.frame->camera.forward);
    // A closeup that shows the volume with a window of its own edits that one.
    if (c && !c->volumes.empty() && c->display.count(c->volumes[0]) && c->display.at(c->volumes[0]).window)
      w = c->display.at(c->volumes[0]).window;
    if (!w) return;
    start_window_ = *w;
    drag_ = Drag::WindowLevel;
  } else if (e.button == Button::Left && id < 0 && anchor_at(s, p) >= 0) {
    // An anchor marker: dragging it moves that closeup's volume centre in
    // the overview's image plane, at the anchor's depth.
    drag_closeup_ = anchor_at(s, p);
    selected_ = drag_closeup_;
    anchor_camera_ = s.frame->camera;
    const glm::dvec3 a = scene_.closeups[size_t(drag_closeup_)].center_mm;
    anchor_depth_ = anchor_camera_.depth(a);
    anchor_grab_ = anchor_camera_.project(a) - p;
    drag_ = Drag::MoveAnchor;
  } else if (e.button == Button::Left) {
    selected_ = id;
    if (id >= 0) {
      drag_closeup_ = id;
      grab_offset_ = s.frame->closeups[size_t(id)].center_px.value_or(p) - p;
      drag_ = Drag::Move;
    } else {
      start_angles_ = {scene_.overview.azimuth_deg, scene_.overview.elevation_deg};
      drag_ = Drag::RotateOverview;
    }
  } else if (e.button == Button::Right && id >= 0 && s.frame->closeups[size_t(id)].kind == CloseupKind::Volume3D) {
    const Closeup& c = s.frame->closeups[size_t(id)];
    drag_closeup_ = id;
    rotate_center_ = c.center_px.value_or(p);
    rotate_radius_ = c.radius_px.value_or(1.0);
    drag_ = Drag::RotateCloseup;
  } else if (e.button == Button::Middle && id >= 0 && s.frame->closeups[size_t(id)].kind == CloseupKind::Volume3D) {
    const Closeup& c = s.frame->closeups[size_t(id)];
    const glm::dvec4& r = c.rotation;  // camera -> world
    const glm::dquat q(r.x, r.y, r.z, r.w);
    drag_closeup_ = id;
    pan_start_mm_ = c.center_mm;
    pan_right_ = q * glm::dvec3(1, 0, 0);
    pan_up_ = q * glm::dvec3(0, 1, 0);
    pan_mm_per_px_ = c.size_mm / (2.0 * std::max(1e-9, c.radius_px.value_or(1.0)));
    drag_ = Drag::Pan;
  }
}

int Controller::anchor_at(const ShownFrame& s, glm::dvec2 p) const {
  const std::vector<Closeup>& cs = s.frame->closeups;
  for (size_t i = cs.size(); i-- > 0;)
    if (glm::length(s.frame->camera.project(cs[i].center_mm) - p) <= kAnchorGrabPx) return int(i);
  return -1;
}

void Controller::start_move(const ShownFrame& s) {
  // The layout session starts from what is on screen: every closeup where it
  // is, at its size, so only the dragged one and those it pushes move.
  const Frame& f = *s.frame;
  const int W = scene_.image.width, H = scene_.image.height;
  layout_ = std::make_unique<layout::LayoutSession>(W, H, layout_params(scene_));
  const std::vector<uint8_t>& fg = s.renderer->foreground();
  if (fg.size() == size_t(W) * H)
    layout_->set_overview_hull(layout::convex_hull_of_mask(fg.data(), W, H, kForegroundThreshold));
  handles_.clear();
  for (size_t i = 0; i < f.closeups.size(); ++i)
    handles_.push_back(layout_->add(layout_item(f.closeups[i], f.camera, int(i), true)));
}

void Controller::move(const InputEvent& e, const ShownFrame& s) {
  const glm::dvec2 p(e.x, e.y);
  const glm::dvec2 last = std::exchange(last_px_, p);
  if (drag_ == Drag::None || p == last) return;
  if ((drag_ == Drag::Move || drag_ == Drag::MoveAnchor) && !drag_edited_ && glm::length(p - press_px_) < kClickSlopPx) {
    last_px_ = last;  // still a click: measure the slop from the press
    return;
  }
  if (!drag_edited_) {
    begin_edit();
    drag_edited_ = true;
    if (drag_ == Drag::Move || drag_ == Drag::MoveAnchor || drag_ == Drag::Pan || drag_ == Drag::RotateOverview)
      adopt_layout(s);
    // The closeup whose anchor is dragged stays where it is: the fan follows.
    if (drag_ == Drag::MoveAnchor) scene_.closeups[size_t(drag_closeup_)].pinned = true;
    if (drag_ == Drag::Move) start_move(s);
  }
  changed_ = true;
  const glm::dvec2 d = p - press_px_;
  switch (drag_) {
    case Drag::Move: {
      if (!layout_ || size_t(drag_closeup_) >= handles_.size()) return;
      layout_->move(handles_[size_t(drag_closeup_)], p + grab_offset_);
      const layout::Result& r = layout_->relayout();
      for (size_t i = 0; i < handles_.size() && i < scene_.closeups.size(); ++i) {
        const layout::Item& it = layout_->item(handles_[i]);
        for (const layout::Item& out : r.items)
          if (out.id == handles_[i]) {
            Closeup& c = scene_.closeups[i];
            c.center_px = out.center_px;
            if (c.kind == CloseupKind::Volume3D) c.radius_px = out.radius_px;
            else c.size_px = out.size_px;
            c.pinned = it.pinned;  // the dragged one stays where it was put
          }
      }
      break;
    }
    case Drag::MoveAnchor: {
      // The point of the cursor's ray at the anchor's depth.
      glm::dvec3 o, dir;
      const glm::dvec2 a = p + anchor_grab_;
      anchor_camera_.pixel_ray(a.x - 0.5, a.y - 0.5, o, dir);  // it takes pixel indices (centres at +0.5)
      const double along = glm::dot(dir, anchor_camera_.forward);
      if (std::abs(along) < 1e-12) return;
      const double t = (anchor_depth_ - anchor_camera_.depth(o)) / along;
      scene_.closeups[size_t(drag_closeup_)].center_mm = o + dir * t;
      break;
    }
    case Drag::Pan:
      // What was under the press follows the cursor: the volume centre
      // moves the other way in the closeup's image plane (screen y is down).
      scene_.closeups[size_t(drag_closeup_)].center_mm =
          pan_start_mm_ + (-pan_right_ * d.x + pan_up_ * d.y) * pan_mm_per_px_;
      break;
    case Drag::RotateOverview:
      // Dragging right turns the patient to the viewer's right; dragging
      // down looks at it more from above.
      scene_.overview.azimuth_deg = start_angles_.x - d.x * kOverviewDegPerPx;
      scene_.overview.elevation_deg = std::clamp(start_angles_.y + d.y * kOverviewDegPerPx, -89.0, 89.0);
      break;
    case Drag::RotateCloseup: {
      Closeup& c = scene_.closeups[size_t(drag_closeup_)];
      c.rotation = trackball_rotate(c.rotation, last, p, rotate_center_, rotate_radius_);
      break;
    }
    case Drag::WindowLevel: {
      // Horizontal: width (exponential, so it never reaches 0); vertical:
      // level, by half the starting width per 100 px, dragging up raises it.
      const double w0 = start_window_.y - start_window_.x, l0 = 0.5 * (start_window_.x + start_window_.y);
      const double w = w0 * std::exp(d.x * 0.01), l = l0 - d.y * w0 * 0.005;
      const glm::dvec2 win(l - 0.5 * w, l + 0.5 * w);
      Closeup* c = selected_ >= 0 && size_t(selected_) < scene_.closeups.size() ? &scene_.closeups[size_t(selected_)]
                                                                                 : nullptr;
      DisplayOverride* own = nullptr;
      if (c && window_volume_ >= 0) {
        const auto it = c->display.find(scene_.volumes[size_t(window_volume_)].name);
        if (it != c->display.end() && it->second.window) own = &it->second;
      }
      if (own) own->window = win;
      else if (window_volume_ >= 0) scene_.volumes[size_t(window_volume_)].window = win;
      else scene_.overview.window = win;
      break;
    }
    case Drag::None: break;
  }
}

void Controller::double_click(const InputEvent& e, const ShownFrame& s) {
  const int px = int(std::floor(e.x)), py = int(std::floor(e.y));
  const int id = id_at(s, e.x, e.y);
  if (id >= 0) {
    // Inside a 3D closeup: its volume domain moves to what the pixel shows
    // (and the anchor, its centre, with it).
    if (s.frame->closeups[size_t(id)].kind != CloseupKind::Volume3D) return;
    const glm::vec4 pos = s.renderer->closeup_at(px, py);
    if (!std::isfinite(pos.x)) return;  // the pixel shows nothing
    begin_edit();
    adopt_layout(s);
    scene_.closeups[size_t(id)].center_mm = glm::dvec3(pos.x, pos.y, pos.z);
    selected_ = id;
    return;
  }
  float value = 0;
  const glm::vec4 pos = s.renderer->overview_at(px, py, &value);
  if (!std::isfinite(pos.x) || !std::isfinite(value)) return;  // the ray missed
  begin_edit();
  adopt_layout(s);
  scene_.closeups.push_back(default_closeup(scene_, glm::dvec3(pos.x, pos.y, pos.z)));
  selected_ = int(scene_.closeups.size()) - 1;
}

void Controller::scroll(const InputEvent& e, const ShownFrame& s) {
  const int id = id_at(s, e.x, e.y);
  if (id < 0 || e.dy == 0) return;
  begin_edit();
  scrolling_ = true;
  Closeup& c = scene_.closeups[size_t(id)];
  if (e.mods.shift) {
    adopt_layout(s);
    c.importance = std::clamp(c.importance + kImportanceStep * e.dy, kImportanceStep, 1.0);
    c.radius_px.reset();  // the size follows the importance again
    c.size_px.reset();
  } else if (c.kind == CloseupKind::Volume3D) {
    c.size_mm = std::max(1.0, c.size_mm * std::pow(kMagnifyStep, e.dy));
  } else {
    // One voxel of the closeup's first volume per step (1 mm when unknown).
    const Volume* v = c.volumes.empty() ? nullptr : volumes_.get(scene_, c.volumes[0]);
    c.center_mm += c.normal * (e.dy * (v ? v->min_spacing() : 1.0));
  }
}

void Controller::key(const InputEvent& e, const ShownFrame& s) {
  if (entry_ != Entry::None) return entry_key(e);
  error_.clear();
  const std::string& k = e.key;
  if (e.mods.ctrl) return ctrl_key(k, s);
  if (k == "h" || k == "F1") {
    help_ = !help_;
    return;
  }
  if (k == "t") {
    stats_ = !stats_;
    return;
  }
  if (k == "i") {
    panel_ = !panel_;
    return;
  }
  if (k == "Space") return start_cine(s);
  if (k == "n" || k == "p") return step_candidate(k == "n" ? 1 : -1);
  if (k >= "1" && k <= "6" && k.size() == 1) {
    begin_edit();
    adopt_layout(s);
    scene_.overview.view = kViews[k[0] - '1'];
    scene_.overview.azimuth_deg = scene_.overview.elevation_deg = 0.0;
    return;
  }
  Closeup* c = selected_closeup();
  if (k == "l") {
    // The next LUT of the selected closeup's first volume (its own
    // display), or of the overview.
    begin_edit();
    if (c && !c->volumes.empty()) {
      const VolumeStyle* v = find_volume(scene_, c->volumes[0]);
      DisplayOverride& d = c->display[c->volumes[0]];
      d.lut = next_of(kLuts, d.lut ? *d.lut : v && v->lut ? *v->lut : Lut::Gray);
    } else {
      const VolumeStyle* v = find_volume(scene_, scene_.overview.reference);
      scene_.overview.lut = next_of(kLuts, scene_.overview.lut ? *scene_.overview.lut
                                           : v && v->lut                ? *v->lut
                                                                        : Lut::Gray);
    }
    return;
  }
  if (k == "j") return toggle_link();
  if (k == "f") return cycle_time_view();
  if (c) closeup_key(k, *c, s);
}

void Controller::closeup_key(const std::string& k, Closeup& cref, const ShownFrame& s) {
  Closeup* c = &cref;
  if (k == "y" || k == "x") {
    if (c->hotspot != HotspotReview::None) review_candidate(k == "y", s);
    return;
  }
  if (k == "Delete") {
    begin_edit();
    adopt_layout(s);
    scene_.closeups.erase(scene_.closeups.begin() + selected_);
    selected_ = -1;
  } else if (k == "Enter") {
    entry_ = Entry::Annotation;
    entry_target_ = selected_;
    entry_text_ = c->annotation;
  } else if (k == "s") {
    begin_edit();
    if (c->kind == CloseupKind::Volume3D) c->style3d = next_of(kStyles3D, c->style3d);
    else c->style2d = next_of(kStyles2D, c->style2d);
  } else if (k == "m") {
    // The next non-empty subset of the loaded volumes, in scene order.
    std::vector<size_t> loaded;
    for (size_t i = 0; i < scene_.volumes.size(); ++i)
      if (i < volumes_.by_index.size() && volumes_.by_index[i]) loaded.push_back(i);
    if (loaded.empty() || loaded.size() > 16) return;
    unsigned mask = 0;
    for (size_t b = 0; b < loaded.size(); ++b)
      for (const std::string& n : c->volumes)
        if (scene_.volumes[loaded[b]].name == n) mask |= 1u << b;
    const unsigned all = (1u << loaded.size()) - 1;
    mask = mask >= all ? 1 : mask + 1;
    begin_edit();
    c->volumes.clear();
    for (size_t b = 0; b < loaded.size(); ++b)
      if (mask & (1u << b)) c->volumes.push_back(scene_.volumes[loaded[b]].name);
  } else if (k == "k") {
    begin_edit();
    adopt_layout(s);
    c->radius_px.reset();  // the other shape: sized from its importance
    c->size_px.reset();
    if (c->kind == CloseupKind::Volume3D) {
      c->kind = CloseupKind::Slice2D;
      c->alignment = Alignment::Axial;
      c->normal = alignment_normal(Alignment::Axial);
    } else {
      c->kind = CloseupKind::Volume3D;
      if (c->rotation == glm::dvec4(1, 0, 0, 0)) c->rotation = overview_rotation(scene_.overview);
    }
  } else if ((k == "a" || k == "c" || k == "g") && c->kind == CloseupKind::Slice2D) {
    begin_edit();
    c->alignment = k == "a" ? Alignment::Axial : k == "c" ? Alignment::Coronal : Alignment::Sagittal;
    c->normal = alignment_normal(c->alignment);
  } else if ((k == "[" || k == "]") && c->kind == CloseupKind::Slice2D) {
    // Slab thickness, one voxel of the first volume (1 mm when unknown) a key.
    const Volume* v = c->volumes.empty() ? nullptr : volumes_.get(scene_, c->volumes[0]);
    const double step = v ? v->min_spacing() : 1.0;
    const double t = std::max(0.0, c->thickness_mm + (k == "]" ? step : -step));
    if (t == c->thickness_mm) return;
    begin_edit();
    c->thickness_mm = t < 0.5 * step ? 0.0 : t;
  } else if (k == "b" && c->kind == CloseupKind::Slice2D) {
    // The slab mode: slice, MIP, mean (a fused slice goes back to slice).
    begin_edit();
    c->style2d = next_of(kSlabModes, c->style2d);
  } else if (k == "Escape") {
    selected_ = -1;
  }
}

void Controller::step_candidate(int direction) {
  const int n = int(scene_.closeups.size());
  // From the selected one; with none, the first (n) or the last (p) comes first.
  const int start = selected_ >= 0 ? selected_ : direction > 0 ? n - 1 : 0;
  for (int k = 1; k <= n; ++k) {
    const int i = ((start + direction * k) % n + n) % n;
    if (scene_.closeups[size_t(i)].hotspot != HotspotReview::None) {
      selected_ = i;
      panel_ = true;
      return;
    }
  }
  error_ = "no hotspot candidates in this session (closeup hotspots ... --out SESSION.json proposes them)";
}

void Controller::review_candidate(bool accept, const ShownFrame& s) {
  begin_edit();
  if (accept) {
    selected_closeup()->hotspot = HotspotReview::Accepted;
  } else {
    // Rejected: out of the frame and the session; undo brings it back.
    adopt_layout(s);
    scene_.closeups.erase(scene_.closeups.begin() + selected_);
    --selected_;  // the next one is now at the same index
  }
  // On to the next candidate not yet accepted, if any.
  const int n = int(scene_.closeups.size());
  for (int k = 1; k <= n; ++k) {
    const int i = (selected_ + k + n) % n;
    if (scene_.closeups[size_t(i)].hotspot == HotspotReview::Candidate) {
      selected_ = i;
      return;
    }
  }
  if (!accept) selected_ = -1;
}

void Controller::start_cine(const ShownFrame& s) {
  begin_edit();  // one undo entry for the whole play
  adopt_layout(s);
  cine_start_ = scene_;
  cine_turn_deg_ = 0.0;
  playing_ = true;
}

void Controller::stop_cine() {
  playing_ = false;
  changed_ = true;  // the full frame, laid out on the full overview
}

void Controller::cine_tick(const ShownFrame& s) {
  if (!playing_) return;
  cine_turn_deg_ += kCineStepDeg;
  scene_ = cine_scene(cine_start_, s.frame->closeups, cine_turn_deg_);
  changed_ = true;
}

void Controller::ctrl_key(const std::string& k, const ShownFrame& s) {
  Closeup* c = selected_closeup();
  if (k == "z") {
    if (undo_.undo(scene_)) changed_ = true;
  } else if (k == "y") {
    if (undo_.redo(scene_)) changed_ = true;
  } else if (k == "s") {
    save();
  } else if (k == "o") {
    entry_ = Entry::OpenPath;
    entry_text_.clear();
  } else if (k == "c" && c && c->kind == CloseupKind::Volume3D) {
    clipboard_rotation_ = c->rotation;
  } else if (k == "v" && c && c->kind == CloseupKind::Volume3D && clipboard_rotation_) {
    begin_edit();
    selected_closeup()->rotation = *clipboard_rotation_;
  }
  if (selected_ >= int(scene_.closeups.size())) selected_ = -1;  // undone away
}

void Controller::entry_key(const InputEvent& e) {
  if (e.key == "Backspace") {
    pop_utf8(entry_text_);
  } else if (e.key == "Escape") {
    entry_ = Entry::None;
  } else if (e.key == "Enter") {
    const Entry done = std::exchange(entry_, Entry::None);
    if (done == Entry::OpenPath) {
      open_session(entry_text_);
    } else if (entry_target_ >= 0 && size_t(entry_target_) < scene_.closeups.size() &&
               scene_.closeups[size_t(entry_target_)].annotation != entry_text_) {
      begin_edit();
      scene_.closeups[size_t(entry_target_)].annotation = entry_text_;
    }
  }
}

void Controller::open_session(const std::string& path) {
  // Loaded completely before anything is replaced: a bad file keeps the
  // current scene and shows one error line.
  try {
    Scene s = load_session(path);
    SceneVolumes v = load_scene_volumes(s);
    show_both();
    before_open_ = std::make_unique<BeforeOpen>(
        BeforeOpen{std::move(scene_), std::move(volumes_), session_path_, undo_, selected_});
    scene_ = std::move(s);
    volumes_ = std::move(v);
    session_path_ = path;
    undo_.clear();
    selected_ = -1;
    error_.clear();
    changed_ = true;
  } catch (const Error& err) {
    error_ = err.what();
  }
}

void Controller::save() {
  try {
    save_session(full_scene(), session_path_);
    std::printf("wrote %s\n", session_path_.c_str());
    std::fflush(stdout);
  } catch (const Error& err) {
    error_ = err.what();
  }
}

}  // namespace closeup::ui
