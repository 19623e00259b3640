// The viewer's controller (paper 3.3 interaction, 6 interactive report):
// turns input events into edits of the scene. Plain C++: no GLFW or GL in
// its interface, so tests drive it with events and a real rendered frame.
//
// What it reads of the shown frame: the closeup-ID buffer (picking), the
// laid-out closeups (where each is on screen), the overview camera
// (anchors' projections), the world position of the max sample under the
// cursor (double-click on the overview) or of a 3D closeup's first visible
// sample (double-click inside it), both computed for that one pixel, and the
// overview foreground (the hull the layout keeps closeups out of).
//
// Coherence: an edit that changes the layout (add, delete, move,
// importance, overview camera) first copies the screen domains that are on
// screen into the scene, so the next layout starts from them and the other
// closeups move only a little (layout/layout_session.h does the same).
// Every edit pushes the scene before it onto the undo stack (one entry per
// drag), so undo restores the scene exactly.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "host/frame/frame.h"
#include "host/frame/scene_volumes.h"
#include "host/gpu/overview_pass.h"
#include "host/scene/scene.h"
#include "layout/layout_session.h"
#include "ui/input_event.h"
#include "ui/undo_stack.h"

namespace closeup::ui {

// The frame on screen and the renderer that made it (both must be set): the
// renderer answers picking for one pixel (overview_at, closeup_at) and
// holds the overview foreground.
struct ShownFrame {
  const Frame* frame = nullptr;
  FrameRenderer* renderer = nullptr;
};

// What the keyboard is typing into.
enum class Entry { None, Annotation, OpenPath };

// How long the wheel must rest before its preview frames are refined.
constexpr double kRestMs = 120.0;

class Controller {
 public:
  // `session_path`: where Ctrl+S saves (and what Ctrl+O replaces).
  Controller(Scene scene, SceneVolumes volumes, std::string session_path);

  void handle(const InputEvent& e, const ShownFrame& shown);

  const Scene& scene() const { return scene_; }
  const SceneVolumes& volumes() const { return volumes_; }
  // True once after every change of the scene: render it.
  bool take_changed();
  // The renderer refused the edited scene (Error `why`): back to the scene
  // before the edit (before the session opened, when that was the edit:
  // its volumes, path and undo history too), with `why` as the error line.
  void refuse_last_edit(const std::string& why);

  int selected() const { return selected_; }       // closeup index, -1 = none
  bool help_visible() const { return help_; }
  bool stats_visible() const { return stats_; }  // frame time and what was re-rendered (key t)
  // The selected closeup's parameters and a ring round it (key i; n / p
  // open it, so that the candidate stepped to is seen).
  bool panel_visible() const { return panel_; }
  Entry entry() const { return entry_; }
  const std::string& entry_text() const { return entry_text_; }
  // The last error (one line, shown in the overlay); empty when none.
  const std::string& error() const { return error_; }
  const std::string& session_path() const { return session_path_; }
  const UndoStack& undo_stack() const { return undo_; }
  // The overview is being rotated by a drag: render previews (reduced
  // resolution, closeups kept) until the drag ends, which renders in full.
  // The cine (Space) previews too, laid out each frame so the closeups glide.
  bool previewing() const { return (drag_ == Drag::RotateOverview && drag_edited_) || playing_; }
  // While a drag edits or wheel steps follow one another, the closeups an
  // edit changes are cast as previews (FrameOptions::preview_closeups,
  // every second pixel per axis); once the input rests (the drag's
  // release, any other input, or rest() after a pause of the wheel) the
  // next frame refines them to full quality.
  bool previewing_closeups() const { return (drag_ != Drag::None && drag_edited_) || scrolling_ || previewing(); }
  // Wheel steps were shown as previews: their refine waits for rest().
  bool refine_pending() const { return scrolling_; }
  // The input has rested (no event for kRestMs): the next frame refines.
  void rest();
  // How the shown frame is to be rendered now (previews, see above).
  FrameOptions frame_options() const;

  // The cine play toggle (Space, host/frame/cine.h): while it plays, each
  // tick turns the overview one cine step about the long axis from the
  // frame on screen; a key or any edit stops it (the full frame follows).
  // The play is one undo entry.
  bool playing() const { return playing_; }

  // Follow-up reading (host/scene/twins.h): while linked (key j toggles),
  // rotating, magnifying, panning or scrolling a closeup moves its twin.
  bool twins_linked() const { return twins_linked_; }
  // Which time points are shown (key f: both, the baseline, the follow-up,
  // both again): one alone shows its own PET as the overview and only its
  // own lesion closeups (those of the other time point wait aside; saving
  // writes them all).
  enum class TimeView { Both, Baseline, FollowUp };
  TimeView time_view() const { return time_view_; }
  // The whole scene, the closeups set aside included: what Ctrl+S saves.
  Scene full_scene() const;
  void cine_tick(const ShownFrame& shown);

 private:
  enum class Drag { None, Move, MoveAnchor, Pan, RotateOverview, RotateCloseup, WindowLevel };

