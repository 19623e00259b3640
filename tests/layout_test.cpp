// The force layout (paper 3.2), its interaction API (3.3) and its quality
// figures: no overlaps, nothing outside the image, no NaN, deterministic,
// coherent, importance-weighted, pinned closeups stay.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <ios>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "host/frame/frame.h"
#include "layout/fan.h"
#include "layout/fan_order.h"
#include "layout/layout.h"
#include "layout/layout_session.h"
#include "layout/quality.h"
#include "layout/saliency.h"
#include "layout/scenes.h"
#include "tests/test_device.h"
#include "tests/test_scenes.h"

namespace closeup::layout {
namespace {

bool finite(glm::dvec2 v) { return std::isfinite(v.x) && std::isfinite(v.y); }

// A body silhouette: `vertices` points on the ellipse of semi-axes `radii`
// about `centre` (px).
std::vector<glm::dvec2> ellipse_hull(glm::dvec2 centre, glm::dvec2 radii, int vertices) {
  std::vector<glm::dvec2> hull;
  for (int k = 0; k < vertices; ++k) {
    const double t = k * 2.0 * std::numbers::pi / vertices;
    hull.push_back(centre + glm::dvec2(radii.x * std::cos(t), radii.y * std::sin(t)));
  }
  return hull;
}

// The guarantees every layout must meet, whatever the scene.
void expect_valid(int width, int height, const Result& r, const std::string& what) {
  for (std::size_t i = 0; i < r.items.size(); ++i) {
    const Item& it = r.items[i];
    ASSERT_TRUE(finite(it.center_px) && std::isfinite(it.radius_px) && finite(it.size_px))
        << what << " item " << i;
    EXPECT_TRUE(it.has_position);
    EXPECT_GT(it.squeeze, 0.0);
    EXPECT_LE(it.squeeze, 1.0);
    EXPECT_GE(gap_to_image(outline_of(it), width, height).distance_px, -1e-9)
        << what << " item " << i << " leaves the image";
  }
  const Quality q = measure(r, width, height);
  EXPECT_EQ(q.outside_image, 0) << what;
  EXPECT_EQ(q.overlap_area_px2, 0.0) << what;
  if (r.items.size() >= 2) {
    EXPECT_GE(q.min_gap_px, 0.0) << what;
  }
}

void expect_valid(const Input& in, const Result& r, const std::string& what) {
  ASSERT_EQ(r.items.size(), in.items.size()) << what;
  for (std::size_t i = 0; i < r.items.size(); ++i) EXPECT_EQ(r.items[i].id, in.items[i].id) << what;
  expect_valid(in.width, in.height, r, what);
}

std::uint64_t hash_positions(const Result& r) {
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a over the bits
  auto mix = [&](double v) {
    std::uint64_t b;
    std::memcpy(&b, &v, sizeof b);
    for (int k = 0; k < 8; ++k) {
      h ^= (b >> (8 * k)) & 0xff;
      h *= 1099511628211ull;
    }
  };
  for (const Item& it : r.items) {
    mix(it.center_px.x);
    mix(it.center_px.y);
    mix(it.radius_px);
    mix(it.size_px.x);
    mix(it.size_px.y);
  }
  return h;
}

TEST(LayoutSize, ImportanceMapsMonotonicallyBetweenMinAndMax) {
  const Params p;
  EXPECT_NEAR(size_for_importance(0.0, 1024, 768, p), p.min_size_frac * 768, 1e-12);
  EXPECT_NEAR(size_for_importance(1.0, 1024, 768, p), p.max_size_frac * 768, 1e-12);
  double prev = 0.0;
  for (int k = 1; k <= 100; ++k) {
    const double s = size_for_importance(k / 100.0, 1024, 768, p);
    EXPECT_GT(s, prev);
    prev = s;
  }
  // Sizes scale with the image.
  EXPECT_NEAR(size_for_importance(0.5, 2048, 1536, p), 2.0 * size_for_importance(0.5, 1024, 768, p), 1e-9);
  // A rectangle has the circle's area and the requested aspect.
  Item c, r;
  c.importance = r.importance = 0.7;
  r.shape = Shape::Rect;
  r.aspect = 1.6;
  c = sized(c, 1024, 1024, p);
  r = sized(r, 1024, 1024, p);
  EXPECT_NEAR(r.size_px.x * r.size_px.y, std::numbers::pi * c.radius_px * c.radius_px, 1e-9);
  EXPECT_NEAR(r.size_px.x / r.size_px.y, 1.6, 1e-12);
  // A fixed size is kept.
  Item f;
  f.fixed_size = true;
  f.radius_px = 33.0;
  EXPECT_EQ(sized(f, 1024, 1024, p).radius_px, 33.0);
}

TEST(Layout, RandomScenesOfOneToFortyNeverOverlapNorLeaveTheImage) {
  for (int n = 1; n <= 40; ++n) {
    const bool body = n % 2 == 1;  // alternate: with and without an overview silhouette
    Scene s = body_scene(n, 1000 + n, 512, 512, body);
    const Result r = run_layout(s.input);
    expect_valid(s.input, r, "n=" + std::to_string(n) + (body ? " body" : " no body"));
  }
}

TEST(Layout, AllAnchorsAtOnePoint) {
  for (const bool body : {true, false}) {
    Scene s = body_scene(24, 5, 512, 512, body);
    for (Item& it : s.input.items) it.anchor_px = {256.0, 256.0};
    const Result r = run_layout(s.input);
    expect_valid(s.input, r, body ? "body" : "no body");
    // They spread out: no two centres coincide.
    for (std::size_t i = 0; i < r.items.size(); ++i)
      for (std::size_t j = i + 1; j < r.items.size(); ++j)
        EXPECT_GT(glm::distance(r.items[i].center_px, r.items[j].center_px), 1.0);
  }
}

TEST(Layout, CloseupsTooLargeForTheFreeSpaceShrinkButStayValid) {
  Scene s = body_scene(30, 8, 400, 300, true);
  for (Item& it : s.input.items) {
    it.fixed_size = true;
    it.radius_px = 150.0;  // each alone nearly fills the image
    it.size_px = {260.0, 220.0};
  }
  const Result r = run_layout(s.input);
  expect_valid(s.input, r, "oversized");
  EXPECT_LT(r.fit_scale, 0.5);
  for (const Item& it : r.items) {
    EXPECT_GT(it.shape == Shape::Circle ? it.radius_px : it.size_px.x, 0.5) << "collapsed";
    EXPECT_LT(it.shape == Shape::Circle ? it.radius_px : it.size_px.x, 150.0);
  }
  // Degenerate input: everything at one anchor, no steps at all, the
  // separation pass alone must make room.
  Scene t = body_scene(12, 2, 300, 300, false);
  for (Item& it : t.input.items) {
    it.anchor_px = {150.0, 150.0};
    it.center_px = {150.0, 150.0};
    it.has_position = true;
  }
  t.input.params.max_steps = 0;
  expect_valid(t.input, run_layout(t.input), "coincident, no physics");
}

// The hash of body_scene(24, 42) after layout, as Box2D's own determinism
// test stores its hash: the layout must give these very positions on every
// run, build and machine (the build uses -ffp-contract=off for that). A
// change to the force model, the parameters, the scene generator or Box2D
// changes it; such a change must be deliberate: check the layout figures
// (closeup-bench layout), then regenerate by running this test and copying
// the hash it reports.
constexpr std::uint64_t kBodyScene24Seed42Hash = 0x4f59dee274ee6474ull;

// The hinted distance to the silhouette (the force loop keeps each
// closeup's nearest edge from step to step) against a reference written
// here: the nearest point over all edges, signed by the side of every edge.
TEST(Layout, HintedSilhouetteDistanceMatchesEveryEdge) {
  const std::vector<glm::dvec2> hull = convex_hull(ellipse_hull({512, 512}, {230, 410}, 48));
  SceneRng rng(5);
  std::size_t hint = SIZE_MAX;
  glm::dvec2 p(0.0, 0.0);
  for (int k = 0; k < 4000; ++k) {
    // A walk of small steps (the hint mostly holds) with a jump now and then.
    p = k % 97 == 0 ? glm::dvec2(1024.0 * rng.uniform(), 1024.0 * rng.uniform())
                    : glm::clamp(p + glm::dvec2(8.0 * rng.uniform() - 4.0, 8.0 * rng.uniform() - 4.0), 0.0, 1024.0);
    double best = std::numeric_limits<double>::infinity();
    bool inside = true;
    for (std::size_t i = 0; i < hull.size(); ++i) {
      const glm::dvec2 a = hull[i], b = hull[(i + 1) % hull.size()], e = b - a;
      const double t = std::clamp(glm::dot(p - a, e) / glm::dot(e, e), 0.0, 1.0);
      best = std::min(best, glm::length(p - (a + t * e)));
      inside = inside && e.x * (p.y - a.y) - e.y * (p.x - a.x) >= 0.0;
    }
    const PolygonDistance d = distance_to_convex(hull, p, hint);
    ASSERT_NEAR(d.distance_px, inside ? -best : best, 1e-9) << "point " << p.x << ", " << p.y;
    ASSERT_LT(hint, hull.size());
    const PolygonDistance plain = distance_to_convex(hull, p);
    EXPECT_NEAR(glm::length(d.outward - plain.outward), 0.0, 1e-9);
  }
}

TEST(Layout, DeterministicBitForBit) {
  Scene s = body_scene(24, 42);
  const Result a = run_layout(s.input);
  const Result b = run_layout(s.input);
  EXPECT_EQ(hash_positions(a), kBodyScene24Seed42Hash)
      << std::hex << "layout changed: new hash 0x" << hash_positions(a) << " (see kBodyScene24Seed42Hash)";
  EXPECT_EQ(hash_positions(a), hash_positions(b));
  EXPECT_EQ(a.steps, b.steps);
  // The same through the interaction API.
  LayoutSession session(s.input.width, s.input.height);
  session.set_overview_hull(s.input.overview_hull);
  for (const Item& it : s.input.items) session.add(it);
  const Result c = session.relayout();
  EXPECT_EQ(hash_positions(a), hash_positions(c));
  // And a different scene hashes differently (the hash sees the positions).
  EXPECT_NE(hash_positions(a), hash_positions(run_layout(body_scene(24, 43).input)));
}

// A disc of `value` (radius r px about c) in a w x h intensity map.
void paint_disc(std::vector<std::uint8_t>& map, int w, glm::dvec2 c, double r, std::uint8_t value) {
  const int h = int(map.size()) / w;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (glm::distance(glm::dvec2(x + 0.5, y + 0.5), c) < r) map[std::size_t(y) * w + x] = value;
}

// Pixels of `map` above kSalientLevel inside the closeup's outline, counted
// here pixel by pixel (not through SaliencyCost).
long salient_inside(const std::vector<std::uint8_t>& map, int w, const Outline& o) {
  long n = 0;
  const int h = int(map.size()) / w;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      n += map[std::size_t(y) * w + x] > kSalientLevel && signed_distance(o, {x + 0.5, y + 0.5}) < 0.0 ? 1 : 0;
  return n;
}

// A closeup that would sit on a bright spot it does not show (the spot lies
// beside its anchor, outside the disc it magnifies) moves off it; the
// quality figure counts the hidden pixels.
TEST(Saliency, ABrightSpotNoCloseupShowsStaysUncovered) {
  Input in;
  in.width = in.height = 512;
  Item a;
  a.anchor_px = {200.0, 256.0};
  a.fixed_size = true;
  a.radius_px = 50.0;
  a.shows_radius_px = 10.0;
  in.items = {a};
  std::vector<std::uint8_t> map(512 * 512, 40);  // dim body everywhere
  paint_disc(map, 512, {230.0, 256.0}, 8.0, 250);  // the spot: 30 px right of the anchor
  const Result plain = run_layout(in);
  ASSERT_GT(salient_inside(map, 512, outline_of(plain.items[0])), 0) << "without the map the closeup hides the spot";
  in.saliency = map;
  const Result r = run_layout(in);
  expect_valid(512, 512, r, "saliency");
  EXPECT_EQ(salient_inside(map, 512, outline_of(r.items[0])), 0);
  EXPECT_EQ(measure(r, 512, 512, nullptr, 0, map).salient_hidden_px, 0);
  EXPECT_GT(measure(plain, 512, 512, nullptr, 0, map).salient_hidden_px, 0);
  // It stays near its anchor: within its size plus the spot's.
  EXPECT_LT(glm::distance(r.items[0].center_px, a.anchor_px), 2.0 * 50.0 + 8.0 + 10.0);
}

// A bright spot that a closeup shows (inside the disc about its anchor)
// costs nothing to cover: SaliencyCost zeroes it, the layout leaves it.
TEST(Saliency, ASpotACloseupShowsCostsNothing) {
  std::vector<std::uint8_t> map(100 * 100, 0);
  paint_disc(map, 100, {50.0, 50.0}, 5.0, 255);
  Outline o;
  o.shape = Shape::Circle;
  o.center_px = {50.0, 50.0};
  o.radius_px = 20.0;
  const SaliencyCost none(map, 100, 100, {});
  EXPECT_EQ(none.hidden_pixels(o), salient_inside(map, 100, o));
  EXPECT_NEAR(none.hidden(o), double(salient_inside(map, 100, o)) * (255 - kSalientLevel), 1e-9);
  const SaliencyCost shown(map, 100, 100, {{{50.0, 50.0}, 6.0}});
  EXPECT_EQ(shown.hidden_pixels(o), 0);
  // A rectangle: the same count as its pixel centres say.
  Outline r;
  r.shape = Shape::Rect;
  r.center_px = {47.3, 52.1};
  r.half_px = {4.2, 7.9};
  EXPECT_EQ(none.hidden_pixels(r), salient_inside(map, 100, r));
}

TEST(Layout, SettlesHalfwayBetweenImageBorderAndOverview) {
  // One closeup, no anchor pull: the centering force alone puts it halfway
  // between the overview's right edge (x = 562) and the image border (x = 1024).
  Input in;
  in.width = 1024;
  in.height = 512;
  in.overview_hull = {{462.0, 20.0}, {562.0, 20.0}, {562.0, 492.0}, {462.0, 492.0}};
  in.params.c_a = 0.0;
  Item it;
  it.anchor_px = {700.0, 256.0};
  it.fixed_size = true;
  it.radius_px = 50.0;
  in.items = {it};
  const Result r = run_layout(in);
  EXPECT_TRUE(r.settled);
  const Outline o = outline_of(r.items[0]);
  const double to_overview = o.center_px.x - o.radius_px - 562.0;
  const double to_border = 1024.0 - o.center_px.x - o.radius_px;
  EXPECT_NEAR(to_overview, to_border, 2.0);  // px; Box2D float precision and settle threshold
}

TEST(Layout, AddingOneCloseupMovesTheOthersLittle) {
  const double diag = std::hypot(1024.0, 1024.0);
  double coherent_sum = 0.0, scratch_sum = 0.0;
  for (const int n : {12, 24}) {
    for (const std::uint64_t seed : {1u, 2u, 3u}) {
      Scene s = body_scene(n + 1, seed);
      const Item extra = s.input.items.back();
      s.input.items.pop_back();
      const Result before = run_layout(s.input);
      // Coherent: the others start where they are.
      Input add = s.input;
      add.items = before.items;
      add.items.push_back(extra);
      const Result coherent = run_layout(add);
      expect_valid(add, coherent, "after adding");
      const double moved = mean_displacement(before.items, coherent.items);
      EXPECT_LT(moved, 0.04 * diag) << "n=" << n << " seed=" << seed;
      // From scratch, for comparison.
      Input fresh = s.input;
      fresh.items.push_back(extra);
      scratch_sum += mean_displacement(before.items, run_layout(fresh).items);
      coherent_sum += moved;
      // Re-running an unchanged layout moves it hardly at all (a few px
      // where a jam had to be relieved, ~0.1 px elsewhere).
      Input again = s.input;
      again.items = before.items;
      EXPECT_LT(mean_displacement(before.items, run_layout(again).items), 0.006 * diag);
    }
  }
  EXPECT_LT(coherent_sum, 0.6 * scratch_sum);
}

// Crossings of a fan with the fans of these items, as drawn.
int crossings_with(const Fan& f, const std::vector<Item>& items) {
  int c = 0;
  for (const Item& it : items) c += fans_cross(f, fan_for(outline_of(it), it.anchor_px)) ? 1 : 0;
  return c;
}

// A closeup added to a laid-out set starts beside its anchor where its fan
// crosses no other. Found here by brute force on a 4 px grid: the free
// spots (inside the image, off the overview's hull, off the other
// closeups), the nearest one to the anchor and the nearest whose fan
// crosses none of the others'. Where the nearest free spot crosses none,
// the start lies within 1.5 of its radii of it; where a crossing-free spot
// lies within reach (four radii beyond the nearest free spot, less half a
// radius for the grids), the start crosses none and is at most half a
// radius farther from the anchor than that spot; else it crosses no more
// than the nearest free spot and stays within reach. max_steps = 0 shows
// the start (the separation still runs). Some of these scenes' nearest
// free spot crosses (where the search without fans started).
TEST(Layout, AddedCloseupStartsNearItsAnchorWhereItsFanCrossesNone) {
  int checked = 0, nearest_crossed = 0;
  for (const int n : {8, 12, 16}) {
    for (std::uint64_t seed = 1; seed <= 16; ++seed) {
      Scene s = body_scene(n + 1, seed);
      const Item extra = s.input.items.back();
      s.input.items.pop_back();
      const Result before = run_layout(s.input);
      Input add = s.input;
      add.items = before.items;
      add.items.push_back(extra);
      add.params.max_steps = 0;
      const Outline started = outline_of(run_layout(add).items.back());
      double nearest = std::numeric_limits<double>::infinity(), nearest_free_of_fans = nearest;
      glm::dvec2 spot(0.0);
      int spot_crossings = 0;
      const glm::dvec2 he = half_extent(started);
      for (double y = he.y; y <= 1024.0 - he.y; y += 8.0)
        for (double x = he.x; x <= 1024.0 - he.x; x += 8.0) {
          Outline c = started;
          c.center_px = {x, y};
          const double d = glm::distance(c.center_px, extra.anchor_px);
          if (d >= nearest && d >= nearest_free_of_fans) continue;
          if (gap_to_convex(c, s.input.overview_hull).distance_px < 0.0) continue;
          bool free = true;
          for (const Item& it : before.items) free = free && gap_between(c, outline_of(it)).distance_px >= 0.0;
          if (!free) continue;
          const int crossings = crossings_with(fan_for(c, extra.anchor_px), before.items);
          if (d < nearest) {
            nearest = d;
            spot = c.center_px;
            spot_crossings = crossings;
          }
          if (crossings == 0) nearest_free_of_fans = std::min(nearest_free_of_fans, d);
        }
      if (!std::isfinite(nearest)) continue;  // no free spot at all
      ++checked;
      const std::string what = "n=" + std::to_string(n) + " seed=" + std::to_string(seed);
      const double radius = std::sqrt(area(started) / std::numbers::pi);
      const double start_d = glm::distance(started.center_px, extra.anchor_px);
      const int start_crossings = crossings_with(fan_for(started, extra.anchor_px), before.items);
      if (spot_crossings == 0) {
        EXPECT_LE(glm::distance(started.center_px, spot), 1.5 * radius) << what;
      } else if (nearest_free_of_fans <= nearest + 3.5 * radius) {
        ++nearest_crossed;
        EXPECT_EQ(start_crossings, 0) << what;
        EXPECT_LE(start_d, nearest_free_of_fans + 0.5 * radius) << what;
      } else {
        EXPECT_LE(start_crossings, spot_crossings) << what;
        EXPECT_LE(start_d, nearest + 4.5 * radius) << what;
      }
    }
  }
  EXPECT_GE(checked, 16);
  EXPECT_GE(nearest_crossed, 1);
}

// The viewer's path: a laid-out session, one closeup added (no position)
// and laid out again. In these seeded scenes the free spot nearest the new
// anchor crosses a fan while a crossing-free one lies within reach (found by
// the brute force above): the new closeup ends crossing no fan, the layout
// stays valid, and the others move little.
TEST(LayoutSession, AnAddedCloseupEndsWhereItsFanCrossesNone) {
  const std::pair<int, std::uint64_t> scenes[] = {{8, 14}, {8, 15}, {12, 10}, {12, 11}, {12, 14}};
  for (const auto& [n, seed] : scenes) {
    Scene s = body_scene(n + 1, seed);
    const Item extra = s.input.items.back();
    s.input.items.pop_back();
    LayoutSession session(s.input.width, s.input.height);
    session.set_overview_hull(s.input.overview_hull);
    for (const Item& it : s.input.items) session.add(it);
    const std::vector<Item> before = session.relayout().items;
    const LayoutSession::Handle h = session.add(extra);
    const Result& r = session.relayout();
    const std::string what = "n=" + std::to_string(n) + " seed=" + std::to_string(seed);
    expect_valid(s.input.width, s.input.height, r, what);
    std::vector<Item> others;
    const Item* added = nullptr;
    for (const Item& it : r.items) {
      if (it.id == h) added = &it;
      else others.push_back(it);
    }
    ASSERT_NE(added, nullptr) << what;
    EXPECT_EQ(crossings_with(fan_for(outline_of(*added), added->anchor_px), others), 0) << what;
    EXPECT_LT(mean_displacement(before, others), 0.04 * std::hypot(1024.0, 1024.0)) << what;
  }
}

TEST(Layout, MoreImportantCloseupsEndNearerTheirAnchorsWhenCrowded) {
  for (const bool body : {false, true}) {
    // 16 equal closeups (so only the forces differ) with one shared anchor.
    Input in;
    in.width = in.height = 512;
    if (body) in.overview_hull = ellipse_hull({256.0, 256.0}, {100.0, 180.0}, 64);
    for (int i = 0; i < 16; ++i) {
      Item it;
      it.anchor_px = {256.0, 256.0};
      it.importance = 0.1 + 0.9 * ((i * 7) % 16) / 15.0;  // shuffled
      it.fixed_size = true;
      it.radius_px = 45.0;
      in.items.push_back(it);
    }
    const Result r = run_layout(in);
    expect_valid(in, r, "crowd");
    double hi = 0.0, lo = 0.0;
    for (const Item& it : r.items) (it.importance > 0.55 ? hi : lo) += glm::distance(it.anchor_px, it.center_px);
    EXPECT_LT(hi, 0.9 * lo) << (body ? "with body" : "without body");
    // The most important one is nearer than the least important one.
    const Item* most = &r.items[0];
    const Item* least = &r.items[0];
    for (const Item& it : r.items) {
      if (it.importance > most->importance) most = &it;
      if (it.importance < least->importance) least = &it;
    }
    EXPECT_LT(glm::distance(most->anchor_px, most->center_px), glm::distance(least->anchor_px, least->center_px));
  }
}

TEST(Layout, PinnedCloseupsStayWhereTheyWerePut) {
  Scene s = body_scene(16, 4);
  s.input.items[3].pinned = true;
  s.input.items[3].center_px = {120.0, 130.0};
  s.input.items[9].pinned = true;
  s.input.items[9].center_px = {900.0, 880.0};
  const Result r = run_layout(s.input);
  expect_valid(s.input, r, "pinned");
  EXPECT_EQ(r.items[3].center_px, glm::dvec2(120.0, 130.0));
  EXPECT_EQ(r.items[9].center_px, glm::dvec2(900.0, 880.0));
  EXPECT_TRUE(r.items[3].pinned);
}

TEST(Layout, BadInputIsOneClearError) {
  auto message = [](const Input& in) {
    try {
      run_layout(in);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  Scene s = body_scene(3, 1, 256, 256);
  Input in = s.input;
  in.items[1].importance = 1.5;
  EXPECT_NE(message(in).find("items[1].importance"), std::string::npos) << message(in);
  in = s.input;
  in.items[2].anchor_px.x = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message(in).find("items[2].anchor_px"), std::string::npos);
  in = s.input;
  in.width = 0;
  EXPECT_NE(message(in).find("image size"), std::string::npos);
  in = s.input;
  in.items[0].fixed_size = true;
  in.items[0].radius_px = 0.0;
  in.items[0].shape = Shape::Circle;
  EXPECT_NE(message(in).find("items[0].radius_px"), std::string::npos);
  in = s.input;
  in.items[0].shape = Shape::Rect;
  in.items[0].aspect = -1.0;
  EXPECT_NE(message(in).find("items[0].aspect"), std::string::npos);
  // No items at all is fine.
  in = s.input;
  in.items.clear();
  EXPECT_TRUE(run_layout(in).items.empty());
}

TEST(LayoutSession, MovePushesTheOthersAsideAndPins) {
  Scene s = body_scene(14, 6);
  LayoutSession session(s.input.width, s.input.height);
  session.set_overview_hull(s.input.overview_hull);
  std::vector<LayoutSession::Handle> h;
  for (const Item& it : s.input.items) h.push_back(session.add(it));
  const Result before = session.relayout();
  // Drag closeup 0 onto closeup 5's place.
  const glm::dvec2 target = session.item(h[5]).center_px;
  session.move(h[0], target);
  const Result& after = session.relayout();
  expect_valid(s.input.width, s.input.height, after, "after move");
  EXPECT_EQ(after.items[0].center_px, target);
  EXPECT_TRUE(session.item(h[0]).pinned);
  EXPECT_GT(glm::distance(after.items[5].center_px, target), 1.0);  // pushed aside
  // Unpinned, it may move again; pinned, a relayout keeps it.
  const Result& again = session.relayout();
  EXPECT_EQ(again.items[0].center_px, target);
  session.pin(h[0], false);
  EXPECT_FALSE(session.item(h[0]).pinned);
  (void)before;
}

TEST(LayoutSession, ResizeImportanceRemoveAndHandles) {
  Scene s = body_scene(8, 12, 800, 600);
  LayoutSession session(800, 600);
  session.set_overview_hull(s.input.overview_hull);
  std::vector<LayoutSession::Handle> h;
  for (const Item& it : s.input.items) h.push_back(session.add(it));
  session.relayout();
  const Item c0 = session.result().items[2];
  session.resize(h[2], 0.5);
  EXPECT_TRUE(session.item(h[2]).fixed_size);
  const Result& r1 = session.relayout();
  expect_valid(800, 600, r1, "after resize");
  EXPECT_NEAR(r1.items[2].size_px.x, 0.5 * c0.size_px.x, 1e-9 * c0.size_px.x);
  // Importance: size follows it again, larger for more importance.
  session.set_importance(h[2], 1.0);
  const double big = session.relayout().items[2].size_px.x;
  session.set_importance(h[2], 0.2);
  const double small = session.relayout().items[2].size_px.x;
  EXPECT_GT(big, small);
  // Remove keeps the other handles valid and in order.
  session.remove(h[4]);
  EXPECT_FALSE(session.contains(h[4]));
  const std::vector<LayoutSession::Handle> left = session.handles();
  ASSERT_EQ(left.size(), 7u);
  EXPECT_EQ(left[4], h[5]);
  const Result& r2 = session.relayout();
  EXPECT_EQ(r2.items[4].id, h[5]);
  EXPECT_THROW(session.move(h[4], {1.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(session.resize(h[1], 0.0), std::invalid_argument);
  session.set_importance(h[1], 2.0);  // invalid: reported by the next relayout, naming the field
  EXPECT_THROW(session.relayout(), std::invalid_argument);
}

TEST(LayoutQuality, FiguresOfAKnownLayout) {
  // Two circles overlapping by a known lens, one rectangle half outside,
  // fans whose axes cross.
  std::vector<Item> items(3);
  items[0].center_px = {100.0, 100.0};
  items[0].radius_px = 20.0;
  items[0].anchor_px = {200.0, 200.0};
  items[1].center_px = {120.0, 100.0};
  items[1].radius_px = 20.0;
  items[1].anchor_px = {20.0, 200.0};
  items[2].shape = Shape::Rect;
  items[2].center_px = {300.0, 5.0};
  items[2].size_px = {40.0, 30.0};
  items[2].anchor_px = {300.0, 100.0};
  // Mask: top half of a 400x300 image is foreground.
  std::vector<std::uint8_t> alpha(400 * 300, 0);
  for (int y = 0; y < 150; ++y)
    for (int x = 0; x < 400; ++x) alpha[y * 400 + x] = 255;
  const Quality q = measure(items, 400, 300, alpha.data(), 0);
  // Lens of two r = 20 circles 20 apart: r^2 (2 pi / 3 - sqrt(3) / 2).
  EXPECT_NEAR(q.overlap_area_px2, 400.0 * (2.0 * std::numbers::pi / 3.0 - std::sqrt(3.0) / 2.0), 1e-9);
  EXPECT_NEAR(q.min_gap_px, -20.0, 1e-12);
  EXPECT_EQ(q.outside_image, 1);
  EXPECT_EQ(q.crossing_fans, 1);
  EXPECT_NEAR(q.max_anchor_distance_px, std::hypot(100.0, 100.0), 1e-9);
  EXPECT_NEAR(q.mean_anchor_distance_px, (2.0 * std::hypot(100.0, 100.0) + 95.0) / 3.0, 1e-9);
  EXPECT_EQ(q.foreground_fraction, 1.0);  // everything lies in the top half
  // Moving the second circle to the bottom half halves nothing exactly, but
  // makes part of the closeup area background.
  items[1].center_px = {120.0, 250.0};
  const Quality q2 = measure(items, 400, 300, alpha.data(), 0);
  EXPECT_EQ(q2.overlap_area_px2, 0.0);
  EXPECT_LT(q2.foreground_fraction, 0.8);
  EXPECT_GT(q2.foreground_fraction, 0.4);
  // Coherence figure: matched by id.
  std::vector<Item> before = items, after = items;
  for (int i = 0; i < 3; ++i) before[i].id = after[i].id = i;
  after[1].center_px += glm::dvec2(3.0, 4.0);
  EXPECT_NEAR(mean_displacement(before, after), 5.0 / 3.0, 1e-12);
}

// Fan order (boundary labelling): leaders that cross are swapped apart.
// Crossing fans (as drawn) measured with the fan order on body_scene(n, 7) at
// 1024 px and on the demo scene at 512 px (without it: 13 and 41); the
// targets are 0, <= 2, 0.
constexpr int kBody16Crossings = 0;
constexpr int kBody32Crossings = 2;
constexpr int kDemoCrossings = 0;

TEST(FanOrder, TwoCloseupsWithAnchorsLeftAndRightEndUpLeftAndRight) {
  for (const bool body : {false, true}) {
    Input in;
    in.width = in.height = 512;
    if (body) in.overview_hull = ellipse_hull({256.0, 256.0}, {110.0, 200.0}, 48);
    for (const double x : {200.0, 312.0}) {
      Item it;
      it.anchor_px = {x, 256.0 + (x < 256.0 ? 30.0 : -30.0)};
      it.importance = 0.8;
      in.items.push_back(it);
    }
    const Result r = run_layout(in);
    expect_valid(in, r, "left/right");
    EXPECT_LT(r.items[0].center_px.x, 256.0) << (body ? "with body" : "without body");
    EXPECT_GT(r.items[1].center_px.x, 256.0) << (body ? "with body" : "without body");
    EXPECT_EQ(measure(r, in.width, in.height).crossing_fans, 0);
  }
}

TEST(FanOrder, ACrossingPairGetsSwapped) {
  // Anchors left and right, closeups the other way round: both leaders run
  // across the middle and cross; swapped, they do not.
  std::vector<Outline> o(2);
  o[0].shape = Shape::Circle;
  o[0].radius_px = 40.0;
  o[0].center_px = {450.0, 120.0};
  o[1].shape = Shape::Rect;
  o[1].half_px = {50.0, 30.0};
  o[1].center_px = {60.0, 140.0};
  const std::vector<glm::dvec2> anchors = {{150.0, 300.0}, {350.0, 300.0}};
  ASSERT_EQ(detail::crossing_pairs(o, anchors), 1);
  ASSERT_TRUE(fans_cross(fan_for(o[0], anchors[0]), fan_for(o[1], anchors[1])));
  // Not swappable: nothing changes.
  std::vector<Outline> kept = o;
  EXPECT_EQ(detail::uncross_fans(kept, anchors, {true, false}, 10), 0);
  EXPECT_EQ(kept[0].center_px, o[0].center_px);
  EXPECT_EQ(kept[1].center_px, o[1].center_px);
  // Swappable: the centres trade places, the sizes stay.
  EXPECT_EQ(detail::uncross_fans(o, anchors, {true, true}, 10), 1);
  EXPECT_EQ(o[0].center_px, glm::dvec2(60.0, 140.0));
  EXPECT_EQ(o[1].center_px, glm::dvec2(450.0, 120.0));
  EXPECT_EQ(o[0].radius_px, 40.0);
  EXPECT_EQ(o[1].half_px, glm::dvec2(50.0, 30.0));
  EXPECT_EQ(detail::crossing_pairs(o, anchors), 0);
}

// Circles (x, y, radius), px.
std::vector<Outline> circles(std::initializer_list<glm::dvec3> xyr) {
  std::vector<Outline> o;
  for (const glm::dvec3& c : xyr) {
    o.emplace_back();
    o.back().center_px = {c.x, c.y};
    o.back().radius_px = c.z;
  }
  return o;
}

TEST(FanOrder, ALaidOutCrossingPairTradesFreePlaces) {
  // After the layout: anchors left and right, closeups of different sizes
  // the other way round, a third closeup between them. Each goes near the
  // other's centre at a size that is free there, and the fans uncross.
  std::vector<Outline> o = circles({{400.0, 100.0, 40.0}, {100.0, 100.0, 60.0}, {256.0, 60.0, 40.0}});
  const std::vector<glm::dvec2> anchors = {{150.0, 300.0}, {350.0, 300.0}, {256.0, 300.0}};
  ASSERT_EQ(detail::crossing_pairs(o, anchors), 3);
  std::vector<Outline> kept = o;
  EXPECT_EQ(detail::swap_crossing_places(kept, anchors, {true, false, false}, {}, 512, 512, 1.0, 10), 0);
  EXPECT_EQ(kept[0].center_px, o[0].center_px);
  EXPECT_GE(detail::swap_crossing_places(o, anchors, {true, true, false}, {}, 512, 512, 1.0, 10), 1);
  EXPECT_EQ(detail::crossing_pairs(o, anchors), 0);
  EXPECT_LT(o[0].center_px.x, 256.0);
  EXPECT_GT(o[1].center_px.x, 256.0);
  EXPECT_EQ(o[2].center_px, glm::dvec2(256.0, 60.0));  // not movable
  for (int i = 0; i < 3; ++i) {
    EXPECT_GE(gap_to_image(o[i], 512, 512).distance_px, 0.0) << i;
    for (int j = i + 1; j < 3; ++j) EXPECT_GE(gap_between(o[i], o[j]).distance_px, 1.0) << i << " " << j;
  }
  EXPECT_LE(o[0].radius_px, 40.0);
  EXPECT_LE(o[1].radius_px, 60.0);
}

TEST(FanOrder, ACrossingCloseupMovesToAFreeSpotThatCrossesNothing) {
  // Closeup 1 sits right of closeup 0 while its anchor lies left of 0's:
  // their fans cross. Room above lets 1 move to where they do not.
  std::vector<Outline> o = circles({{200.0, 80.0, 40.0}, {300.0, 80.0, 30.0}});
  const std::vector<glm::dvec2> anchors = {{260.0, 300.0}, {150.0, 300.0}};
  ASSERT_EQ(detail::crossing_pairs(o, anchors), 1);
  std::vector<Outline> kept = o;
  EXPECT_EQ(detail::move_off_crossings(kept, anchors, {false, false}, {}, 512, 512, 1.0, 4.0, 4, 100000), 0);
  EXPECT_EQ(kept[1].center_px, o[1].center_px);
  EXPECT_GE(detail::move_off_crossings(o, anchors, {false, true}, {}, 512, 512, 1.0, 8.0, 4, 100000), 1);
  EXPECT_EQ(detail::crossing_pairs(o, anchors), 0);
  EXPECT_EQ(o[0].center_px, glm::dvec2(200.0, 80.0));  // not movable
  EXPECT_GE(gap_between(o[0], o[1]).distance_px, 1.0);
  EXPECT_GE(gap_to_image(o[1], 512, 512).distance_px, 0.0);
}

// Anchors that allow it (spread evenly round the body): no fans cross, up
// to 16 closeups.
TEST(FanOrder, AnchorsRoundTheBodyGiveNoCrossings) {
  for (const int n : {4, 8, 12, 16}) {
    Scene s = body_scene(n, 11);
    for (int i = 0; i < n; ++i) {
      const double t = 2.0 * std::numbers::pi * (i + 0.5) / n;
      s.input.items[i].anchor_px = glm::dvec2(512.0, 512.0) + glm::dvec2(160.0 * std::cos(t), 300.0 * std::sin(t));
    }
    const Result r = run_layout(s.input);
    expect_valid(s.input, r, "round the body");
    EXPECT_EQ(measure(r, 1024, 1024).crossing_fans, 0) << n << " closeups";
  }
}

TEST(FanOrder, BodySceneCrossingsAndCoherence) {
  for (const int n : {16, 32}) {
    const Scene s = body_scene(n, 7);
    Input plain = s.input;
    plain.params.fan_order = false;
    const Result ordered = run_layout(s.input), unordered = run_layout(plain);
    expect_valid(s.input, ordered, "body scene");
    const int crossings = measure(ordered, s.input.width, s.input.height).crossing_fans;
    const int before = measure(unordered, s.input.width, s.input.height).crossing_fans;
    EXPECT_LE(crossings, before) << n << " closeups";
    if (n == 32) {
      EXPECT_LT(crossings, before) << "the repair uncrosses some of body-32's fans";
    }
    EXPECT_LE(crossings, n == 16 ? kBody16Crossings : kBody32Crossings) << n << " closeups";
    // An unchanged re-layout from these positions keeps the order.
    Input again = s.input;
    again.items = ordered.items;
    const Result re = run_layout(again);
    EXPECT_LE(mean_displacement(ordered.items, re.items), 2.0) << n << " closeups";
    EXPECT_LE(measure(re, s.input.width, s.input.height).crossing_fans, crossings) << n << " closeups";
  }
}

// Adding one closeup to a laid-out body scene whose fans were uncrossed
// (some closeups moved off their crossings or shrank) moves the others
// little when the re-layout gets each closeup's position and squeeze (as
// LayoutSession and the frame's layout pass give them).
TEST(FanOrder, AddingOneKeepsTheUncrossedOthersInPlace) {
  // The mean over eight scenes: one scene in a few has a closeup that the
  // added one pushes far along the image border, or an added closeup whose
  // crossing-free start lies past others that then make way (16 closeups:
  // 19.7 px mean, 55 px in body_scene(16, 1); 32 closeups: 7.1 px).
  const double diag = std::hypot(1024.0, 1024.0);
  for (const int n : {16, 32}) {
    double sum = 0.0;
    for (std::uint64_t seed = 1; seed <= 8; ++seed) {
      const Scene s = body_scene(n, seed);
      Input first = s.input;
      first.items.pop_back();
      const Result before = run_layout(first);
      Input again = s.input;
      for (std::size_t i = 0; i + 1 < s.input.items.size(); ++i) {
        Item& it = again.items[i];
        it.center_px = before.items[i].center_px;
        it.has_position = true;
        it.squeeze = before.items[i].squeeze;
      }
      const Result after = run_layout(again);
      expect_valid(again, after, "after adding");
      sum += mean_displacement(before.items, after.items);
    }
    EXPECT_LT(sum / 8.0, 0.015 * diag) << n << " closeups";
  }
}

TEST(FanOrder, DemoSceneCrossings) {
  ClContext& cl = test_context();
  PhantomScene ps(512, 512);
  FrameRenderer fr(cl);
  const Frame f = fr.render(ps.scene, ps.vols);
  EXPECT_LE(f.quality.crossing_fans, kDemoCrossings) << f.quality.crossing_fans;
}

}  // namespace
}  // namespace closeup::layout
