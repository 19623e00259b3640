// closeup-bench layout: quality figures and time of the force layout for the
// demo scene and for synthetic body scenes of 16 and 32 closeups, the
// coherence when one closeup is added, and the time against the number of
// closeups (50 to 5000).
#include <cstdio>

#include "bench/bench_common.h"
#include "host/phantom/demo_scene.h"
#include "layout/layout.h"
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
}  // namespace

int bench_layout(const Options& opt) {
  CsvWriter csv(opt.csv, "scene,closeups,overlap_px2,outside,anchor_mean_px,anchor_max_px,foreground_frac,crossing_fans,added_displacement_px,layout_ms");
  std::printf("layout quality, %dx%d\n", opt.size, opt.size);
  // The demo scene, through the whole frame (its overview gives the hull).
  {
    const Phantom ph = make_phantom(opt.scale);
    PhantomFrame pf(ph);
    pf.vols.by_index[2] = std::make_unique<Volume>(ph.mr);
    Scene s = pf.scene;
    s.image = {opt.size, opt.size};
    ClContext cl(ClOptions{opt.device, opt.packet});
    FrameRenderer fr(cl);
    const Frame f = fr.render(s, pf.vols);
    print_row("demo", s.closeups.size(), f.quality, 0.0, csv);
  }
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
    }
    const layout::Result after = layout::run_layout(again);
    const double disp = layout::mean_displacement(before.items, after.items);
    const layout::Result full = layout::run_layout(sc.input);
    const layout::Quality q = layout::measure(full, opt.size, opt.size, sc.alpha.data(), 128);
    print_row(n == 16 ? "body-16" : "body-32", size_t(n), q, disp, csv);
  }
  // Cost against the number of closeups (issue 15: it grew as n^2, 5000 ran
  // past 120 s): body scenes of n closeups, one run each, default params.
  std::printf("layout time vs closeups, %dx%d body scene\n", opt.size, opt.size);
  for (int n : {50, 200, 500, 1000, 5000}) {
    layout::Scene sc = layout::body_scene(n, 7, opt.size, opt.size, true);
    const layout::Result r = layout::run_layout(sc.input);
    const layout::Quality q = layout::measure(r, opt.size, opt.size, sc.alpha.data(), 128);
    std::printf("  %5d closeups  layout %9.1f ms  %5d steps%s  fit scale %.3f  overlap %.2f px^2\n", n, r.ms, r.steps,
                r.settled ? "" : " (not settled)", r.fit_scale, q.overlap_area_px2);
    csv.row({"scaling-" + std::to_string(n), std::to_string(n), fmt(q.overlap_area_px2), std::to_string(q.outside_image),
             fmt(q.mean_anchor_distance_px), fmt(q.max_anchor_distance_px), fmt(q.foreground_fraction),
             std::to_string(q.crossing_fans), "", fmt(r.ms)});
  }
  if (!opt.csv.empty()) std::printf("wrote %s\n", opt.csv.c_str());
  return 0;
}

}  // namespace closeup::bench
