// closeup-bench interaction: what the viewer waits for, on the demo scene
// (the Figure-1 closeups on the full phantom) at --size (1024 x 1024): the
// time from an input event to the new frame (the controller's edit, then
// FrameRenderer::render_into with the composite read back, as the window does on
// a device without GL sharing) when one closeup is dragged, the OpenCL
// dispatches of an unchanged frame, and the frame rate while the overview is
// dragged round (reduced resolution) and the frame that refines it.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>

#include "bench/bench_common.h"
#include "host/phantom/demo_scene.h"
#include "ui/controller.h"

namespace closeup::bench {

namespace {

using Clock = std::chrono::steady_clock;

// The controller and the renderer as the window has them.
struct Session {
  FrameRenderer fr;
  ui::Controller c;
  Frame f;
  Session(ClContext& cl, Scene s, SceneVolumes v) : fr(cl), c(std::move(s), std::move(v), "unused.json") { render(); }
  void render() { fr.render_into(f, c.scene(), c.volumes(), c.frame_options()); }
  // One event and, when it edited the scene, the new frame: ms for both.
  double send(ui::EventType t, glm::dvec2 p) {
    ui::InputEvent e;
    e.type = t;
    e.x = p.x;
    e.y = p.y;
    e.button = ui::Button::Left;
    const auto t0 = Clock::now();
    c.handle(e, {&f, &fr});
    if (c.take_changed()) render();
    return ms_since(t0);
  }
};

}  // namespace

int bench_interaction(const Options& opt) {
  CsvWriter csv(opt.csv, "measure,closeup,style,median_ms,fps,tiles_per_frame,dispatches,composite_fraction");
  const Phantom ph = make_phantom(opt.scale);
  PhantomFrame pf(ph);
  pf.vols.by_index[2] = std::make_unique<Volume>(ph.mr);
  Scene scene = pf.scene;
  scene.image = {opt.size, opt.size};
  ClContext cl(ClOptions{opt.device, opt.packet});
  std::printf("interaction, demo scene %dx%d, %s, packet %d, %d moves per figure\n", opt.size, opt.size,
              cl.info().name.c_str(), cl.packet(), opt.runs);
  Session s(cl, scene, std::move(pf.vols));
  const int W = opt.size;

  // An unchanged frame: no pass runs, no kernel is enqueued.
  {
    const size_t d0 = cl.dispatches();
    const auto t0 = Clock::now();
    s.render();
    const double ms = ms_since(t0);
    const size_t d = cl.dispatches() - d0;
    std::printf("unchanged frame: %zu dispatches, %.2f ms\n", d, ms);
    csv.row({"unchanged_frame", "", "", fmt(ms), "", "", std::to_string(d), ""});
  }

  // Dragging each closeup in turn by 3 px a step (the others make way), the
  // first step (the slop, the undo entry, the layout session) not counted.
  const std::vector<Closeup> laid = s.f.closeups;
  for (size_t i = 0; i < laid.size(); ++i) {
    const Closeup c = s.f.closeups[i];  // a copy: the frame is replaced while it is dragged
    const glm::dvec2 p0 = *c.center_px;
    const std::string style = c.kind == CloseupKind::Volume3D ? style3d_name(c.style3d) : style2d_name(c.style2d);
    s.send(ui::EventType::Press, p0);
    const glm::dvec2 dir = p0.x < 0.5 * W ? glm::dvec2(1, 0) : glm::dvec2(-1, 0);
    s.send(ui::EventType::Move, p0 + dir * 6.0);
    std::vector<double> ms, cast, comp, lay, pixels;
    size_t tiles = 0, dispatches = 0;
    for (int r = 1; r <= opt.runs; ++r) {
      const size_t d0 = cl.dispatches();
      ms.push_back(s.send(ui::EventType::Move, p0 + dir * (6.0 + 3.0 * r)));
      tiles += s.f.timings.closeup_tiles;
      dispatches += cl.dispatches() - d0;
      cast.push_back(s.f.timings.closeups_ms);
      comp.push_back(s.f.timings.composite_ms);
      lay.push_back(s.f.timings.layout_ms);
      pixels.push_back(double(s.f.timings.composite_pixels));
    }
    s.send(ui::EventType::Release, p0 + dir * (6.0 + 3.0 * opt.runs));
    const double med = median(ms);
    std::printf("move closeup %zu (%s %s): %.1f ms to the new frame (median; closeup cast %.1f, decorations + "
                "text + composite %.1f, layout %.1f), %.0f tiles re-cast per frame, %.1f dispatches, %.1f%% of the "
                "pixels composited\n",
                i, c.kind == CloseupKind::Volume3D ? "3D" : "2D", style.c_str(), med, median(cast), median(comp),
                median(lay), double(tiles) / opt.runs, double(dispatches) / opt.runs,
                100.0 * median(pixels) / (double(W) * W));
    csv.row({"move_closeup", std::to_string(i), style, fmt(med), fmt(1000.0 / med), fmt(double(tiles) / opt.runs),
             fmt(double(dispatches) / opt.runs), fmt(median(pixels) / (double(W) * W))});
    // Back where it was, for the next one.
    s.c.handle([] {
      ui::InputEvent e;
      e.type = ui::EventType::Key;
      e.key = "z";
      e.mods.ctrl = true;
      return e;
    }(), {&s.f, &s.fr});
    if (s.c.take_changed()) s.render();
  }

  // Dragging the overview round from a background pixel, 4 px a step.
  glm::dvec2 bg(W * 0.02 + 0.5, W * 0.02 + 0.5);
  for (int y = 0; y < W && s.f.ids[size_t(bg.y) * W + size_t(bg.x)] >= 0; y += 8) bg.y = y + 0.5;
  s.send(ui::EventType::Press, bg);
  s.send(ui::EventType::Move, bg + glm::dvec2(4, 0));
  std::vector<double> ms, ov, comp;
  for (int r = 1; r <= opt.runs; ++r) {
    ms.push_back(s.send(ui::EventType::Move, bg + glm::dvec2(4.0 + 4.0 * r, 1.0 * r)));
    ov.push_back(s.f.timings.overview_ms);
    comp.push_back(s.f.timings.composite_ms);
  }
  const double med = median(ms);
  std::printf("rotate overview (preview, 1/%d resolution): %.1f ms a frame (median; overview %.1f, decorations + text "
              "+ composite %.1f), %.1f fps\n",
              1 << kPreviewShift, med, median(ov), median(comp), 1000.0 / med);
  csv.row({"rotate_preview", "", "", fmt(med), fmt(1000.0 / med), "", "", ""});
  const double refine = s.send(ui::EventType::Release, bg + glm::dvec2(4.0 + 4.0 * opt.runs, 1.0 * opt.runs));
  std::printf("end of the drag (full frame, laid out again): %.1f ms\n", refine);
  csv.row({"rotate_refine", "", "", fmt(refine), "", "", "", ""});

  // The same drag without previews: every frame at full resolution.
  s.send(ui::EventType::Press, bg);
  s.send(ui::EventType::Move, bg + glm::dvec2(-4, 0));
  const int full_runs = std::max(1, opt.runs / 2);
  ms.clear();
  for (int r = 1; r <= full_runs; ++r) {
    ui::InputEvent e;
    e.type = ui::EventType::Move;
    e.x = bg.x - 4.0 - 4.0 * r;
    e.y = bg.y;
    const auto t0 = Clock::now();
    s.c.handle(e, {&s.f, &s.fr});
    s.c.take_changed();
    s.fr.render_into(s.f, s.c.scene(), s.c.volumes());  // no preview
    ms.push_back(ms_since(t0));
  }
  const double full = median(ms);
  std::printf("rotate overview (full resolution, laid out each frame, for comparison): %.1f ms a frame, %.1f fps\n",
              full, 1000.0 / full);
  csv.row({"rotate_full", "", "", fmt(full), fmt(1000.0 / full), "", "", ""});
  if (!opt.csv.empty()) std::printf("wrote %s\n", opt.csv.c_str());
  return 0;
}

}  // namespace closeup::bench
