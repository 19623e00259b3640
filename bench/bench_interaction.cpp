// closeup-bench interaction: what the viewer waits for after each kind of
// input event, on the demo scene (the Figure-1 closeups on the full
// phantom) and on a 16-closeup session, both at --size (1024 x 1024). Each
// event goes through the viewer's own path: the controller's edit, then
// FrameRenderer::render_into with the controller's frame options and the
// composite read back (as the window does on a device without GL sharing).
//
// One row per interaction and scene, 30 events each (8 with --quick):
//   interaction NAME p50 X ms p95 Y ms full Z ms
// where p50 / p95 are the event-to-frame times (previews while a drag or
// the wheel moves: FrameOptions::preview_closeups) and `full` the time from
// the last event to the full-quality frame (the refine after previews: the
// drag's release, or the wheel's rest; else that event's own frame), with
// the tiles re-cast and the pixels composited per event, then a line of
// the host stages (FrameStats: displays, overview, layout and of it the
// labels' room, the labels' texts and figures, closeups, text, and
// decorations + text + composite), mean ms per event. Between
// interactions the edits are undone (untimed), so each starts from the
// same scene.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>

#include "bench/bench_common.h"
#include "host/core/error.h"
#include "host/phantom/demo_scene.h"
#include "ui/controller.h"

