// closeup-bench layout: quality figures and time of the force layout for the
// demo scene and its hotspot session through the frame (labels and salient
// pixels hidden included) and for synthetic body scenes of 16 and 32
// closeups (these also without the fan-order repair), the coherence when one
// closeup is added, and the time of a full layout and of one drag step
// against the number of closeups (16 to 256), with fitted power laws.
#include <algorithm>
#include <cstdio>

#include "bench/bench_common.h"
#include "host/analysis/hotspots.h"
#include "host/frame/decoration_style.h"
#include "host/frame/labels.h"
#include "host/frame/layout_pass.h"
#include "host/frame/text_overlay.h"
#include "host/phantom/demo_scene.h"
#include "host/scene/closeup_geometry.h"
#include "layout/fan.h"
#include "layout/labels.h"
#include "layout/layout.h"
#include "layout/layout_session.h"
#include "layout/quality.h"
#include "layout/scenes.h"

namespace closeup::bench {

namespace {
void print_row(const char* name, size_t n, const layout::Quality& q, double added_disp, CsvWriter& csv) {
  std::printf("%-14s %3zu  overlap %6.2f px^2  outside %d  anchor mean %6.1f max %6.1f px  on body %5.1f%%  "
              "crossing fans %2d  +1 closeup moves others %5.1f px  layout %7.1f ms\n",
              name, n, q.overlap_area_px2, q.outside_image, q.mean_anchor_distance_px, q.max_anchor_distance_px,
              100.0 * q.foreground_fraction, q.crossing_fans, added_disp, q.layout_ms);
  csv.row({name, std::to_string(n), fmt(q.overlap_area_px2), std::to_string(q.outside_image),
           fmt(q.mean_anchor_distance_px), fmt(q.max_anchor_distance_px), fmt(q.foreground_fraction),
           std::to_string(q.crossing_fans), fmt(added_disp), fmt(q.layout_ms)});
}
// The label figures of a placement: pixels on the foreground, labels that
// touch their closeup, distance label box to closeup.
void print_labels(const char* name, const std::vector<glm::dvec2>& sizes, const std::vector<layout::Outline>& cs,
                  const std::vector<layout::PlacedLabel>& placed, int w, int h, const layout::LabelObstacles& obs) {
  const layout::LabelQuality q = layout::measure_labels(sizes, cs, placed, w, h, obs);
  std::printf("%-14s labels: %ld px on the foreground, over %d closeups %d labels %d fans %d marks, %d of %zu touch "
              "their closeup, distance mean %.1f max %.1f px\n",
              name, q.foreground_px, q.over_closeups, q.over_labels, q.over_fans, q.over_marks, q.touching,
              placed.size(), q.mean_distance_px, q.max_distance_px);
}

// Labels of a laid-out body scene: a typical label text per closeup, placed
// as the frame places them (layout/labels.h), off the body mask and the fans.
void body_labels(const char* name, const layout::Scene& sc, const layout::Result& r, int size) {
  const int font = label_font_px(size, size);
  std::vector<glm::dvec2> sizes;
  std::vector<layout::Outline> cs;
  layout::LabelObstacles obs;
  obs.foreground = sc.alpha.data();
  obs.threshold = kForegroundThreshold;
  for (const layout::Item& it : r.items) {
    cs.push_back(layout::outline_of(it));
    obs.fans.push_back(layout::fan_for(cs.back(), it.anchor_px));
    obs.anchors.push_back(it.anchor_px);
    sizes.push_back(glm::dvec2(text_box("CT+PT  2.0x  SUVmax 10.0", font)));
  }
  const auto placed = layout::place_labels(sizes, cs, size, size, decoration_style::kLabelSpacing, obs);
  print_labels(name, sizes, cs, placed, size, size, obs);
  // The same where a closeup shrinks to make room beside it for its label.
  std::vector<double> shrunk;
  const std::vector<layout::Outline> laid = cs;
  const auto roomy =
      layout::place_labels_making_room(sizes, cs, size, size, decoration_style::kLabelSpacing, obs, &shrunk);
  const long n_shrunk = std::count_if(shrunk.begin(), shrunk.end(), [](double f) { return f < 1.0; });
  long n_moved = 0;
  for (size_t i = 0; i < cs.size(); ++i) {
    n_moved += cs[i].center_px != laid[i].center_px ? 1 : 0;
    obs.fans[i] = layout::fan_for(cs[i], obs.anchors[i]);
  }
  std::printf("%-14s closeups making room for labels: %ld shrunk, %ld moved\n", name, n_shrunk, n_moved);
  print_labels(name, sizes, cs, roomy, size, size, obs);
}
// A scene through the whole frame (its overview gives the hull and the
// saliency map): its layout quality and its labels as the frame places
// them, closeups making room for them.
void frame_layout(const char* name, const Scene& s, const SceneVolumes& vols, FrameRenderer& fr, CsvWriter& csv) {
  const Frame f = fr.render(s, vols);
  print_row(name, s.closeups.size(), f.quality, 0.0, csv);
  std::printf("%-14s salient px hidden %ld\n", name, f.quality.salient_hidden_px);
  const int W = s.image.width, H = s.image.height;
  std::vector<std::string> texts;
  std::vector<glm::dvec2> sizes;
  std::vector<layout::Outline> cs;
  for (const Closeup& c : f.closeups) {
    texts.push_back(closeup_label(c, s, vols, closeup_magnification(c, f.camera)));
    sizes.push_back(glm::dvec2(text_box(texts.back(), label_font_px(W, H))));
    cs.push_back(screen_domain(c));
  }
  const std::vector<TextRun> runs = label_runs(texts, f.closeups, W, H, fr.foreground(), f.camera);
  std::vector<layout::PlacedLabel> placed;
  layout::LabelObstacles obs;
  obs.foreground = fr.foreground().data();
  obs.threshold = kForegroundThreshold;
  obs.marks = label_marks(f.camera, W, H);
  for (size_t i = 0; i < runs.size(); ++i) {
    sizes[i] = glm::dvec2(text_box(runs[i].text, label_font_px(W, H)));  // as placed: maybe wrapped
    layout::Outline box;
    box.shape = layout::Shape::Rect;
    box.center_px = runs[i].origin_px + 0.5 * sizes[i];
    box.half_px = 0.5 * sizes[i];
    const double gap = layout::gap_between(box, cs[i]).distance_px;
    placed.push_back({runs[i].origin_px, gap <= decoration_style::kLabelSpacing.side_px + 1e-6
                                             ? layout::LabelSide::Below : layout::LabelSide::Away});
    obs.fans.push_back(layout::fan_for(cs[i], f.camera.project(f.closeups[i].center_mm)));
  }
  print_labels(name, sizes, cs, placed, W, H, obs);
  int crossing = 0;
  for (size_t i = 0; i < obs.fans.size(); ++i)
    for (size_t j = i + 1; j < obs.fans.size(); ++j) crossing += layout::fans_cross(obs.fans[i], obs.fans[j]) ? 1 : 0;
  std::printf("%-14s crossing fans as drawn (after the labels' room): %d\n", name, crossing);
}

// The demo scene and the hotspot session (`closeup hotspots --out`) of its
// PET, at opt.size.
void demo_layout(const Options& opt, CsvWriter& csv) {
  const Phantom ph = make_phantom(opt.scale);
  PhantomFrame pf(ph);
  pf.vols.by_index[2] = std::make_unique<Volume>(ph.mr);
  Scene s = pf.scene;
  s.image = {opt.size, opt.size};
  ClContext cl(ClOptions{opt.device, opt.packet});
  FrameRenderer fr(cl);
  frame_layout("demo", s, pf.vols, fr, csv);
  // The demo plus 16 closeups at random points of the CT's central half
  // (3D DVR, 50 mm): 24 closeups, a crowded fresh layout.
  Scene crowded = pf.scene;
  crowded.image = {opt.size, opt.size};
  const Box3 box = ph.ct.world_bounds();
  layout::SceneRng rng(23);
  for (int k = 0; k < 16; ++k) {
    Closeup c;
    for (int a = 0; a < 3; ++a) c.center_mm[a] = box.lo[a] + (0.25 + 0.5 * rng.uniform()) * (box.hi[a] - box.lo[a]);
    c.rotation = overview_rotation(crowded.overview);
    c.kind = CloseupKind::Volume3D;
    c.style3d = Style3D::Dvr;
    c.volumes = {"CT"};
    c.size_mm = 50;
    crowded.closeups.push_back(c);
  }
  FrameRenderer fr_crowded(cl);
  frame_layout("demo+16", crowded, pf.vols, fr_crowded, csv);
  s.closeups = hotspot_closeups(find_hotspots(ph.pet), s, "PET");
  FrameRenderer fr_hot(cl);
  frame_layout("hotspots", s, pf.vols, fr_hot, csv);
}

}  // namespace

int bench_layout(const Options& opt) {
  CsvWriter csv(opt.csv, "scene,closeups,overlap_px2,outside,anchor_mean_px,anchor_max_px,foreground_frac,crossing_fans,added_displacement_px,layout_ms");
  std::printf("layout quality, %dx%d\n", opt.size, opt.size);
  demo_layout(opt, csv);
  for (int n : {16, 32}) {
    layout::Scene sc = layout::body_scene(n, 7, opt.size, opt.size, true);
    // Coherence: lay out n - 1, then add the last one starting from there.
    layout::Input first = sc.input;
    first.items.pop_back();
    const layout::Result before = layout::run_layout(first);
    layout::Input again = sc.input;
    for (size_t i = 0; i + 1 < again.items.size(); ++i) {
      again.items[i].center_px = before.items[i].center_px;
      again.items[i].has_position = true;
      again.items[i].squeeze = before.items[i].squeeze;  // as LayoutSession and the layout pass carry it
    }
    const layout::Result after = layout::run_layout(again);
    const double disp = layout::mean_displacement(before.items, after.items);
    const layout::Result full = layout::run_layout(sc.input);
    const layout::Quality q = layout::measure(full, opt.size, opt.size, sc.alpha.data(), 128);
    print_row(n == 16 ? "body-16" : "body-32", size_t(n), q, disp, csv);
    // The same scene without the fan-order repair, for comparison.
    layout::Input unordered = sc.input;
    unordered.params.fan_order = false;
    const layout::Result plain = layout::run_layout(unordered);
    const layout::Quality qp = layout::measure(plain, opt.size, opt.size, sc.alpha.data(), 128);
    std::printf("%-14s without fan order: crossing fans %2d  anchor mean %6.1f px  layout %7.1f ms\n",
                n == 16 ? "body-16" : "body-32", qp.crossing_fans, qp.mean_anchor_distance_px, qp.layout_ms);
    body_labels(n == 16 ? "body-16" : "body-32", sc, full, opt.size);
  }
  // Cost against the number of closeups: body scenes of n closeups, the
  // median of `runs` runs each (after one warm-up), default params; then
  // one viewer drag step (LayoutSession: move one closeup by 2% of the
  // image and relayout) at each count.
  std::printf("layout time vs closeups, %dx%d body scene (median of %d runs)\n", opt.size, opt.size, opt.runs);
  std::vector<double> counts, full_ms, drag_ms;
  const std::vector<int> sizes = opt.quick ? std::vector<int>{16, 32, 64} : std::vector<int>{16, 32, 64, 128, 256};
  for (int n : sizes) {
    layout::Scene sc = layout::body_scene(n, 7, opt.size, opt.size, true);
    layout::Result r;
    const double ms = warm_median_ms(opt.runs, [&] { r = layout::run_layout(sc.input); });
    const layout::Quality q = layout::measure(r, opt.size, opt.size, sc.alpha.data(), 128);
    layout::LayoutSession session(opt.size, opt.size);
    session.set_overview_hull(sc.input.overview_hull);
    // As the viewer starts a drag (ui/controller.cpp): every closeup where
    // the layout put it, at the size it has on screen.
    for (layout::Item it : r.items) {
      it.fixed_size = true;
      session.add(it);
    }
    const layout::LayoutSession::Handle h = session.handles()[0];
    double dir = 1.0;
    const double drag = warm_median_ms(opt.runs, [&] {
      dir = -dir;  // back and forth, so every step drags by the same amount
      session.move(h, session.item(h).center_px + glm::dvec2(dir * 0.02 * opt.size, 0.0));
      session.relayout();
    });
    counts.push_back(n);
    full_ms.push_back(ms);
    drag_ms.push_back(drag);
    std::printf("  %4d closeups  layout %8.1f ms  %4d steps%s  drag step %7.2f ms  fit scale %.3f  crossing fans %4d\n",
                n, ms, r.steps, r.settled ? "" : " (not settled)", drag, r.fit_scale, q.crossing_fans);
    // Where the last run's time went (layout.h Result::stage_ms).
    const layout::Result::StageMs& st = r.stage_ms;
    std::printf("        stages of the last run (%.1f ms): start %.1f  forces %.1f  Box2D %.1f  separation %.1f  "
                "fan order %.1f  saliency %.1f ms\n",
                r.ms, st.start, st.forces, st.box2d, st.separation, st.fan_order, st.saliency);
    csv.row({"scaling-" + std::to_string(n), std::to_string(n), fmt(q.overlap_area_px2), std::to_string(q.outside_image),
             fmt(q.mean_anchor_distance_px), fmt(q.max_anchor_distance_px), fmt(q.foreground_fraction),
             std::to_string(q.crossing_fans), "", fmt(ms)});
  }
  const Fit full = power_fit(counts, full_ms), step = power_fit(counts, drag_ms);
  std::printf("  fit: layout %.3g ms * n^%.2f, drag step %.3g ms * n^%.2f\n", full.a, full.b, step.a, step.b);
  if (!opt.csv.empty()) std::printf("wrote %s\n", opt.csv.c_str());
  return 0;
}

}  // namespace closeup::bench
