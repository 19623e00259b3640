// closeup-bench insert: a closeup added to a laid-out set, as the viewer adds
// one at a double-click: where it starts and where it ends. For the demo
// scene and its hotspot session (the overview, its hull and the laid-out
// closeups from one frame each) and the synthetic body scenes of 16 and 32
// closeups, `--runs` insertions each (seeded: an anchor on a random
// foreground pixel, importance 0.2..1, a 3D closeup), every one into the same
// laid-out set: the new closeup's crossing fans and anchor distance at its
// start (the layout with no physics steps) and after the full layout, the
// crossings of the whole layout after, and how far the others moved; and
// how many of them had a free spot anywhere whose fan crosses none.
#include <algorithm>
#include <cstdio>
#include <string>

#include "bench/bench_common.h"
#include "host/analysis/hotspots.h"
#include "host/frame/layout_pass.h"
#include "host/scene/closeup_geometry.h"
#include "layout/fan.h"
#include "layout/fan_order.h"
#include "layout/geometry.h"
#include "layout/layout.h"
#include "layout/quality.h"
#include "layout/scenes.h"

namespace closeup::bench {

namespace {

// A laid-out set to add to: the input with every closeup at its place.
struct Base {
  std::string name;
  layout::Input input;
  std::vector<std::uint8_t> alpha;  // foreground mask (> threshold: body), width*height
  int threshold = 0;
  OverviewCamera camera;  // the frame's (frame bases only)
};

// The demo scene's frame (or its hotspot session's) as the viewer holds it
// after a frame: every closeup where the frame put it (adopt_layout), so
// the next layout pass starts from there (layout_item, not as shown).
Base frame_base(const char* name, Scene s, const SceneVolumes& vols, ClContext& cl) {
  FrameRenderer fr(cl);
  const Frame f = fr.render(s, vols);
  const int W = s.image.width, H = s.image.height;
  Base b;
  b.name = name;
  b.alpha = fr.foreground();
  b.threshold = kForegroundThreshold;
  b.camera = f.camera;
  b.input.width = W;
  b.input.height = H;
  b.input.overview_hull = layout::convex_hull_of_mask(b.alpha.data(), W, H, kForegroundThreshold);
  b.input.params = layout_params(s);
  for (size_t i = 0; i < f.closeups.size(); ++i) b.input.items.push_back(layout_item(f.closeups[i], f.camera, int(i), false));
  return b;
}

Base body_base(int n, int size) {
  const layout::Scene sc = layout::body_scene(n, 7, size, size, true);
  Base b;
  b.name = "body-" + std::to_string(n);
  b.alpha = sc.alpha;
  b.threshold = 128;
  b.input = sc.input;
  b.input.items = layout::run_layout(sc.input).items;  // has_position, squeeze as LayoutSession carries them
  return b;
}

// Crossings of item k's fan with every other item's, as drawn.
int crossings_of(const std::vector<layout::Item>& items, size_t k) {
  const layout::Fan fk = layout::fan_for(layout::outline_of(items[k]), items[k].anchor_px);
  int c = 0;
  for (size_t j = 0; j < items.size(); ++j)
    if (j != k) c += layout::fans_cross(fk, layout::fan_for(layout::outline_of(items[j]), items[j].anchor_px)) ? 1 : 0;
  return c;
}

int all_crossings(const std::vector<layout::Item>& items) {
  std::vector<layout::Outline> o;
  std::vector<glm::dvec2> a;
  for (const layout::Item& it : items) {
    o.push_back(layout::outline_of(it));
    a.push_back(it.anchor_px);
  }
  return layout::detail::crossing_pairs(o, a);
}

// Whether the last item (at its size) has a free spot anywhere in the image
// (8 px grid: inside, off the hull, off the others) where its fan crosses
// none of the others'.
bool crossing_free_spot(const Base& b, std::vector<layout::Item> items) {
  const size_t k = items.size() - 1;
  layout::Outline c = layout::outline_of(items[k]);
  const glm::dvec2 he = layout::half_extent(c);
  const std::vector<glm::dvec2> hull = layout::convex_hull(b.input.overview_hull);
  for (double y = he.y; y <= b.input.height - he.y; y += 8.0)
    for (double x = he.x; x <= b.input.width - he.x; x += 8.0) {
      c.center_px = {x, y};
      if (!hull.empty() && layout::gap_to_convex(c, hull).distance_px < 0.0) continue;
      bool free = true;
      for (size_t j = 0; j < k && free; ++j) free = layout::gap_between(c, layout::outline_of(items[j])).distance_px >= 0.0;
      if (!free) continue;
      items[k].center_px = c.center_px;
      if (crossings_of(items, k) == 0) return true;
    }
  return false;
}

struct Tally {
  int runs = 0, crossed_start = 0, crossed_after = 0, avoidable = 0;
  double start_cross = 0, after_cross = 0, start_dist = 0, after_dist = 0, total_after = 0, moved = 0, ms = 0;
  double start_dist_radii = 0, after_dist_radii = 0, start_ms = 0;
};

// One insertion: the new closeup at its start and after the layout.
struct Insertion {
  layout::Result start, after;
  int start_crossings = 0, after_crossings = 0;
  double start_px = 0, after_px = 0;  // anchor distance
};
Insertion insert_one(const Base& b, const layout::Item& extra) {
  layout::Input in = b.input;
  in.items.push_back(extra);
  layout::Input start = in;
  start.params.max_steps = 0;  // the start (and the separation) alone
  Insertion r;
  r.start = layout::run_layout(start);
  r.after = layout::run_layout(in);
  const size_t k = in.items.size() - 1;
  r.start_crossings = crossings_of(r.start.items, k);
  r.after_crossings = crossings_of(r.after.items, k);
  r.start_px = glm::distance(r.start.items[k].center_px, extra.anchor_px);
  r.after_px = glm::distance(r.after.items[k].center_px, extra.anchor_px);
  return r;
}

// The viewer's default closeup (ui default_closeup: importance 0.5, a 3D
// closeup of 60 mm) at a named organ of the demo, as a double-click adds it.
void insert_at_organ(const Base& b, const char* organ) {
  layout::Item extra;
  extra.shape = layout::Shape::Circle;
  extra.anchor_px = b.camera.project(phantom_organ_center_mm(organ));
  extra.importance = 0.5;
  extra.shows_radius_px = 0.5 * 60.0 / b.camera.pixel_mm;
  extra.id = int(b.input.items.size());
  const Insertion r = insert_one(b, extra);
  std::printf("%-9s + %-6s new fan crossing: start %d  after %d  anchor distance start %6.1f px  after %6.1f px  "
              "all crossings after %d\n",
              b.name.c_str(), organ, r.start_crossings, r.after_crossings, r.start_px, r.after_px,
              all_crossings(r.after.items));
}

void insert_into(const Base& b, int runs, std::uint64_t seed, CsvWriter& csv) {
  const int W = b.input.width, H = b.input.height;
  std::vector<int> body;
  for (int p = 0; p < W * H; ++p)
    if (b.alpha[size_t(p)] > b.threshold) body.push_back(p);
  const int base_crossings = all_crossings(b.input.items);
  layout::SceneRng rng(seed);
  Tally t;
  for (int r = 0; r < runs && !body.empty(); ++r) {
    const int p = body[std::min(body.size() - 1, size_t(rng.uniform() * double(body.size())))];
    layout::Item extra;
    extra.shape = layout::Shape::Circle;
    extra.anchor_px = glm::dvec2(p % W + 0.5, p / W + 0.5);
    extra.importance = 0.2 + 0.8 * rng.uniform();
    extra.id = int(b.input.items.size());
    const Insertion ins = insert_one(b, extra);
    const layout::Result& s = ins.start;
    const layout::Result& a = ins.after;
    const size_t k = b.input.items.size();
    const double radius = std::max(1.0, a.items[k].radius_px);
    const int cs = ins.start_crossings, ca = ins.after_crossings;
    const double ds = ins.start_px, da = ins.after_px;
    std::vector<layout::Item> others(a.items.begin(), a.items.end() - 1);
    const double moved = layout::mean_displacement(b.input.items, others);
    const bool avoidable = cs == 0 || crossing_free_spot(b, s.items);
    ++t.runs;
    t.crossed_start += cs > 0 ? 1 : 0;
    t.avoidable += avoidable ? 1 : 0;
    t.crossed_after += ca > 0 ? 1 : 0;
    t.start_cross += cs;
    t.after_cross += ca;
    t.start_dist += ds;
    t.after_dist += da;
    t.start_dist_radii += ds / std::max(1.0, s.items[k].radius_px);
    t.after_dist_radii += da / radius;
    t.total_after += all_crossings(a.items);
    t.moved += moved;
    t.ms += a.ms;
    t.start_ms += a.stage_ms.start;
    csv.row({b.name, std::to_string(r), std::to_string(avoidable ? 1 : 0), std::to_string(cs), std::to_string(ca), fmt(ds), fmt(da),
             std::to_string(all_crossings(a.items)), fmt(moved), fmt(a.ms)});
  }
  const double n = std::max(1, t.runs);
  std::printf("%-9s %2zu+1  %3d insertions (%3d with a free spot crossing no fan)  new fan crossing: start %3d (mean %.2f)  after %3d (mean %.2f)  "
              "anchor distance start %6.1f px (%.2f radii)  after %6.1f px (%.2f radii)  "
              "all crossings %d -> %.2f  others moved %5.1f px  layout %6.1f ms (start %.2f ms)\n",
              b.name.c_str(), b.input.items.size(), t.runs, t.avoidable, t.crossed_start, t.start_cross / n, t.crossed_after,
              t.after_cross / n, t.start_dist / n, t.start_dist_radii / n, t.after_dist / n, t.after_dist_radii / n,
              base_crossings, t.total_after / n, t.moved / n, t.ms / n, t.start_ms / n);
}

}  // namespace

int bench_insert(const Options& opt) {
  CsvWriter csv(opt.csv, "scene,run,crossing_free_spot,start_crossings,after_crossings,start_anchor_px,after_anchor_px,"
                         "all_crossings_after,others_moved_px,layout_ms");
  std::printf("one closeup added to a laid-out set, %dx%d, %d insertions per scene (means per insertion)\n", opt.size,
              opt.size, opt.runs);
  const Phantom ph = make_phantom(opt.scale);
  PhantomFrame pf(ph);
  pf.vols.by_index[2] = std::make_unique<Volume>(ph.mr);  // the demo's MR closeup
  ClContext cl(ClOptions{opt.device, opt.packet});
  Scene s = pf.scene;
  s.image = {opt.size, opt.size};
  std::vector<Base> bases;
  bases.push_back(frame_base("demo", s, pf.vols, cl));
  s.closeups = hotspot_closeups(find_hotspots(ph.pet), s, "PET");
  bases.push_back(frame_base("hotspots", s, pf.vols, cl));
  bases.push_back(body_base(16, opt.size));
  bases.push_back(body_base(32, opt.size));
  for (const char* organ : {"heart", "liver", "bladder", "brain"}) insert_at_organ(bases[0], organ);
  for (size_t i = 0; i < bases.size(); ++i) insert_into(bases[i], opt.runs, 101 + i, csv);
  return 0;
}

}  // namespace closeup::bench