namespace closeup::bench {

namespace {

using Clock = std::chrono::steady_clock;
using ui::Button;
using ui::EventType;
using ui::InputEvent;

ui::InputEvent pointer(EventType t, glm::dvec2 p, Button b = Button::Left) {
  InputEvent e;
  e.type = t;
  e.x = p.x;
  e.y = p.y;
  e.button = b;
  return e;
}

ui::InputEvent key_event(const std::string& k, bool ctrl = false) {
  InputEvent e;
  e.type = EventType::Key;
  e.key = k;
  e.mods.ctrl = ctrl;
  return e;
}

// The host stages of a frame (FrameStats), ms: displays, overview, layout
// (of it the labels' room), the labels' texts and figures, closeups, text,
// and decorations + text + composite.
constexpr int kStages = 8;
const char* const kStageNames[kStages] = {"displays", "overview", "layout", "room", "labels", "closeups", "text",
                                          "composite"};
std::array<double, kStages> stages_of(const FrameStats& s) {
  return {s.displays_ms, s.overview_ms, s.layout_ms, s.room_ms, s.labels_ms, s.closeups_ms, s.text_ms, s.composite_ms};
}

// What one event cost, from the event to its frame.
struct EventCost {
  double ms = 0;
  size_t tiles = 0, pixels = 0;
  bool preview = false;  // the frame was rendered as a preview
  std::array<double, kStages> stages{};
};

// The controller and the renderer as the window has them.
struct Session {
  FrameRenderer& fr;
  ui::Controller c;
  Frame f;
  Session(FrameRenderer& r, Scene s, SceneVolumes v) : fr(r), c(std::move(s), std::move(v), "unused.json") {
    fr.invalidate();
    render();
  }
  void render() { fr.render_into(f, c.scene(), c.volumes(), c.frame_options()); }
  EventCost send(const InputEvent& e) {
    const auto t0 = Clock::now();
    c.handle(e, {&f, &fr});
    EventCost cost;
    if (c.take_changed()) {
      const FrameOptions fo = c.frame_options();
      fr.render_into(f, c.scene(), c.volumes(), fo);
      cost.preview = f.stats.overview_shift > 0 || f.stats.preview_closeups > 0;
      cost.tiles = f.stats.closeup_tiles;
      cost.pixels = f.stats.composite_pixels;
      cost.stages = stages_of(f.stats);
    }
    cost.ms = ms_since(t0);
    return cost;
  }
  // The input rests after previews (as the window does after kRestMs
  // without an event): the refine's frame, timed from the rest.
  EventCost rest() {
    const auto t0 = Clock::now();
    c.rest();
    EventCost cost;
    if (c.take_changed()) {
      fr.render_into(f, c.scene(), c.volumes(), c.frame_options());
      cost.tiles = f.stats.closeup_tiles;
      cost.pixels = f.stats.composite_pixels;
    }
    cost.ms = ms_since(t0);
    return cost;
  }
  // Untimed: back to the scene before the interaction.
  void undo_all() {
    while (c.undo_stack().undo_depth() > 0) send(key_event("z", true));
  }
};

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t rank = size_t(std::ceil(q * double(v.size())));  // nearest rank
  return v[std::min(v.size() - 1, rank == 0 ? 0 : rank - 1)];
}

struct Row {
  std::vector<double> ms;
  double tiles = 0, pixels = 0;
  double full_ms = 0;
  std::array<double, kStages> stages{};  // summed over the events
  void add(const EventCost& c) {
    ms.push_back(c.ms);
    tiles += double(c.tiles);
    pixels += double(c.pixels);
    for (int i = 0; i < kStages; ++i) stages[size_t(i)] += c.stages[size_t(i)];
  }
};

// Points of the shown frame the interactions start from.
struct Targets {
  int closeup_3d = -1, closeup_2d = -1;
  glm::dvec2 background{-1}, body{-1};  // off every closeup and anchor: outside / inside the overview's body
};

Targets find_targets(const Session& s) {
  Targets t;
  const Frame& f = s.f;
  const int W = f.camera.width, H = f.camera.height;
  // The largest closeup of each kind (the one a user grabs first).
  double best3 = 0, best2 = 0;
  for (size_t i = 0; i < f.closeups.size(); ++i) {
    const Closeup& c = f.closeups[i];
    if (c.kind == CloseupKind::Volume3D && c.radius_px.value_or(0) > best3) best3 = *c.radius_px, t.closeup_3d = int(i);
    if (c.kind == CloseupKind::Slice2D && c.size_px && c.size_px->x * c.size_px->y > best2)
      best2 = c.size_px->x * c.size_px->y, t.closeup_2d = int(i);
  }
  const std::vector<uint8_t>& fg = s.fr.foreground();
  auto free_at = [&](int x, int y) {
    if (f.ids[size_t(y) * W + x] >= 0) return false;
    for (const Closeup& c : f.closeups)
      if (glm::length(f.camera.project(c.center_mm) - glm::dvec2(x + 0.5, y + 0.5)) < 24.0) return false;
    return true;
  };
  // The body: nearest the image centre; the background: nearest a corner.
  double bd = 1e30, gd = 1e30;
  for (int y = 8; y < H - 8; y += 8)
    for (int x = 8; x < W - 8; x += 8) {
      if (!free_at(x, y)) continue;
      const glm::dvec2 p(x + 0.5, y + 0.5);
      const bool body = fg.size() == size_t(W) * H && fg[size_t(y) * W + x] > 0;
      if (body && glm::length(p - glm::dvec2(0.5 * W, 0.5 * H)) < bd) bd = glm::length(p - glm::dvec2(0.5 * W, 0.5 * H)), t.body = p;
      if (!body && glm::length(p - glm::dvec2(16, 16)) < gd) gd = glm::length(p - glm::dvec2(16, 16)), t.background = p;
    }
  return t;
}

glm::dvec2 centre_of(const Session& s, int i) { return *s.f.closeups[size_t(i)].center_px; }

// A drag: press, a first move past the click slop (untimed: the undo entry,
// the layout session), `n` timed moves by `step` px, then the release, whose
// frame is the full-quality one when the moves rendered previews.
Row drag(Session& s, glm::dvec2 p0, glm::dvec2 step, Button b, bool ctrl, int n) {
  InputEvent e = pointer(EventType::Press, p0, b);
  e.mods.ctrl = ctrl;
  s.send(e);
  e.type = EventType::Move;
  glm::dvec2 p = p0 + step * 2.0;
  e.x = p.x, e.y = p.y;
  s.send(e);
  Row r;
  EventCost last;
  for (int i = 0; i < n; ++i) {
    p += step;
    e.x = p.x, e.y = p.y;
    last = s.send(e);
    r.add(last);
  }
  e.type = EventType::Release;
  const EventCost rel = s.send(e);
  r.full_ms = last.preview ? rel.ms : last.ms;
  s.undo_all();
  return r;
}

// `n` discrete events made by `event` (i: the event's number), `before`
// and `after` run untimed around each; `full` is the last one's frame.
Row discrete(Session& s, int n, const std::function<InputEvent(int)>& event,
             const std::function<void()>& before = {}, const std::function<void()>& after = {}) {
  Row r;
  EventCost last;
  for (int i = 0; i < n; ++i) {
    if (before) before();
    last = s.send(event(i));
    r.add(last);
    if (after) after();
  }
  // Previews (wheel steps): the refine once the input rests.
  r.full_ms = last.preview ? s.rest().ms : last.ms;
  s.undo_all();
  return r;
}

void select(Session& s, int i) {
  const glm::dvec2 p = centre_of(s, i);
  s.send(pointer(EventType::Press, p));
  s.send(pointer(EventType::Release, p));
}

void print_row(CsvWriter& csv, const std::string& scene, const std::string& name, const Row& r) {
  const double n = double(std::max<size_t>(1, r.ms.size()));
  std::printf("interaction %-15s p50 %7.1f ms p95 %7.1f ms full %7.1f ms   (%s; %.0f tiles re-cast, %.0f px composited "
              "per event)\n",
              name.c_str(), percentile(r.ms, 0.5), percentile(r.ms, 0.95), r.full_ms, scene.c_str(), r.tiles / n,
              r.pixels / n);
  std::string stages = "  stages, mean ms per event:";
  std::vector<std::string> cells = {scene, name, std::to_string(r.ms.size()), fmt(percentile(r.ms, 0.5)),
                                    fmt(percentile(r.ms, 0.95)), fmt(r.full_ms), fmt(r.tiles / n), fmt(r.pixels / n)};
  for (int i = 0; i < kStages; ++i) {
    char buf[48];
    std::snprintf(buf, sizeof buf, " %s %.1f", kStageNames[i], r.stages[size_t(i)] / n);
    stages += buf;
    cells.push_back(fmt(r.stages[size_t(i)] / n));
  }
  std::printf("%s\n", stages.c_str());
  csv.row(cells);
}

void run_scene(CsvWriter& csv, const std::string& name, Session& s, int n) {
  const Targets t = find_targets(s);
  if (t.closeup_3d < 0 || t.closeup_2d < 0 || t.background.x < 0 || t.body.x < 0)
    throw Error(name + ": the scene has no 3D and 2D closeup, or no free background and body pixel");
  const int W = s.f.camera.width;
  std::printf("%s: %zu closeups; 3D closeup %d, 2D closeup %d\n", name.c_str(), s.f.closeups.size(), t.closeup_3d,
              t.closeup_2d);
  // An unchanged frame: no pass runs, no kernel is enqueued.
  {
    const size_t d0 = s.fr.runs().composite;
    const auto t0 = Clock::now();
    s.render();
    std::printf("unchanged frame: %.2f ms, %d passes re-run\n", ms_since(t0), s.fr.runs().composite - int(d0));
  }
  // Where the closeups are now: an undone edit can leave the layout
  // elsewhere, so every row aims at the closeup's current centre.
  auto c3 = [&] { return centre_of(s, t.closeup_3d); };
  auto c2 = [&] { return centre_of(s, t.closeup_2d); };
  const glm::dvec2 inward = c3().x < 0.5 * W ? glm::dvec2(1, 0) : glm::dvec2(-1, 0);

  print_row(csv, name, "add", discrete(s, n, [&](int) { return pointer(EventType::DoubleClick, t.body); }, {},
                                       [&] { s.send(key_event("z", true)); }));
  print_row(csv, name, "remove",
            discrete(s, n, [&](int) { return key_event("Delete"); }, [&] { select(s, t.closeup_3d); },
                     [&] { s.send(key_event("z", true)); }));
  print_row(csv, name, "move", drag(s, c3(), inward * 3.0, Button::Left, false, n));
  print_row(csv, name, "rotate-3d", drag(s, c3(), glm::dvec2(3, 1), Button::Right, false, n));
  print_row(csv, name, "magnify", discrete(s, n, [&](int) {
              InputEvent e = pointer(EventType::Scroll, c3());
              e.dy = 0.25;  // a trackpad's quarter wheel steps
              return e;
            }));
  print_row(csv, name, "window-level", drag(s, t.background, glm::dvec2(3, -2), Button::Left, true, n));
  select(s, t.closeup_3d);
  print_row(csv, name, "restyle", discrete(s, n, [&](int) { return key_event("s"); }));
  std::string typed;
  print_row(csv, name, "annotate", discrete(s, n, [&](int) { return key_event("Enter"); },
                                            [&] {
                                              s.send(key_event("Enter"));  // open the entry, type one character
                                              InputEvent e;
                                              e.type = EventType::Text;
                                              e.text = "a";
                                              s.send(e);
                                            }));
  print_row(csv, name, "slice", discrete(s, n, [&](int) {
              InputEvent e = pointer(EventType::Scroll, c2());
              e.dy = 1.0;
              return e;
            }));
  print_row(csv, name, "pan", drag(s, c3(), glm::dvec2(2, 1), Button::Middle, false, n));
  print_row(csv, name, "overview-rotate", drag(s, t.background, glm::dvec2(4, 1), Button::Left, false, n));
}

// The demo scene with closeups added on the phantom's organs until there
// are 16: 3D DVR of the CT, 3D PET MIP and 2D CT slices in turn.
Scene sixteen_closeups(Scene s) {
  const char* organs[] = {"heart", "liver", "stomach", "spleen", "kidney_right", "kidney_left", "aorta", "vertebra",
                          "lung_right", "lung_left", "brain", "bladder"};
  for (size_t i = 0; s.closeups.size() < 16 && i < std::size(organs); ++i) {
    Closeup c;
    c.center_mm = phantom_organ_center_mm(organs[i]);
    c.rotation = overview_rotation(s.overview);
    if (i % 3 == 2) {
      c.kind = CloseupKind::Slice2D;
      c.style2d = Style2D::Slice;
      c.volumes = {"CT"};
      c.alignment = Alignment::Axial;
      c.normal = alignment_normal(Alignment::Axial);
      c.size_mm = 90;
    } else {
      c.kind = CloseupKind::Volume3D;
      c.style3d = i % 3 == 0 ? Style3D::Dvr : Style3D::Mip;
      c.volumes = {i % 3 == 0 ? "CT" : "PET"};
      c.size_mm = 60;
    }
    s.closeups.push_back(c);
  }
  return s;
}

SceneVolumes copy_of(const SceneVolumes& v) {
  SceneVolumes out;
  for (const auto& p : v.by_index) out.by_index.push_back(p ? std::make_unique<Volume>(*p) : nullptr);
  return out;
}

}  // namespace

