// The viewer's controller driven by input events on real frames (phantom at
// 1/4 scale, 256x192, kernels on the test device): what each interaction
// does to the scene, checked against the frame's own outputs and the
// phantom's known lesions.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <string>
#include <unistd.h>

#include <glm/gtc/quaternion.hpp>

#include "host/core/error.h"
#include "host/frame/cine.h"
#include "host/frame/decoration_style.h"
#include "host/frame/frame.h"
#include "host/frame/layout_pass.h"
#include "host/phantom/demo_scene.h"
#include "host/phantom/phantom.h"
#include "host/scene/session.h"
#include "host/scene/twins.h"
#include "layout/geometry.h"
#include "tests/closeup_tiles.h"
#include "tests/test_device.h"
#include "ui/closeup_panel.h"
#include "ui/controller.h"
#include "ui/help_overlay.h"
#include "ui/stats_overlay.h"
#include "ui/replay.h"
#include "ui/trackball.h"

namespace closeup::ui {
namespace {

namespace fs = std::filesystem;

// The phantom and its files, made once (the session test needs real files).
struct World {
  Phantom ph = make_phantom(0.25);
  fs::path dir;
  PhantomFiles files;
  World() {
    dir = fs::temp_directory_path() / ("viewer_controller_test_" + std::to_string(::getpid()));
    files = write_phantom_files(ph, (dir / "data").string(), false);
  }
  ~World() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  Scene scene() const {
    Scene s = figure1_scene(ph, files);
    s.image = {256, 192};
    return s;
  }
  SceneVolumes volumes() const {
    SceneVolumes v;
    v.by_index.resize(3);
    v.by_index[0] = std::make_unique<Volume>(ph.ct);
    v.by_index[1] = std::make_unique<Volume>(ph.pet);
    v.by_index[2] = std::make_unique<Volume>(ph.mr);
    return v;
  }
  const Lesion& lesion(const std::string& name) const {
    for (const Lesion& l : ph.lesions)
      if (l.name == name) return l;
    throw Error("no lesion " + name);
  }
};

World& world() {
  static World w;
  return w;
}

// A controller and a renderer, as the window has them: every event sees the
// frame of the scene before it, and a changed scene is rendered at once.
struct Viewer {
  FrameRenderer fr;
  Controller c;
  Frame f;
  explicit Viewer(Scene s, std::string session = "unused.json")
      : fr(test_context()), c(std::move(s), world().volumes(), std::move(session)) {
    render();
  }
  Viewer(Scene s, SceneVolumes vols) : fr(test_context()), c(std::move(s), std::move(vols), "unused.json") { render(); }
  // As the window does: previews while the overview is dragged round.
  void render() { fr.render_into(f, c.scene(), c.volumes(), c.frame_options()); }
  // One frame of a playing cine, as the window's loop does.
  void tick() {
    c.cine_tick(shown());
    if (c.take_changed()) render();
  }
  ShownFrame shown() { return {&f, &fr}; }
  // A scene the renderer refuses is taken back, as the window does.
  void send(const InputEvent& e) {
    c.handle(e, shown());
    if (!c.take_changed()) return;
    try {
      render();
    } catch (const Error& err) {
      c.refuse_last_edit(err.what());
      c.take_changed();
      render();
    }
  }
  std::string json() const { return session_to_json(c.scene(), ""); }
  int id_at(glm::dvec2 p) const { return f.ids[size_t(p.y) * f.camera.width + size_t(p.x)]; }
  glm::dvec2 center(int i) const { return *f.closeups[size_t(i)].center_px; }