  void dispatch(const InputEvent& e, const ShownFrame& s);
  void press(const InputEvent& e, const ShownFrame& s);
  void move(const InputEvent& e, const ShownFrame& s);
  void double_click(const InputEvent& e, const ShownFrame& s);
  void scroll(const InputEvent& e, const ShownFrame& s);
  void key(const InputEvent& e, const ShownFrame& s);
  void entry_key(const InputEvent& e);
  // The keys that edit the selected closeup `c`.
  void closeup_key(const std::string& k, Closeup& c, const ShownFrame& s);
  void ctrl_key(const std::string& k, const ShownFrame& s);
  // The closeup event e edits (a drag's, the one under the wheel or the
  // double-click, the selected one for keys), or -1.
  int edited_closeup(const InputEvent& e, const ShownFrame& s) const;
  void toggle_link();
  void cycle_time_view();
  // Back to both time points: the closeups set aside return.
  void show_both();

  // Pushes the scene onto the undo stack; the caller then edits it.
  void begin_edit();
  // Copies the shown frame's screen domains into the scene (see above).
  void adopt_layout(const ShownFrame& s);
  Closeup* selected_closeup();
  // The window a volume is shown with now: its own, else the data's.
  std::optional<glm::dvec2> current_window(const VolumeStyle& style) const;
  void start_move(const ShownFrame& s);
  // The closeup whose anchor marker is under window pixel p (the topmost,
  // the last drawn), or -1.
  int anchor_at(const ShownFrame& s, glm::dvec2 p) const;
  // n / p: the next / previous hotspot closeup after the selected one.
  void step_candidate(int direction);
  // Accept (y) or reject (x) the selected hotspot closeup, then go on to
  // the next one still a candidate.
  void review_candidate(bool accept, const ShownFrame& s);
  void start_cine(const ShownFrame& s);
  void stop_cine();
  void open_session(const std::string& path);
  void save();

  Scene scene_;
  SceneVolumes volumes_;
  std::string session_path_;
  UndoStack undo_;
  bool changed_ = false;
  int selected_ = -1;
  bool help_ = false;
  bool stats_ = false;
  bool panel_ = false;
  bool playing_ = false;
  bool twins_linked_ = true;
  TimeView time_view_ = TimeView::Both;
  std::vector<Closeup> aside_;      // the other time point's closeups, while one is shown
  std::string both_reference_;      // the overview's reference while both are shown
  bool scrolling_ = false;  // wheel steps shown as previews, not yet refined
  Scene cine_start_;         // the scene when play started: each frame turns from it
  double cine_turn_deg_ = 0;
  Entry entry_ = Entry::None;
  std::string entry_text_;
  int entry_target_ = -1;
  std::string error_;
  std::optional<glm::dvec4> clipboard_rotation_;
  // What Ctrl+O replaced, until the opened scene has been rendered (the
  // next event): a session the renderer refuses gives it all back.
  struct BeforeOpen {
    Scene scene;
    SceneVolumes volumes;
    std::string session_path;
    UndoStack undo;
    int selected = -1;
  };
  std::unique_ptr<BeforeOpen> before_open_;

  // The drag in progress.
  Drag drag_ = Drag::None;
  Button drag_button_ = Button::Left;
  glm::dvec2 press_px_{0.0}, last_px_{0.0};
  bool drag_edited_ = false;       // the drag has pushed its undo entry
  int drag_closeup_ = -1;
  glm::dvec2 grab_offset_{0.0};    // closeup centre - cursor at the press
  glm::dvec2 start_angles_{0.0};   // azimuth, elevation at the press
  glm::dvec2 start_window_{0.0};
  int window_volume_ = -1;         // scene volume whose window the drag sets; -1 = the overview's
  glm::dvec2 rotate_center_{0.0};  // the 3D closeup's circle on screen
  // Anchor drag: the overview camera at the press, the anchor's depth along
  // its forward and its projection minus the cursor (no jump at the press).
  OverviewCamera anchor_camera_;
  double anchor_depth_ = 0.0;
  glm::dvec2 anchor_grab_{0.0};
  // Pan: the volume centre at the press, the closeup's camera axes and its
  // mm per screen pixel (size_mm / (2 radius_px)) at the press.
  glm::dvec3 pan_start_mm_{0.0}, pan_right_{1, 0, 0}, pan_up_{0, 1, 0};
  double pan_mm_per_px_ = 1.0;
  double rotate_radius_ = 1.0;
  std::unique_ptr<layout::LayoutSession> layout_;
  std::vector<layout::LayoutSession::Handle> handles_;  // per scene closeup
};

// The closeup a double-click adds for the overview's reference modality
// (PET: a 3D MIP, CT: a 3D DVR, MR and others: a 2D axial slice), anchored
// at `anchor_mm`, with the overview's orientation.
Closeup default_closeup(const Scene& scene, const glm::dvec3& anchor_mm);

}  // namespace closeup::ui