int bench_interaction(const Options& opt) {
  CsvWriter csv(opt.csv,
                "scene,interaction,events,p50_ms,p95_ms,full_ms,tiles_per_event,pixels_per_event,displays_ms,overview_ms,"
                "layout_ms,room_ms,labels_ms,closeups_ms,text_ms,composite_ms");
  const int n = opt.quick ? 8 : 30;
  const Phantom ph = make_phantom(opt.scale);
  PhantomFrame pf(ph);
  pf.vols.by_index[2] = std::make_unique<Volume>(ph.mr);
  Scene scene = pf.scene;
  scene.image = {opt.size, opt.size};
  ClContext cl(ClOptions{opt.device, opt.packet});
  std::printf("interaction, %dx%d, %s, packet %d, %d events per interaction\n", opt.size, opt.size,
              cl.info().name.c_str(), cl.packet(), n);
  FrameRenderer fr(cl);
  {
    Session s(fr, scene, copy_of(pf.vols));
    run_scene(csv, "demo", s, n);
  }
  {
    Session s(fr, sixteen_closeups(scene), copy_of(pf.vols));
    run_scene(csv, "16 closeups", s, n);
  }
  if (!opt.csv.empty()) std::printf("wrote %s\n", opt.csv.c_str());
  return 0;
}

}  // namespace closeup::bench