  void press(glm::dvec2 p, Button b = Button::Left, Mods m = {}) { send(mouse(EventType::Press, p, b, m)); }
  void move(glm::dvec2 p) { send(mouse(EventType::Move, p, Button::Left, {})); }
  void release(glm::dvec2 p, Button b = Button::Left) { send(mouse(EventType::Release, p, b, {})); }
  void click(glm::dvec2 p) {
    press(p);
    release(p);
  }
  void double_click(glm::dvec2 p) { send(mouse(EventType::DoubleClick, p, Button::Left, {})); }
  void scroll(glm::dvec2 p, double dy, bool shift = false) {
    InputEvent e = mouse(EventType::Scroll, p, Button::Left, {});
    e.dy = dy;
    e.mods.shift = shift;
    send(e);
  }
  void key(const std::string& k, bool ctrl = false) {
    InputEvent e;
    e.type = EventType::Key;
    e.key = k;
    e.mods.ctrl = ctrl;
    send(e);
  }
  void text(const std::string& t) {
    InputEvent e;
    e.type = EventType::Text;
    e.text = t;
    send(e);
  }
  static InputEvent mouse(EventType t, glm::dvec2 p, Button b, Mods m) {
    InputEvent e;
    e.type = t;
    e.x = p.x;
    e.y = p.y;
    e.button = b;
    e.mods = m;
    return e;
  }
};

double quat_norm(const glm::dvec4& q) { return std::sqrt(glm::dot(q, q)); }

// Double-click on the throat lesion's projection: the new closeup's centre is
// the overview's max-sample position at that pixel, which lies in the hot
// sphere (the MIP's max along a ray through the lesion centre).
TEST(ViewerController, DoubleClickOnHotSpotAddsCloseupAtTheMaxPosition) {
  Scene s = world().scene();
  s.closeups.clear();
  Viewer v(s);
  const Lesion& l = world().lesion("throat");
  const glm::dvec2 p = glm::floor(v.f.camera.project(l.center_mm)) + 0.5;
  ASSERT_EQ(v.id_at(p), -1);
  // The viewer's frames take the colour-only overview path, so the
  // double-click computes its pixel on demand; a renderer that reads the
  // raw outputs says what it must find.
  FrameRenderer raw(test_context());
  FrameOptions fo;
  fo.read_overview = true;
  raw.render(s, world().volumes(), fo);
  const OverviewImage& o = raw.overview();
  const glm::vec4 max_pos = o.position[size_t(p.y) * o.width + size_t(p.x)];
  ASSERT_TRUE(std::isfinite(max_pos.x));
  v.double_click(p);
  ASSERT_EQ(v.c.scene().closeups.size(), 1u);
  const Closeup& c = v.c.scene().closeups[0];
  EXPECT_NEAR(glm::length(c.center_mm - glm::dvec3(max_pos.x, max_pos.y, max_pos.z)), 0.0, 1e-4);  // mm
  EXPECT_LT(glm::length(c.center_mm - l.center_mm), l.radius_mm + 8.0);
  EXPECT_EQ(c.kind, CloseupKind::Volume3D);  // the PET reference: a 3D MIP of the PET
  EXPECT_EQ(c.style3d, Style3D::Mip);
  EXPECT_EQ(c.volumes, std::vector<std::string>{"PET"});
  EXPECT_EQ(v.c.selected(), 0);
  // It is on screen: the ID buffer shows it somewhere.
  EXPECT_NE(std::count(v.f.ids.begin(), v.f.ids.end(), 0), 0);

  // Where the ray misses the volume nothing is added.
  ASSERT_FALSE(std::isfinite(o.value[0]));
  v.double_click({0.5, 0.5});
  EXPECT_EQ(v.c.scene().closeups.size(), 1u);
}

// Double-click inside a 3D MIP closeup (the PET bladder closeup, off its
// centre): its volume domain moves to the max sample of that pixel's ray,
// checked against the ray and the max of the PET along it, both computed
// here in double precision from docs/design.md's 3D closeup ray.
TEST(ViewerController, DoubleClickInside3DCloseupRecentresItsVolumeDomain) {
  Viewer v(world().scene());
  const int b = 6;  // the demo scene's PET MIP closeup
  const Closeup before = v.f.closeups[size_t(b)];
  ASSERT_EQ(before.kind, CloseupKind::Volume3D);
  ASSERT_EQ(before.style3d, Style3D::Mip);
  ASSERT_EQ(before.volumes, std::vector<std::string>{"PET"});
  // Left of the centre, a ray through the bladder: the closeup is centred on
  // the spot, and the anterior view shows the patient's right (+x, the
  // bladder's side of the spot) on the image's left.
  const glm::dvec2 p = glm::floor(*before.center_px + glm::dvec2(-0.4, -0.1) * *before.radius_px) + 0.5;
  ASSERT_EQ(v.id_at(p), b);
  v.double_click(p);
  const glm::dvec3 got = v.c.scene().closeups[size_t(b)].center_mm;
  ASSERT_NE(got, before.center_mm);
  EXPECT_EQ(v.c.selected(), b);

  // The pixel's ray: o = c + right dx k + up dy k along forward, q mapping
  // camera (+X right, +Y up, -Z forward) to world, k = d / (2 r).
  const glm::dquat q(before.rotation.x, before.rotation.y, before.rotation.z, before.rotation.w);
  const glm::dvec3 right = q * glm::dvec3(1, 0, 0), up = q * glm::dvec3(0, 1, 0), fwd = q * glm::dvec3(0, 0, -1);
  const double k = before.size_mm / (2.0 * *before.radius_px);
  const double dx = p.x - before.center_px->x, dy = before.center_px->y - p.y;
  const glm::dvec3 o = before.center_mm + right * (dx * k) + up * (dy * k);
  const glm::dvec3 rel = got - o;
  EXPECT_LT(glm::length(rel - fwd * glm::dot(rel, fwd)), 1e-3);  // mm off the ray
  // The max of the trilinear interpolant along the ray within the sphere (a
  // MIP closeup shows it, and picking reports where it lies): sampled 64
  // times finer than the march's step, which misses the true max by far less
  // than the tolerance.
  const Volume& pet = *world().volumes().by_index[1];
  const glm::dmat4 w2v = pet.world_to_voxel();
  auto value = [&](glm::dvec3 w) { return pet.sample_index(glm::dvec3(w2v * glm::dvec4(w, 1.0))); };
  const double R = 0.5 * before.size_mm, half = std::sqrt(std::max(0.0, R * R - (dx * dx + dy * dy) * k * k));
  const double dt = v.c.scene().overview.step * pet.min_spacing() / 64.0;
  double best = -1e300;
  for (int j = int(std::ceil(-half / dt)); j <= int(std::floor(half / dt)); ++j) best = std::max(best, value(o + fwd * (j * dt)));
  const double range = pet.max_value() - pet.min_value();
  EXPECT_NEAR(value(got), best, 5e-4 * range);
  EXPECT_GT(best, pet.min_value() + 0.05 * range);  // the ray meets the bladder's uptake
}

// Left-drag on the background rotates the overview: while it lasts, each
// frame casts the overview at the reduced resolution and neither lays out
// nor re-casts the closeups (they stay where they are); the release renders
// one full frame, laid out again.
TEST(ViewerController, OverviewDragPreviewsThenRefines) {
  Viewer v(world().scene());
  glm::dvec2 bg(4.5, 4.5);
  ASSERT_EQ(v.id_at(bg), -1);
  const PassRuns r0 = v.fr.runs();
  const std::vector<Closeup> laid = v.f.closeups;
  v.press(bg);
  for (int i = 1; i <= 3; ++i) {
    v.move(bg + glm::dvec2(8.0 * i, 2.0 * i));
    EXPECT_TRUE(v.c.previewing());
    EXPECT_TRUE(v.f.stats.overview_cast);
    EXPECT_EQ(v.f.stats.overview_shift, kPreviewShift);
    for (size_t j = 0; j < laid.size(); ++j) EXPECT_EQ(v.f.closeups[j].center_px, laid[j].center_px);
  }
  EXPECT_EQ(v.fr.runs().overview, r0.overview + 3);
  EXPECT_EQ(v.fr.runs().layout, r0.layout);
  EXPECT_EQ(v.fr.runs().closeups, r0.closeups);
  EXPECT_GT(v.fr.runs().decorations, r0.decorations);  // the fans follow the anchors
  v.release(bg + glm::dvec2(24, 6));
  EXPECT_FALSE(v.c.previewing());
  EXPECT_TRUE(v.f.stats.overview_cast);
  EXPECT_EQ(v.f.stats.overview_shift, 0);
  EXPECT_EQ(v.fr.runs().layout, r0.layout + 1);
  EXPECT_NE(v.c.scene().overview.azimuth_deg, world().scene().overview.azimuth_deg);
  // The refined frame is the frame of the scene, as a fresh renderer makes it.
  FrameRenderer fresh(test_context());
  EXPECT_EQ(fresh.render(v.c.scene(), v.c.volumes()).rgba, v.f.rgba);
}

// Dragging the throat closeup onto the chest closeup: every frame on the way
// is free of overlaps, the dragged one ends where it was put, pinned.
TEST(ViewerController, DraggingACloseupNeverProducesOverlaps) {
  Viewer v(world().scene());
  const glm::dvec2 from = v.center(0), to = v.center(1);
  ASSERT_EQ(v.id_at(from), 0);
  v.press(from);
  const int steps = 16;
  for (int k = 1; k <= steps; ++k) {
    v.move(from + (to - from) * (double(k) / steps));
    // Where the drag's layout put them; the frame shows each there, give or
    // take its own layout pass and the snap to the nearest whole pixel (a
    // closeup's image is cached by content, frame.h).
    const auto& cs = v.c.scene().closeups;
    ASSERT_EQ(cs.size(), v.f.closeups.size());
    for (size_t i = 0; i < cs.size(); ++i) {
      const glm::dvec2 d = glm::abs(*v.f.closeups[i].center_px - *cs[i].center_px);
      EXPECT_LE(std::max(d.x, d.y), 1.0) << "step " << k << ": closeup " << i;
    }
    for (size_t i = 0; i < cs.size(); ++i)
      for (size_t j = i + 1; j < cs.size(); ++j)
        EXPECT_LT(layout::overlap_area(screen_domain(cs[i]), screen_domain(cs[j])), 0.5)
            << "step " << k << ": closeups " << i << " and " << j;
  }
  v.release(to);
  EXPECT_TRUE(v.c.scene().closeups[0].pinned);
  EXPECT_LT(glm::length(v.center(0) - to), 0.25 * glm::length(to - from));
  EXPECT_GT(glm::length(v.center(1) - to), 1.0);  // the chest closeup made way
}

// 10^6 small trackball steps (a wandering drag) stay a unit quaternion.
TEST(ViewerController, MillionTrackballStepsStayUnit) {
  glm::dvec4 q = overview_rotation(OverviewSettings{});
  const glm::dvec4 q0 = q;
  const glm::dvec2 c(100, 80);
  glm::dvec2 p = c + glm::dvec2(10, 5);
  for (int i = 0; i < 1000000; ++i) {
    const double a = 1e-4 * i;
    const glm::dvec2 next = c + glm::dvec2(30 * std::cos(a), 20 * std::sin(1.7 * a));
    q = trackball_rotate(q, p, next, c, 40.0);
    p = next;
  }
  EXPECT_NEAR(quat_norm(q), 1.0, 1e-9);
  EXPECT_LT(std::abs(glm::dot(q, q0)), 0.999);  // it did turn
}

// One trackball step: dragging right across the centre turns the content
// about camera +Y, the camera about -Y, by the angle between the sphere points.
TEST(ViewerController, TrackballStepTurnsTheCameraAgainstTheDrag) {
  const glm::dvec2 c(50, 50);
  const glm::dvec4 q = trackball_rotate({1, 0, 0, 0}, c, c + glm::dvec2(10, 0), c, 40);
  const double angle = std::asin(10.0 / 40.0);  // sphere point (0.25, 0, sqrt(1 - 0.0625))
  EXPECT_NEAR(q.x, std::cos(angle / 2), 1e-12);
  EXPECT_NEAR(q.z, -std::sin(angle / 2), 1e-12);
  EXPECT_NEAR(q.y, 0.0, 1e-12);
  EXPECT_NEAR(q.w, 0.0, 1e-12);
}

// Right-drag rotates one 3D closeup; Ctrl+C on it, Ctrl+V on another makes
// their rotations equal.
TEST(ViewerController, RotationTransferMakesRotationsEqual) {
  Viewer v(world().scene());
  const glm::dvec2 c0 = v.center(0), c3 = v.center(3);
  ASSERT_EQ(v.id_at(c0), 0);
  ASSERT_EQ(v.id_at(c3), 3);
  const glm::dvec4 before0 = v.c.scene().closeups[0].rotation, before3 = v.c.scene().closeups[3].rotation;
  v.press(c0, Button::Right);
  for (int k = 1; k <= 4; ++k) v.move(c0 + glm::dvec2(3.0 * k, 2.0 * k));
  v.release(c0 + glm::dvec2(12, 8), Button::Right);
  const glm::dvec4 r0 = v.c.scene().closeups[0].rotation;
  EXPECT_LT(std::abs(glm::dot(r0, before0)), 1.0 - 1e-6);
  EXPECT_NEAR(quat_norm(r0), 1.0, 1e-12);
  EXPECT_EQ(v.c.scene().closeups[3].rotation, before3);
  v.click(v.center(0));
  v.key("c", true);
  v.click(v.center(3));
  ASSERT_EQ(v.c.selected(), 3);
  v.key("v", true);
  EXPECT_EQ(v.c.scene().closeups[3].rotation, r0);
  EXPECT_NE(v.c.scene().closeups[3].rotation, before3);
}

// A follow-up reading on the phantom: the follow-up PET is the baseline's
// PET lying 6 mm further left (its registration moves it back), each
// baseline closeup of the PET with its twin on it.
struct FollowUpViewer {
  Scene scene;
  SceneVolumes vols;
  FollowUpViewer() {
    scene = world().scene();
    FollowUpStudy fu;
    VolumeStyle pet = *find_volume(scene, "PET");
    pet.name = "FU_PET";
    fu.volumes = {pet};
    add_follow_up(scene, fu);
    add_twins(scene);
    vols = world().volumes();
    auto moved = std::make_unique<Volume>(world().ph.pet);
    moved->index_to_world[3] += glm::dvec4(6, 0, 0, 0);
    moved->registration = glm::dmat4(1.0);
    moved->registration[3] = glm::dvec4(-6, 0, 0, 1);
    vols.by_index.push_back(std::move(moved));
  }
};

// Rotating a 3D closeup turns its twin with it and re-casts the two of them
// only; unlinked (j), the twin stays.
TEST(ViewerController, LinkedRotationReCastsExactlyTheTwoTwins) {
  FollowUpViewer fu;
  int a = -1, b = -1;
  for (size_t i = 0; i < fu.scene.closeups.size() && a < 0; ++i)
    if (fu.scene.closeups[i].kind == CloseupKind::Volume3D && find_twin(fu.scene, i) >= 0 &&
        closeup_timepoint(fu.scene, fu.scene.closeups[i]) == 0) {
      a = int(i);
      b = find_twin(fu.scene, i);
    }
  ASSERT_GE(a, 0) << "the phantom scene has a 3D PET closeup";
  Viewer v(fu.scene, std::move(fu.vols));
  ASSERT_TRUE(v.c.twins_linked());
  const std::vector<Closeup> before = v.f.closeups;
  const glm::dvec2 ca = v.center(a);
  ASSERT_EQ(v.id_at(ca), a);
  const PassRuns r0 = v.fr.runs();
  v.press(ca, Button::Right);
  for (int k = 1; k <= 4; ++k) v.move(ca + glm::dvec2(3.0 * k, 2.0 * k));
  v.release(ca + glm::dvec2(12, 8), Button::Right);
  v.c.rest();
  if (v.c.take_changed()) v.render();
  const Scene& s = v.c.scene();
  EXPECT_NE(s.closeups[size_t(a)].rotation, before[size_t(a)].rotation);
  EXPECT_EQ(s.closeups[size_t(b)].rotation, s.closeups[size_t(a)].rotation);
  for (size_t i = 0; i < s.closeups.size(); ++i)
    if (int(i) != a && int(i) != b) {
      EXPECT_EQ(s.closeups[i].rotation, before[i].rotation) << i;
    }
  // No layout change: every closeup kept its screen domain, and the tiles
  // cast are those of the two twins, more than one of them covers.
  for (size_t i = 0; i < s.closeups.size(); ++i) EXPECT_EQ(*v.f.closeups[i].center_px, *before[i].center_px) << i;
  const size_t two = tiles_of({v.f.closeups[size_t(a)], v.f.closeups[size_t(b)]}, 256, 192);
  EXPECT_LE(v.fr.runs().closeup_tiles - r0.closeup_tiles, 6 * two) << "the drag's frames and the refine";
  EXPECT_LE(v.f.stats.closeup_tiles, two);
  EXPECT_GT(v.f.stats.closeup_tiles, std::max(tiles_of({v.f.closeups[size_t(a)]}, 256, 192),
                                                 tiles_of({v.f.closeups[size_t(b)]}, 256, 192)));

  // Unlinked: the same drag turns one closeup and casts only it.
  v.key("j");
  EXPECT_FALSE(v.c.twins_linked());
  const glm::dvec4 twin_rotation = s.closeups[size_t(b)].rotation;
  v.press(ca, Button::Right);
  v.move(ca + glm::dvec2(-9, 4));
  v.release(ca + glm::dvec2(-9, 4), Button::Right);
  v.c.rest();
  if (v.c.take_changed()) v.render();
  EXPECT_EQ(v.c.scene().closeups[size_t(b)].rotation, twin_rotation);
  EXPECT_NE(v.c.scene().closeups[size_t(a)].rotation, twin_rotation);
  EXPECT_LE(v.f.stats.closeup_tiles, tiles_of({v.f.closeups[size_t(a)]}, 256, 192));
  // Linked again, the twin takes the selected closeup's view (one undo entry).
  v.click(v.center(a));
  v.key("j");
  EXPECT_EQ(v.c.scene().closeups[size_t(b)].rotation, v.c.scene().closeups[size_t(a)].rotation);
}

// Magnifying (wheel) a closeup magnifies its twin; the twin shows the
// follow-up at the same world point (the registration undoes the shift).
TEST(ViewerController, LinkedWheelMagnifiesBothTwins) {
  FollowUpViewer fu;
  Viewer v(fu.scene, std::move(fu.vols));
  int a = -1;
  for (size_t i = 0; i < v.c.scene().closeups.size() && a < 0; ++i)
    if (find_twin(v.c.scene(), i) >= 0 && v.c.scene().closeups[i].kind == CloseupKind::Volume3D) a = int(i);
  ASSERT_GE(a, 0);
  const int b = find_twin(v.c.scene(), size_t(a));
  const double size = v.c.scene().closeups[size_t(a)].size_mm;
  v.scroll(v.center(a), 2);
  EXPECT_LT(v.c.scene().closeups[size_t(a)].size_mm, size);
  EXPECT_EQ(v.c.scene().closeups[size_t(b)].size_mm, v.c.scene().closeups[size_t(a)].size_mm);
  EXPECT_EQ(v.c.scene().closeups[size_t(b)].center_mm, v.c.scene().closeups[size_t(a)].center_mm);
  v.key("z", true);  // undo: both back, one entry
  EXPECT_EQ(v.c.scene().closeups[size_t(a)].size_mm, size);
  EXPECT_EQ(v.c.scene().closeups[size_t(b)].size_mm, size);
}

// f shows the baseline alone (its PET as the overview, its closeups), the
// follow-up alone, then both again: the same scene as before; a save while
// one time point is shown writes every closeup.
TEST(ViewerController, TimePointKeyShowsBaselineFollowUpBoth) {
  FollowUpViewer fu;
  const std::string both = session_to_json(fu.scene, "");
  Viewer v(fu.scene, std::move(fu.vols));
  auto all_at = [&](size_t tp) {
    for (const Closeup& c : v.c.scene().closeups)
      if (!c.lesion.empty() && closeup_timepoint(v.c.scene(), c) != tp) return false;
    return true;
  };
  v.key("f");
  EXPECT_EQ(v.c.time_view(), Controller::TimeView::Baseline);
  EXPECT_TRUE(all_at(0));
  EXPECT_LT(v.c.scene().closeups.size(), fu.scene.closeups.size());
  EXPECT_EQ(v.c.scene().overview.reference, "PET");
  EXPECT_EQ(session_to_json(v.c.full_scene(), ""), both);
  v.key("f");
  EXPECT_EQ(v.c.time_view(), Controller::TimeView::FollowUp);
  EXPECT_TRUE(all_at(1));
  EXPECT_EQ(v.c.scene().overview.reference, "FU_PET");
  // An edit while the follow-up is shown stays when both come back.
  v.scroll(v.center(0), 1);
  const Closeup edited = v.c.scene().closeups[0];
  const std::string saved = session_to_json(v.c.full_scene(), "");
  v.key("f");
  EXPECT_EQ(v.c.time_view(), Controller::TimeView::Both);
  EXPECT_EQ(session_to_json(v.c.scene(), ""), saved);
  EXPECT_EQ(v.c.scene().closeups.size(), fu.scene.closeups.size());
  EXPECT_EQ(v.c.scene().overview.reference, "PET");
  // Both twins: the follow-up's edited, the baseline's following it (linked).
  int twins = 0;
  for (const Closeup& c : v.c.scene().closeups)
    twins += c.lesion == edited.lesion && c.size_mm == edited.size_mm && c.center_mm == edited.center_mm;
  EXPECT_EQ(twins, 2) << edited.lesion;
}

TEST(ViewerController, TimePointKeyInASessionOfOneStudySaysSo) {
  Viewer v(world().scene());
  v.key("f");
  EXPECT_EQ(v.c.time_view(), Controller::TimeView::Both);
  EXPECT_NE(v.c.error().find("holds one study"), std::string::npos) << v.c.error();
}

// In a follow-up reading the panel says the closeup's time point, lesion,
// category and twin, then lists the response table; the labels carry the
// same line.
TEST(ViewerController, PanelShowsTheLesionAndTheResponseTable) {
  FollowUpViewer fu;
  int a = -1;
  for (size_t i = 0; i < fu.scene.closeups.size() && a < 0; ++i)
    if (find_twin(fu.scene, i) >= 0 && closeup_timepoint(fu.scene, fu.scene.closeups[i]) == 1) a = int(i);
  ASSERT_GE(a, 0);
  const std::string lesion = fu.scene.closeups[size_t(a)].lesion;
  LesionChange l;
  l.lesion = lesion;
  l.status = "matched";
  l.category = "PMR";
  l.baseline = {true, 12.0, 10.0, 11.0, 80.0};
  l.follow_up = {true, 6.0, 5.0, 9.0, 30.0};
  l.suvpeak_change_pct = -50.0;
  LesionChange n;
  n.lesion = "L9";
  n.status = "new";
  n.category = "PMD";
  n.follow_up = {true, 7.0, 6.0, 2.0, 10.0};
  fu.scene.response = {"SUL", "PMD", 35.0, {l, n}};
  const std::vector<std::string> lines = closeup_panel_lines(fu.scene, fu.vols, a);
  const std::string twin = std::to_string(find_twin(fu.scene, size_t(a)));
  const auto has = [&](const std::string& text) {
    return std::any_of(lines.begin(), lines.end(), [&](const std::string& x) { return x.find(text) != std::string::npos; });
  };
  EXPECT_TRUE(has("follow-up " + lesion + " PMR -50%, twin: closeup " + twin));
  EXPECT_TRUE(has("response (SUL, PERCIST 1.0): patient PMD"));
  EXPECT_TRUE(has("SULpeak BL"));
  // A row per lesion in aligned columns: id, status, the figures, category.
  const auto row = [&](const std::string& id, const std::vector<std::string>& parts) {
    return std::any_of(lines.begin(), lines.end(), [&](const std::string& x) {
      if (x.rfind(id + " ", 0) != 0) return false;
      size_t at = 0;
      for (const std::string& p : parts)
        if ((at = x.find(p, at)) == std::string::npos) return false;
      return true;
    });
  };
  EXPECT_TRUE(row(lesion, {"matched", "10.00", "5.00", "-50%", "12.00", "6.00", "11.0", "9.0", "80.0", "30.0", "PMR"}));
  EXPECT_TRUE(row("L9", {"new", "-", "6.00", "-", "PMD"}));
  EXPECT_TRUE(has("patient"));
  EXPECT_EQ(response_label(fu.scene, fu.scene.closeups[size_t(find_twin(fu.scene, size_t(a)))]), "baseline " + lesion);
  Closeup gone = fu.scene.closeups[size_t(a)];
  fu.scene.response.lesions[0].status = "gone";
  fu.scene.response.lesions[0].category = "CMR";
  EXPECT_EQ(response_label(fu.scene, gone), "follow-up " + lesion + " gone CMR -50%");
  // Outside a follow-up reading: no such lines.
  const std::vector<std::string> one = closeup_panel_lines(world().scene(), fu.vols, 0);
  for (const std::string& x : one) EXPECT_EQ(x.find("response"), std::string::npos) << x;
}

// Every edit undoes to the exact scene before it and redoes to the one after.
TEST(ViewerController, UndoRedoRestoresTheExactScene) {
  Viewer v(world().scene());
  std::vector<std::string> states{v.json()};
  v.scroll(v.center(0), 1);  // magnify
  states.push_back(v.json());
  v.click(v.center(2));
  v.key("s");  // next style
  states.push_back(v.json());
  v.key("Delete");
  states.push_back(v.json());
  const Lesion& l = world().lesion("abdomen");
  v.double_click(glm::floor(v.f.camera.project(l.center_mm)) + 0.5);
  states.push_back(v.json());
  v.press({128, 20});  // rotate the overview from the background
  v.move({140, 26});
  v.release({140, 26});
  states.push_back(v.json());
  for (size_t i = 1; i < states.size(); ++i) ASSERT_NE(states[i], states[i - 1]) << "edit " << i << " changed nothing";
  for (size_t i = states.size() - 1; i > 0; --i) {
    v.key("z", true);
    EXPECT_EQ(v.json(), states[i - 1]) << "undo to state " << i - 1;
  }
  for (size_t i = 1; i < states.size(); ++i) {
    v.key("y", true);
    EXPECT_EQ(v.json(), states[i]) << "redo to state " << i;
  }
}

// Ctrl+S writes the session; loading it gives the same scene.
TEST(ViewerController, SaveThenLoadRestoresTheScene) {
  const fs::path path = world().dir / "saved.session.json";
  Viewer v(world().scene(), path.string());
  v.click(v.center(1));
  const std::string before = v.c.scene().closeups[1].annotation;  // the entry edits it in place
  v.key("Enter");
  EXPECT_EQ(v.c.entry(), Entry::Annotation);
  v.key("s");  // typed, not a style change
  v.text("lesion 1");
  v.key("Backspace");
  v.text("2");
  v.key("Enter");
  EXPECT_EQ(v.c.entry(), Entry::None);
  EXPECT_EQ(v.c.scene().closeups[1].annotation, before + "lesion 2");
  EXPECT_EQ(v.c.scene().closeups[1].style2d, world().scene().closeups[1].style2d);
  testing::internal::CaptureStdout();
  v.key("s", true);
  testing::internal::GetCapturedStdout();
  ASSERT_TRUE(fs::exists(path));
  EXPECT_TRUE(v.c.error().empty()) << v.c.error();
  const Scene loaded = load_session(path.string());
  EXPECT_EQ(session_to_json(loaded, world().dir.string()), session_to_json(v.c.scene(), world().dir.string()));
}

// Scroll over a 3D closeup magnifies it (smaller volume domain) without
// re-casting the overview; Shift+scroll raises its importance; scroll over a
// 2D closeup moves its slice by one voxel along the normal.
TEST(ViewerController, ScrollMagnifiesAndMovesSlices) {
  Viewer v(world().scene());
  const Closeup c0 = v.c.scene().closeups[0], c1 = v.c.scene().closeups[1];
  const int overview_runs = v.fr.runs().overview, closeup_runs = v.fr.runs().closeups;
  v.scroll(v.center(0), 1);
  EXPECT_NEAR(v.c.scene().closeups[0].size_mm, c0.size_mm * 0.85, 1e-9);
  EXPECT_EQ(v.fr.runs().overview, overview_runs);
  EXPECT_EQ(v.fr.runs().closeups, closeup_runs + 1);
  v.scroll(v.center(0), 1, true);
  EXPECT_NEAR(v.c.scene().closeups[0].importance, c0.importance + 0.05, 1e-12);
  ASSERT_EQ(c1.kind, CloseupKind::Slice2D);
  v.scroll(v.center(1), -2);
  const double step = world().ph.ct.min_spacing();  // its first volume is the CT
  EXPECT_NEAR(glm::length(v.c.scene().closeups[1].center_mm - (c1.center_mm - 2 * step * c1.normal)), 0.0, 1e-9);
}

// Wheel steps and a trackball drag show the edited closeup as previews
// (every second pixel per axis, a quarter of the rays); the rest after the
// wheel and the drag's release refine it, and the refined frame equals a
// fresh renderer's frame of the scene within 1/255.
TEST(ViewerController, WheelAndDragPreviewThenRestRefines) {
  Viewer v(world().scene());
  ASSERT_EQ(v.c.scene().closeups[0].kind, CloseupKind::Volume3D);
  auto matches_fresh = [&] {
    FrameRenderer fresh(test_context());
    const Frame want = fresh.render(v.c.scene(), v.c.volumes());
    if (want.rgba.size() != v.f.rgba.size()) return false;
    for (size_t p = 0; p < want.rgba.size(); ++p)
      if (std::abs(int(want.rgba[p]) - int(v.f.rgba[p])) > 1) return false;
    return true;
  };
  for (int i = 0; i < 3; ++i) {
    v.scroll(v.center(0), 1);
    EXPECT_TRUE(v.c.refine_pending());
    EXPECT_EQ(v.f.stats.preview_closeups, 1);
    EXPECT_GT(v.f.stats.closeup_tiles, 0u);
  }
  const size_t preview_tiles = v.f.stats.closeup_tiles;
  v.c.rest();
  EXPECT_FALSE(v.c.refine_pending());
  ASSERT_TRUE(v.c.take_changed());
  v.render();
  EXPECT_EQ(v.f.stats.preview_closeups, 0);
  EXPECT_GT(v.f.stats.closeup_tiles, 2 * preview_tiles);
  EXPECT_TRUE(matches_fresh());
  // A trackball drag: previews while it moves, the release refines.
  const glm::dvec2 c = v.center(0);
  v.press(c, Button::Right);
  for (int i = 1; i <= 3; ++i) {
    v.move(c + glm::dvec2(4.0 * i, 1.0 * i));
    EXPECT_TRUE(v.c.previewing_closeups());
    EXPECT_EQ(v.f.stats.preview_closeups, 1) << "step " << i;
  }
  v.release(c + glm::dvec2(12, 3), Button::Right);
  EXPECT_FALSE(v.c.previewing_closeups());
  EXPECT_EQ(v.f.stats.preview_closeups, 0);
  EXPECT_GT(v.f.stats.closeup_tiles, 0u);
  EXPECT_TRUE(matches_fresh());
}

TEST(ViewerController, DeleteRemovesTheSelectedCloseup) {
  Viewer v(world().scene());
  const std::vector<Closeup> before = v.c.scene().closeups;
  v.click(v.center(2));
  ASSERT_EQ(v.c.selected(), 2);
  v.key("Delete");
  ASSERT_EQ(v.c.scene().closeups.size(), before.size() - 1);
  EXPECT_EQ(v.c.selected(), -1);
  for (size_t i = 0, j = 0; i < before.size(); ++i) {
    if (i == 2) continue;
    EXPECT_EQ(v.c.scene().closeups[j++].center_mm, before[i].center_mm);
  }
  EXPECT_EQ(std::count(v.f.ids.begin(), v.f.ids.end(), int(before.size()) - 1), 0);  // one ID fewer on screen
}

// Keys k, c, 2, m: 2D/3D, alignment, named view, modalities.
TEST(ViewerController, KeysSwitchKindAlignmentViewAndModalities) {
  Viewer v(world().scene());
  v.click(v.center(0));
  v.key("k");
  EXPECT_EQ(v.c.scene().closeups[0].kind, CloseupKind::Slice2D);
  v.key("c");
  EXPECT_EQ(v.c.scene().closeups[0].alignment, Alignment::Coronal);
  EXPECT_EQ(v.c.scene().closeups[0].normal, glm::dvec3(0, 1, 0));
  v.key("m");  // {CT, PET} -> {MR}: the subsets of CT, PET, MR in mask order
  EXPECT_EQ(v.c.scene().closeups[0].volumes, std::vector<std::string>{"MR"});
  v.key("2");
  EXPECT_EQ(v.c.scene().overview.view, View::Posterior);
}

// Ctrl+left-drag sets the window of the selected closeup's first volume, or
// of the overview when none is selected; the level follows the vertical.
TEST(ViewerController, CtrlDragSetsWindowLevel) {
  Viewer v(world().scene());
  Mods ctrl;
  ctrl.ctrl = true;
  v.click({1, 1});  // nothing selected
  ASSERT_EQ(v.c.selected(), -1);
  v.press({128, 96}, Button::Left, ctrl);
  v.move({128, 76});
  v.release({128, 76});
  ASSERT_TRUE(v.c.scene().overview.window.has_value());
  v.click(v.center(1));  // the chest slice: CT first
  const glm::dvec2 ct0 = *v.c.scene().volumes[0].window;
  v.press(v.center(1), Button::Left, ctrl);
  v.move(v.center(1) + glm::dvec2(50, 0));
  v.release(v.center(1) + glm::dvec2(50, 0));
  const glm::dvec2 ct1 = *v.c.scene().volumes[0].window;
  EXPECT_NEAR(ct1.y - ct1.x, (ct0.y - ct0.x) * std::exp(0.5), 1e-6);  // wider
  EXPECT_NEAR(ct1.x + ct1.y, ct0.x + ct0.y, 1e-6);                     // same level
  // A closeup with a CT window of its own (the demo's lung window) edits
  // that one, not the volume's.
  ASSERT_TRUE(v.c.scene().closeups[5].display.at("CT").window.has_value());
  const glm::dvec2 own0 = *v.c.scene().closeups[5].display.at("CT").window;
  v.click(v.center(5));
  ASSERT_EQ(v.c.selected(), 5);
  v.press(v.center(5), Button::Left, ctrl);
  v.move(v.center(5) + glm::dvec2(-50, 0));
  v.release(v.center(5) + glm::dvec2(-50, 0));
  const glm::dvec2 own1 = *v.c.scene().closeups[5].display.at("CT").window;
  EXPECT_NEAR(own1.y - own1.x, (own0.y - own0.x) * std::exp(-0.5), 1e-6);  // narrower
  EXPECT_EQ(*v.c.scene().volumes[0].window, ct1);
}

// Hover and help dispatch nothing: no pass runs without an edit.
TEST(ViewerController, EventsThatEditNothingRenderNothing) {
  Viewer v(world().scene());
  const PassRuns r = v.fr.runs();
  v.move({10, 10});
  v.move({20, 30});
  v.key("h");
  EXPECT_TRUE(v.c.help_visible());
  const PassRuns after = v.fr.runs();
  EXPECT_EQ(after.overview, r.overview);
  EXPECT_EQ(after.closeups, r.closeups);
  EXPECT_EQ(after.composite, r.composite);
}

// Ctrl+O of a bad session: one error line, the scene kept.
TEST(ViewerController, OpeningABadSessionKeepsTheScene) {
  const fs::path bad = world().dir / "bad.session.json";
  { std::ofstream(bad) << "{\"closeup_session\": 1, \"volumes\": [{\"name\": \"CT\", \"path\": \"nope.nii\"}]}"; }
  Viewer v(world().scene());
  const std::string before = v.json();
  v.key("o", true);
  ASSERT_EQ(v.c.entry(), Entry::OpenPath);
  v.text(bad.string());
  v.key("Enter");
  EXPECT_EQ(v.json(), before);
  EXPECT_NE(v.c.error().find("bad.session.json"), std::string::npos) << v.c.error();
  EXPECT_EQ(v.c.error().find('\n'), std::string::npos);
}

// Ctrl+O of a session that loads but that the renderer refuses (a closeup
// of five volumes): one error line naming the session and the closeup, and
// the scene, its volumes and the session path from before.
TEST(ViewerController, OpeningASessionTheRendererRefusesKeepsTheScene) {
  Scene odd = world().scene();
  VolumeStyle ct2 = odd.volumes[0], pet2 = odd.volumes[1];
  ct2.name = "CT2";
  pet2.name = "PET2";
  odd.volumes.push_back(ct2);
  odd.volumes.push_back(pet2);
  odd.closeups[0].volumes = {"CT", "PET", "MR", "CT2", "PET2"};
  const fs::path path = world().dir / "five.session.json";
  save_session(odd, path.string());
  Viewer v(world().scene(), "kept.json");
  const std::string before = v.json();
  v.key("o", true);
  v.text(path.string());
  v.key("Enter");
  EXPECT_EQ(v.json(), before);
  EXPECT_EQ(v.c.session_path(), "kept.json");
  EXPECT_EQ(v.c.volumes().by_index.size(), 3u);
  const std::string err = v.c.error();
  EXPECT_NE(err.find("five.session.json"), std::string::npos) << err;
  EXPECT_NE(err.find("closeups[0]"), std::string::npos) << err;
  EXPECT_EQ(err.find('\n'), std::string::npos) << err;
  // And the viewer goes on: an edit renders.
  v.key("2");
  EXPECT_EQ(v.c.scene().overview.view, View::Posterior);
  EXPECT_TRUE(v.c.error().empty());
}

// Dragging a closeup's anchor marker: its volume centre moves in the
// overview's image plane by the drag times the overview's mm per pixel (an
// orthographic camera: every pixel ray is parallel), at the same depth; its
// screen domain stays where it was (pinned) and the fan follows.
TEST(ViewerController, AnchorDragMovesTheCentreNotTheScreenDomain) {
  Viewer v(world().scene());
  ASSERT_FALSE(v.f.camera.perspective);
  // A closeup whose anchor marker lies on the overview, away from the others'.
  int pick = -1;
  for (size_t i = 0; i < v.f.closeups.size() && pick < 0; ++i) {
    const glm::dvec2 a = v.f.camera.project(v.f.closeups[i].center_mm);
    bool alone = v.id_at(glm::floor(a) + 0.5) == -1;
    for (size_t j = 0; j < v.f.closeups.size(); ++j)
      if (j != i && glm::length(v.f.camera.project(v.f.closeups[j].center_mm) - a) < 12.0) alone = false;
    if (alone) pick = int(i);
  }
  ASSERT_GE(pick, 0) << "no anchor marker free of closeups and other anchors";
  const Closeup before = v.f.closeups[size_t(pick)];
  const OverviewCamera cam = v.f.camera;
  const glm::dvec2 a = glm::floor(cam.project(before.center_mm)) + 0.5;
  const int decorations = v.fr.runs().decorations;
  v.press(a);
  for (int k = 1; k <= 4; ++k) v.move(a + glm::dvec2(3.0, -2.0) * double(k));
  v.release(a + glm::dvec2(12, -8));
  EXPECT_EQ(v.c.selected(), pick);
  const Closeup& after = v.c.scene().closeups[size_t(pick)];
  // 12 px right, 8 px up on screen.
  const glm::dvec3 want = before.center_mm + cam.right * (12.0 * cam.pixel_mm) + cam.up * (8.0 * cam.pixel_mm);
  EXPECT_LT(glm::length(after.center_mm - want), 1e-6) << "mm";
  EXPECT_NEAR(glm::dot(after.center_mm - cam.center, cam.forward), glm::dot(before.center_mm - cam.center, cam.forward),
              1e-9);
  const Closeup& shown = v.f.closeups[size_t(pick)];
  EXPECT_TRUE(after.pinned);
  EXPECT_LT(glm::length(*shown.center_px - *before.center_px), 1e-9);
  if (before.kind == CloseupKind::Volume3D) EXPECT_EQ(*shown.radius_px, *before.radius_px);
  else EXPECT_EQ(*shown.size_px, *before.size_px);
  EXPECT_GT(v.fr.runs().decorations, decorations);  // the fan was redrawn to the new anchor
  // One undo entry for the drag.
  v.key("z", true);
  EXPECT_EQ(v.c.scene().closeups[size_t(pick)].center_mm, before.center_mm);
}

// Middle-drag inside a 3D closeup pans its volume centre in the closeup's
// image plane: what was under the press follows the cursor, so the centre
// moves against the drag by size_mm / (2 radius_px) mm per pixel along the
// closeup camera's right and up (from its quaternion, docs/design.md "3D
// closeup"); the anchor (the centre) follows.
TEST(ViewerController, MiddleDragPansTheVolumeCentreInTheImagePlane) {
  Viewer v(world().scene());
  const Closeup before = v.f.closeups[0];
  ASSERT_EQ(before.kind, CloseupKind::Volume3D);
  const glm::dvec2 p = *before.center_px;
  ASSERT_EQ(v.id_at(p), 0);
  const glm::dquat q(before.rotation.x, before.rotation.y, before.rotation.z, before.rotation.w);
  const glm::dvec3 right = q * glm::dvec3(1, 0, 0), up = q * glm::dvec3(0, 1, 0);
  const double mm_per_px = before.size_mm / (2.0 * *before.radius_px);
  v.press(p, Button::Middle);
  v.move(p + glm::dvec2(3, 2));
  v.move(p + glm::dvec2(7, 4));
  v.release(p + glm::dvec2(7, 4), Button::Middle);
  const glm::dvec3 want = before.center_mm - right * (7.0 * mm_per_px) + up * (4.0 * mm_per_px);
  EXPECT_LT(glm::length(v.c.scene().closeups[0].center_mm - want), 1e-9) << "mm";
  EXPECT_EQ(v.c.scene().closeups[0].size_mm, before.size_mm);
  EXPECT_EQ(v.c.scene().closeups[0].rotation, before.rotation);
  // The anchor the fan points at is the new centre's projection.
  EXPECT_LT(glm::length(v.f.camera.project(v.f.closeups[0].center_mm) - v.f.camera.project(want)), 1e-9);
  // A middle-drag on a 2D closeup or on the background edits nothing.
  const std::string now = v.json();
  v.press(v.center(1), Button::Middle);
  v.move(v.center(1) + glm::dvec2(5, 5));
  v.release(v.center(1) + glm::dvec2(5, 5), Button::Middle);
  EXPECT_EQ(v.json(), now);
}

// [ and ] change a 2D closeup's slab by one voxel of its first volume (never
// below 0), b cycles its slab mode slice -> MIP -> mean -> slice (fused ->
// slice); each edit
// re-casts the closeups, not the overview; on a 3D closeup they do nothing.
TEST(ViewerController, SlabKeysSetThicknessAndMode) {
  Viewer v(world().scene());
  v.click(v.center(1));
  ASSERT_EQ(v.c.selected(), 1);
  const Closeup c1 = v.c.scene().closeups[1];
  ASSERT_EQ(c1.kind, CloseupKind::Slice2D);
  ASSERT_EQ(c1.volumes[0], "CT");
  const double voxel = world().ph.ct.min_spacing();
  const int overviews = v.fr.runs().overview, closeups = v.fr.runs().closeups;
  v.key("]");
  v.key("]");
  EXPECT_NEAR(v.c.scene().closeups[1].thickness_mm, c1.thickness_mm + 2 * voxel, 1e-12);
  v.key("[");
  EXPECT_NEAR(v.c.scene().closeups[1].thickness_mm, c1.thickness_mm + voxel, 1e-12);
  for (int i = 0; i < 4; ++i) v.key("[");
  EXPECT_EQ(v.c.scene().closeups[1].thickness_mm, 0.0);
  EXPECT_EQ(v.fr.runs().overview, overviews);
  EXPECT_GE(v.fr.runs().closeups, closeups + 3);
  const size_t undo_depth = v.c.undo_stack().undo_depth();
  v.key("[");  // already 0: no edit, no undo entry
  EXPECT_EQ(v.c.undo_stack().undo_depth(), undo_depth);
  ASSERT_EQ(c1.style2d, Style2D::Fused);  // the demo's fused CT/PET slice: b goes to the slice first
  const Style2D cycle[] = {Style2D::Slice, Style2D::Mip, Style2D::Mean, Style2D::Slice};
  for (Style2D want : cycle) {
    v.key("b");
    EXPECT_EQ(v.c.scene().closeups[1].style2d, want);
  }
  v.click(v.center(0));  // 3D
  const std::string now = v.json();
  v.key("]");
  v.key("b");
  EXPECT_EQ(v.json(), now);
}

// l cycles the LUT of the selected closeup's first volume (its own display)
// or, with none selected, the overview's: gray -> inverted gray -> hot ->
// rainbow -> gray.
TEST(ViewerController, LutKeyCyclesTheSelectedCloseupsOrTheOverviews) {
  Viewer v(world().scene());
  v.click(v.center(0));
  const Closeup& c0 = v.c.scene().closeups[0];
  ASSERT_EQ(c0.volumes[0], "CT");
  ASSERT_EQ(*find_volume(v.c.scene(), "CT")->lut, Lut::Gray);
  const int overviews = v.fr.runs().overview;
  v.key("l");
  EXPECT_EQ(*v.c.scene().closeups[0].display.at("CT").lut, Lut::InvertedGray);
  v.key("l");
  EXPECT_EQ(*v.c.scene().closeups[0].display.at("CT").lut, Lut::Hot);
  EXPECT_EQ(*find_volume(v.c.scene(), "CT")->lut, Lut::Gray);  // the volume's own stays
  EXPECT_EQ(v.fr.runs().overview, overviews);
  v.key("Escape");
  const Lut ref = *find_volume(v.c.scene(), v.c.scene().overview.reference)->lut;
  ASSERT_EQ(ref, Lut::InvertedGray);  // the PET overview
  v.key("l");
  EXPECT_EQ(*v.c.scene().overview.lut, Lut::Hot);
  // A change of colour alone: the kept overview values are re-coloured, not re-cast.
  EXPECT_EQ(v.fr.runs().overview, overviews);
  EXPECT_TRUE(v.f.stats.overview_recoloured);
}

// n / p step through the hotspot closeups in order (wrapping) and open the
// panel; y accepts the selected one and x rejects it (it leaves the frame),
// each going on to the next candidate; both survive save and open, and undo
// brings the rejected one back.
TEST(ViewerController, HotspotCandidatesStepAcceptRejectSaveOpenUndo) {
  Scene s = world().scene();
  for (int i : {0, 2, 3}) s.closeups[size_t(i)].hotspot = HotspotReview::Candidate;
  const fs::path path = world().dir / "hotspots.session.json";
  Viewer v(s, path.string());
  std::vector<int> order;
  for (int k = 0; k < 4; ++k) {
    v.key("n");
    order.push_back(v.c.selected());
  }
  EXPECT_EQ(order, (std::vector<int>{0, 2, 3, 0}));
  EXPECT_TRUE(v.c.panel_visible());
  v.key("p");
  EXPECT_EQ(v.c.selected(), 3);
  v.key("p");
  EXPECT_EQ(v.c.selected(), 2);
  const std::string start = v.json();

  v.key("y");  // accept closeup 2: on to 3
  EXPECT_EQ(v.c.scene().closeups[2].hotspot, HotspotReview::Accepted);
  EXPECT_EQ(v.c.selected(), 3);
  const std::string accepted = v.json();
  const Closeup rejected = v.c.scene().closeups[3];
  v.key("x");  // reject closeup 3: gone from the scene and the frame; on to 0
  ASSERT_EQ(v.c.scene().closeups.size(), s.closeups.size() - 1);
  EXPECT_EQ(v.f.closeups.size(), s.closeups.size() - 1);
  // (The demo has a second closeup on the same spot, a PET MIP: that one stays.)
  for (const Closeup& c : v.c.scene().closeups)
    EXPECT_FALSE(c.center_mm == rejected.center_mm && c.volumes == rejected.volumes && c.style3d == rejected.style3d);
  EXPECT_EQ(v.c.selected(), 0);
  const std::vector<std::string> panel = closeup_panel_lines(v.c.scene(), v.c.volumes(), 2);
  EXPECT_NE(std::find(panel.begin(), panel.end(), "hotspot: accepted"), panel.end());
  // A closeup that is no candidate is not reviewed.
  v.click(v.center(1));
  const std::string reviewed = v.json();
  v.key("x");
  v.key("y");
  EXPECT_EQ(v.json(), reviewed);

  testing::internal::CaptureStdout();
  v.key("s", true);
  testing::internal::GetCapturedStdout();
  ASSERT_TRUE(v.c.error().empty()) << v.c.error();
  const Scene loaded = load_session(path.string());
  ASSERT_EQ(loaded.closeups.size(), s.closeups.size() - 1);
  EXPECT_EQ(loaded.closeups[0].hotspot, HotspotReview::Candidate);
  EXPECT_EQ(loaded.closeups[1].hotspot, HotspotReview::None);
  EXPECT_EQ(loaded.closeups[2].hotspot, HotspotReview::Accepted);
  // Opened in a viewer: the same review.
  Viewer w(world().scene());
  w.key("o", true);
  w.text(path.string());
  w.key("Enter");
  ASSERT_TRUE(w.c.error().empty()) << w.c.error();
  EXPECT_EQ(session_to_json(w.c.scene(), ""), session_to_json(loaded, ""));
  w.key("n");
  EXPECT_EQ(w.c.selected(), 0);
  w.key("n");
  EXPECT_EQ(w.c.selected(), 2);

  v.key("z", true);  // the rejection undone
  EXPECT_EQ(v.json(), accepted);
  EXPECT_EQ(v.f.closeups.size(), s.closeups.size());
  v.key("z", true);  // the acceptance undone
  EXPECT_EQ(v.json(), start);
}

// n in a session without hotspot closeups: one error line, nothing selected.
TEST(ViewerController, NextCandidateWithoutCandidatesSaysSo) {
  Viewer v(world().scene());
  v.key("n");
  EXPECT_EQ(v.c.selected(), -1);
  EXPECT_NE(v.c.error().find("no hotspot candidates"), std::string::npos) << v.c.error();
}

// Space plays the cine: each tick turns the overview one cine step about the
// long axis from the frame on screen, at the preview resolution, laid out
// each frame; the 3D closeups turn with it (about world z from where they
// started); a key stops it and renders the full frame; the play undoes in
// one step.
TEST(ViewerController, CinePlaysInPreviewAndStopsOnAKey) {
  Viewer v(world().scene());
  const std::string before = v.json();
  const double az0 = v.c.scene().overview.azimuth_deg;
  const glm::dvec4 r0 = v.c.scene().closeups[0].rotation;
  v.key("Space");
  EXPECT_TRUE(v.c.playing());
  const int layouts = v.fr.runs().layout;
  for (int i = 0; i < 3; ++i) v.tick();
  EXPECT_NEAR(v.c.scene().overview.azimuth_deg, az0 + 3 * kCineStepDeg, 1e-9);
  EXPECT_EQ(v.f.stats.overview_shift, kPreviewShift);
  EXPECT_EQ(v.fr.runs().layout, layouts + 3);
  const glm::dquat turn = glm::angleAxis(glm::radians(3 * kCineStepDeg), glm::dvec3(0, 0, 1));
  const glm::dquat want = turn * glm::dquat(r0.x, r0.y, r0.z, r0.w);
  const glm::dvec4 got = v.c.scene().closeups[0].rotation;
  EXPECT_NEAR(std::abs(glm::dot(got, glm::dvec4(want.w, want.x, want.y, want.z))), 1.0, 1e-12);
  v.key("t");  // a view toggle does not stop it
  EXPECT_TRUE(v.c.playing());
  v.key("Space");
  EXPECT_FALSE(v.c.playing());
  EXPECT_EQ(v.f.stats.overview_shift, 0);  // the full frame
  v.tick();  // stopped: nothing turns
  EXPECT_NEAR(v.c.scene().overview.azimuth_deg, az0 + 3 * kCineStepDeg, 1e-9);
  v.key("Space");
  v.tick();
  v.scroll(v.center(0), 1);  // an edit stops it too
  EXPECT_FALSE(v.c.playing());
  for (int i = 0; i < 3; ++i) v.key("z", true);  // the scroll, the second play, the first
  EXPECT_EQ(v.json(), before);
}

// The stats toggle's lines (what t shows): a moved closeup's frame names the
// passes it ran and the tiles it cast; an unchanged frame says so.
TEST(ViewerController, StatsLinesSayWhatWasReRendered) {
  Viewer v(world().scene());
  v.key("t");
  EXPECT_TRUE(v.c.stats_visible());
  EXPECT_TRUE(overlay_visible(v.c));
  const PassRuns r0 = v.fr.runs();
  v.scroll(v.center(0), 1);
  FrameCost cost;
  cost.stats = v.f.stats;
  cost.ran = runs_between(r0, v.fr.runs());
  cost.dispatches = 3;
  cost.frame_ms = 12.5;
  cost.stats = v.f.stats;
  const std::vector<std::string> all_lines = stats_lines(cost);
  // The passes' own lines, then the frame's device work (format_frame_stats).
  const auto device_at = std::find_if(all_lines.begin(), all_lines.end(),
                                      [](const std::string& l) { return l.rfind("frame: ", 0) == 0; });
  ASSERT_NE(device_at, all_lines.end());
  const std::vector<std::string> lines(all_lines.begin(), device_at);
  const std::vector<std::string> device(device_at, all_lines.end());
  EXPECT_EQ(device, format_frame_stats(v.f.stats));
  const auto overview_line = std::find_if(device.begin(), device.end(),
                                          [](const std::string& l) { return l.rfind("overview", 0) == 0; });
  ASSERT_NE(overview_line, device.end());
  EXPECT_NE(overview_line->find("(not re-cast)"), std::string::npos) << *overview_line;
  ASSERT_GE(lines.size(), 3u);
  EXPECT_EQ(lines[0], "frame 12.5 ms, 3 dispatches");
  EXPECT_EQ(cost.ran.overview, 0);
  EXPECT_EQ(cost.ran.closeups, 1);
  EXPECT_GT(v.f.stats.closeup_tiles, 0u);
  const std::string all = [&] {
    std::string a;
    for (const std::string& l : lines) a += l + "\n";
    return a;
  }();
  ASSERT_EQ(lines[1].rfind("passes run:", 0), 0u) << all;
  EXPECT_NE(lines[1].find(" closeups"), std::string::npos) << all;
  EXPECT_EQ(all.find("overview"), std::string::npos) << all;
  EXPECT_NE(all.find(std::to_string(v.f.stats.closeup_tiles) + " tiles cast"), std::string::npos) << all;
  FrameCost idle;
  idle.frame_ms = 0.1;
  EXPECT_EQ(stats_lines(idle).back(), "unchanged: nothing re-rendered");
  v.key("t");
  EXPECT_FALSE(v.c.stats_visible());
}

// The panel (i) of the selected closeup: kind and style, modalities, centre,
// size, importance, window of each volume, annotation.
TEST(ViewerController, PanelListsTheSelectedCloseupsParameters) {
  Viewer v(world().scene());
  v.click(v.center(0));
  v.key("i");
  EXPECT_TRUE(v.c.panel_visible());
  const Closeup& c = v.c.scene().closeups[0];
  const std::vector<std::string> l = closeup_panel_lines(v.c.scene(), v.c.volumes(), 0);
  ASSERT_GE(l.size(), 6u);
  EXPECT_EQ(l[0], std::string("closeup 0: 3D ") + style3d_name(c.style3d));
  EXPECT_EQ(l[1], "modalities: CT (CT) PET (PT)");
  char centre[128];
  std::snprintf(centre, sizeof centre, "centre (%.1f, %.1f, %.1f) mm", c.center_mm.x, c.center_mm.y, c.center_mm.z);
  EXPECT_EQ(l[2], centre);
  const glm::dvec2 ct = *find_volume(v.c.scene(), "CT")->window;
  char win[128];
  std::snprintf(win, sizeof win, "window CT [%g, %g], gray", ct.x, ct.y);
  EXPECT_NE(std::find(l.begin(), l.end(), std::string(win)), l.end());
  if (!c.annotation.empty()) {
    EXPECT_EQ(l.back(), "annotation: " + c.annotation);
  }
  EXPECT_TRUE(closeup_panel_lines(v.c.scene(), v.c.volumes(), 99).empty());
}

// A session whose volumes do not fit the device (the cap lowered below
// their bytes with CLOSEUP_DEVICE_MEMORY_BYTES, real phantom volumes): one
// error line that says what they need and what the device has, and the
// scene from before, still rendering.
TEST(ViewerController, AVolumeTooLargeForTheDeviceKeepsTheScene) {
  Scene small = world().scene();
  small.closeups.clear();  // the PET overview alone
  const SceneVolumes vols = world().volumes();
  const size_t pet_bytes = DeviceVolumes(test_context(), {vols.by_index[1].get()}).bytes();
  const size_t all_bytes =
      DeviceVolumes(test_context(), {vols.by_index[0].get(), vols.by_index[1].get(), vols.by_index[2].get()}).bytes();
  ASSERT_LT(pet_bytes, all_bytes);
  const fs::path path = world().dir / "three.session.json";
  save_session(world().scene(), path.string());
  struct Cap {
    explicit Cap(size_t n) { ::setenv("CLOSEUP_DEVICE_MEMORY_BYTES", std::to_string(n).c_str(), 1); }
    ~Cap() { ::unsetenv("CLOSEUP_DEVICE_MEMORY_BYTES"); }
  } cap(pet_bytes + (all_bytes - pet_bytes) / 2);
  Viewer v(small, "kept.json");
  const std::string before = v.json();
  v.key("o", true);
  v.text(path.string());
  v.key("Enter");
  EXPECT_EQ(v.json(), before);
  EXPECT_EQ(v.c.session_path(), "kept.json");
  const std::string err = v.c.error();
  EXPECT_NE(err.find("three.session.json"), std::string::npos) << err;
  EXPECT_NE(err.find(" need "), std::string::npos) << err;
  EXPECT_NE(err.find(" has "), std::string::npos) << err;
  EXPECT_NE(err.find("CLOSEUP_DEVICE_MEMORY_BYTES"), std::string::npos) << err;
  EXPECT_EQ(err.find('\n'), std::string::npos) << err;
  EXPECT_TRUE(overlay_visible(v.c));  // the window shows it
  v.key("2");  // and goes on
  EXPECT_EQ(v.c.scene().overview.view, View::Posterior);
  EXPECT_TRUE(v.c.error().empty());
}

TEST(ViewerReplay, ParsesEveryEventType) {
  const auto ev = parse_replay(
      "{\"type\":\"double_click\",\"x\":512,\"y\":300}\n\n"
      "{\"type\":\"press\",\"button\":\"right\",\"x\":1,\"y\":2,\"mods\":[\"ctrl\",\"shift\"]}\n"
      "{\"type\":\"move\",\"x\":3,\"y\":4}\n"
      "{\"type\":\"release\",\"button\":\"middle\",\"x\":3,\"y\":4}\n"
      "{\"type\":\"scroll\",\"x\":5,\"y\":6,\"dy\":-1}\n"
      "{\"type\":\"key\",\"key\":\"Delete\",\"mods\":[\"ctrl\"]}\n"
      "{\"type\":\"text\",\"text\":\"lesion 1\"}\n"
      "{\"type\":\"wait_frames\",\"n\":2}\n",
      "ev.jsonl");
  ASSERT_EQ(ev.size(), 8u);
  EXPECT_EQ(ev[0].type, EventType::DoubleClick);
  EXPECT_EQ(ev[0].x, 512);
  EXPECT_EQ(ev[1].button, Button::Right);
  EXPECT_TRUE(ev[1].mods.ctrl && ev[1].mods.shift && !ev[1].mods.alt);
  EXPECT_EQ(ev[3].button, Button::Middle);
  EXPECT_EQ(ev[4].dy, -1);
  EXPECT_EQ(ev[5].key, "Delete");
  EXPECT_EQ(ev[6].text, "lesion 1");
  EXPECT_EQ(ev[7].frames, 2);
}

TEST(ViewerReplay, BadLineNamesItsNumber) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"{\"type\":\"jump\"}", "unknown event type 'jump'"},
      {"{\"type\":\"press\",\"x\":1,\"y\":2}", "missing \"button\""},
      {"{\"type\":\"move\",\"x\":\"a\",\"y\":2}", "\"x\" must be a finite number"},
      {"{\"type\":\"key\",\"key\":\"a\",\"mods\":[\"meta\"]}", "unknown modifier 'meta'"},
      {"{\"type\":\"wait_frames\",\"n\":1.5}", "\"n\" must be a whole number"},
      {"[1, 2]", "one JSON object"},
      {"{\"type\":", "not JSON"},
  };
  for (const auto& [line, why] : bad) {
    try {
      parse_replay("{\"type\":\"move\",\"x\":1,\"y\":1}\n" + line + "\n", "ev.jsonl");
      ADD_FAILURE() << "accepted " << line;
    } catch (const Error& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.rfind("ev.jsonl:2: ", 0), 0u) << m;
      EXPECT_NE(m.find(why), std::string::npos) << m;
      EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    }
  }
}

}  // namespace
}  // namespace closeup::ui
