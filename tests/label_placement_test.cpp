// Label placement (layout/labels.h) on real geometry: the order of
// preference below, above, right, left, then slid along a side, then away;
// labels never cover the overview's foreground, a closeup, an earlier label
// or a fan when there is room; labels stay inside the image. Expected
// positions are worked out by hand from the rule in layout/labels.h.
#include <gtest/gtest.h>

#include <vector>

#include "layout/fan.h"
#include "layout/labels.h"
#include "layout/layout.h"
#include "layout/scenes.h"

namespace closeup::layout {
namespace {

constexpr LabelSpacing kSpacing{4.0, 6.0, 2.0};
constexpr double kTol = 1e-9;  // px; positions are sums of a few exact values

Outline circle(double x, double y, double r) {
  Outline o;
  o.shape = Shape::Circle;
  o.center_px = {x, y};
  o.radius_px = r;
  return o;
}

Outline rect(double x, double y, double w, double h) {
  Outline o;
  o.shape = Shape::Rect;
  o.center_px = {x, y};
  o.half_px = {w / 2, h / 2};
  return o;
}

struct Box {
  glm::dvec2 lo, hi;
};
Box box_of(const Outline& o) {
  const glm::dvec2 he = o.shape == Shape::Circle ? glm::dvec2(o.radius_px) : o.half_px;
  return {o.center_px - he, o.center_px + he};
}
bool overlap(const Box& a, const Box& b) {
  return a.lo.x < b.hi.x && a.hi.x > b.lo.x && a.lo.y < b.hi.y && a.hi.y > b.lo.y;
}

// Every label is inside the image (margin included) and covers no closeup
// and no other label.
void expect_clear(const std::vector<glm::dvec2>& sizes, const std::vector<Outline>& closeups,
                  const std::vector<PlacedLabel>& placed, int w, int h) {
  ASSERT_EQ(placed.size(), sizes.size());
  for (size_t i = 0; i < placed.size(); ++i) {
    const Box b{placed[i].origin_px, placed[i].origin_px + sizes[i]};
    EXPECT_GE(b.lo.x, kSpacing.image_margin_px - kTol) << "label " << i;
    EXPECT_GE(b.lo.y, kSpacing.image_margin_px - kTol) << "label " << i;
    EXPECT_LE(b.hi.x, w - kSpacing.image_margin_px + kTol) << "label " << i;
    EXPECT_LE(b.hi.y, h - kSpacing.image_margin_px + kTol) << "label " << i;
    for (size_t j = 0; j < closeups.size(); ++j)
      EXPECT_FALSE(overlap(b, box_of(closeups[j]))) << "label " << i << " covers closeup " << j;
    for (size_t j = 0; j < i; ++j)
      EXPECT_FALSE(overlap(b, {placed[j].origin_px, placed[j].origin_px + sizes[j]}))
          << "label " << i << " covers label " << j;
  }
}

// Room everywhere: below, centred, 4 px under the closeup's box.
TEST(LabelPlacement, BelowWhenThereIsRoom) {
  const std::vector<Outline> cs{circle(200, 100, 30), rect(100, 200, 60, 40)};
  const std::vector<glm::dvec2> sizes{{80, 14}, {50, 28}};
  const auto p = place_labels(sizes, cs, 400, 300, kSpacing);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0].side, LabelSide::Below);
  EXPECT_NEAR(p[0].origin_px.x, 160.0, kTol);  // 200 - 80/2
  EXPECT_NEAR(p[0].origin_px.y, 134.0, kTol);  // 100 + 30 + 4
  EXPECT_EQ(p[1].side, LabelSide::Below);
  EXPECT_NEAR(p[1].origin_px.x, 75.0, kTol);   // 100 - 50/2
  EXPECT_NEAR(p[1].origin_px.y, 224.0, kTol);  // 200 + 20 + 4
  expect_clear(sizes, cs, p, 400, 300);
}

// The preference order, each step forced by the image border or a closeup.
TEST(LabelPlacement, AboveThenRightThenLeft) {
  const glm::dvec2 size(60, 14);
  // Near the bottom border: no room below (260 + 30 + 4 + 14 > 298).
  {
    const std::vector<Outline> cs{circle(200, 260, 30)};
    const auto p = place_labels({size}, cs, 400, 300, kSpacing);
    EXPECT_EQ(p[0].side, LabelSide::Above);
    EXPECT_NEAR(p[0].origin_px.x, 170.0, kTol);  // 200 - 30
    EXPECT_NEAR(p[0].origin_px.y, 212.0, kTol);  // 260 - 30 - 4 - 14
    expect_clear({size}, cs, p, 400, 300);
  }
  // Bottom border below, another closeup above: right, vertically centred.
  {
    const std::vector<Outline> cs{circle(200, 260, 30), rect(200, 200, 100, 40)};
    const std::vector<glm::dvec2> sizes{size, {10, 10}};
    const auto p = place_labels(sizes, cs, 400, 300, kSpacing);
    EXPECT_EQ(p[0].side, LabelSide::Right);
    EXPECT_NEAR(p[0].origin_px.x, 236.0, kTol);  // 200 + 30 + 6
    EXPECT_NEAR(p[0].origin_px.y, 253.0, kTol);  // 260 - 14/2
    expect_clear(sizes, cs, p, 400, 300);
  }
  // And a closeup to the right as well: left.
  {
    const std::vector<Outline> cs{circle(200, 260, 30), rect(200, 200, 100, 40), circle(280, 260, 20)};
    const std::vector<glm::dvec2> sizes{size, {10, 10}, {10, 10}};
    const auto p = place_labels(sizes, cs, 400, 300, kSpacing);
    EXPECT_EQ(p[0].side, LabelSide::Left);
    EXPECT_NEAR(p[0].origin_px.x, 104.0, kTol);  // 200 - 30 - 6 - 60
    EXPECT_NEAR(p[0].origin_px.y, 253.0, kTol);
  }
}

// An earlier label takes its place first: two closeups side by side whose
// wide labels would meet below them; the second goes above.
TEST(LabelPlacement, EarlierLabelsKeepTheirPlace) {
  const std::vector<Outline> cs{circle(150, 100, 20), circle(220, 100, 20)};
  const std::vector<glm::dvec2> sizes{{100, 14}, {100, 14}};
  const auto p = place_labels(sizes, cs, 400, 300, kSpacing);
  EXPECT_EQ(p[0].side, LabelSide::Below);
  EXPECT_EQ(p[1].side, LabelSide::Above);
  EXPECT_NEAR(p[1].origin_px.y, 62.0, kTol);  // 100 - 20 - 4 - 14
  expect_clear(sizes, cs, p, 400, 300);
}

// A crowded grid with room between the closeups: no label covers a closeup
// or another label, and all stay inside.
TEST(LabelPlacement, GridOfCloseupsHasNoOverlaps) {
  std::vector<Outline> cs;
  std::vector<glm::dvec2> sizes;
  for (int row = 0; row < 4; ++row)
    for (int col = 0; col < 5; ++col) {
      const double x = 80 + 160 * col, y = 70 + 150 * row;
      cs.push_back((row + col) % 2 ? circle(x, y, 35) : rect(x, y, 80, 60));
      sizes.push_back({90.0 + 7 * col, 14.0 * (1 + row % 2)});
    }
  const auto p = place_labels(sizes, cs, 800, 600, kSpacing);
  expect_clear(sizes, cs, p, 800, 600);
}

// No free place at all (the closeup fills the image): below, moved into the
// image, still inside.
TEST(LabelPlacement, NoRoomStaysInsideTheImage) {
  const std::vector<Outline> cs{rect(100, 50, 200, 100)};
  const glm::dvec2 size(80, 14);
  const auto p = place_labels({size}, cs, 200, 100, kSpacing);
  EXPECT_EQ(p[0].side, LabelSide::Clamped);
  EXPECT_NEAR(p[0].origin_px.x, 60.0, kTol);  // 100 - 40, already inside
  EXPECT_NEAR(p[0].origin_px.y, 84.0, kTol);  // 100 - 14 - 2
  // A closeup near the left border whose label is wider than the room left
  // of its centre: clamped to the margin, not cut off.
  const std::vector<Outline> edge{rect(30, 50, 60, 100)};
  const auto q = place_labels({{120, 14}}, edge, 300, 100, kSpacing);
  EXPECT_GE(q[0].origin_px.x, 2.0 - kTol);
  EXPECT_LE(q[0].origin_px.x + 120, 298.0 + kTol);
  EXPECT_GE(q[0].origin_px.y, 2.0 - kTol);
  EXPECT_LE(q[0].origin_px.y + 14, 98.0 + kTol);
}


// Pixels of the mask under a box, counted directly (not through the
// summed-area table the placement uses).
long mask_pixels(const std::vector<std::uint8_t>& alpha, int w, int h, glm::dvec2 lo, glm::dvec2 hi) {
  long n = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (x + 0.5 >= lo.x && x + 0.5 < hi.x && y + 0.5 >= lo.y && y + 0.5 < hi.y && alpha[size_t(y) * w + x] > 128)
        ++n;
  return n;
}

// The foreground is off limits: a closeup sitting right above the body
// (the foreground below it) gets its label above instead of below.
TEST(LabelPlacement, NeverOnTheForeground) {
  const int w = 400, h = 300;
  std::vector<std::uint8_t> alpha(size_t(w) * h, 0);
  for (int y = 150; y < h; ++y)
    for (int x = 0; x < w; ++x) alpha[size_t(y) * w + x] = 255;
  const std::vector<Outline> cs{circle(200, 120, 25)};
  LabelObstacles obs;
  obs.foreground = alpha.data();
  obs.threshold = 128;
  const auto p = place_labels({{60, 14}}, cs, w, h, kSpacing, obs);
  EXPECT_EQ(p[0].side, LabelSide::Above);
  EXPECT_NEAR(p[0].origin_px.y, 120.0 - 25.0 - 4.0 - 14.0, kTol);
  EXPECT_EQ(mask_pixels(alpha, w, h, p[0].origin_px, p[0].origin_px + glm::dvec2(60, 14)), 0);
}

// A fan is off limits too: the fan of the second closeup runs right under
// the first closeup, so its label goes elsewhere.
TEST(LabelPlacement, NeverOnAFan) {
  const std::vector<Outline> cs{circle(100, 100, 20), circle(300, 100, 20)};
  LabelObstacles obs;
  obs.fans = {fan_for(cs[0], {100.0, 60.0}), fan_for(cs[1], {100.0, 135.0})};
  const std::vector<glm::dvec2> sizes{{50, 14}, {50, 14}};
  const auto p = place_labels(sizes, cs, 400, 300, kSpacing, obs);
  EXPECT_NE(p[0].side, LabelSide::Below);  // below (y 124..138) lies on the second fan
  expect_clear(sizes, cs, p, 400, 300);
  const LabelQuality q = measure_labels(sizes, cs, p, 400, 300, obs);
  EXPECT_EQ(q.touching, 2);
  EXPECT_LE(q.max_distance_px, kSpacing.side_px + kTol);
}

// Marks drawn over the overview (a scale bar, an orientation letter) are
// off limits: the place below the closeup holds a scale bar, so the label
// goes elsewhere, touching the closeup and clear of the bar.
TEST(LabelPlacement, NeverOnAScaleBarOrAnOrientationLetter) {
  const std::vector<Outline> cs{circle(200, 150, 30)};
  const std::vector<glm::dvec2> sizes{{80, 14}};
  LabelObstacles obs;
  obs.marks = {{{150.0, 186.0}, {250.0, 196.0}}, {{238.0, 143.0}, {250.0, 157.0}}};
  const auto p = place_labels(sizes, cs, 400, 300, kSpacing, obs);
  EXPECT_NE(p[0].side, LabelSide::Below);
  EXPECT_TRUE(p[0].free);
  const LabelQuality q = measure_labels(sizes, cs, p, 400, 300, obs);
  EXPECT_EQ(q.over_marks, 0);
  EXPECT_EQ(q.touching, 1);
  // Without the marks the label lies below, over the bar: counted.
  const auto plain = place_labels(sizes, cs, 400, 300, kSpacing);
  EXPECT_EQ(plain[0].side, LabelSide::Below);
  EXPECT_EQ(measure_labels(sizes, cs, plain, 400, 300, obs).over_marks, 1);
}

// A label that fits beside its closeup only on two lines takes that form
// (PlacedLabel::form) rather than a place away from the closeup: the
// closeup stands in a free column 120 px wide between foreground.
TEST(LabelPlacement, ALongLabelTakesItsWrappedFormToTouchItsCloseup) {
  const int w = 400, h = 300;
  std::vector<std::uint8_t> alpha(size_t(w) * h, 255);
  for (int y = 0; y < h; ++y)
    for (int x = 140; x < 260; ++x) alpha[size_t(y) * w + x] = 0;
  const std::vector<Outline> cs{circle(200, 150, 40)};
  LabelObstacles obs;
  obs.foreground = alpha.data();
  obs.threshold = 128;
  const std::vector<std::vector<glm::dvec2>> forms{{{200, 14}, {104, 28}, {70, 42}}};
  const auto p = place_labels(forms, cs, w, h, kSpacing, obs);
  EXPECT_EQ(p[0].form, 1);
  EXPECT_EQ(p[0].side, LabelSide::Below);
  EXPECT_TRUE(p[0].free);
  EXPECT_EQ(mask_pixels(alpha, w, h, p[0].origin_px, p[0].origin_px + forms[0][1]), 0);
  // On one line only it cannot touch: it goes away, or over the body.
  const auto one = place_labels({{200, 14}}, cs, w, h, kSpacing, obs);
  EXPECT_GT(int(one[0].side), int(LabelSide::Left));
  // Making room: the wrapped form touches at full size, nothing shrinks.
  std::vector<Outline> roomy = cs;
  std::vector<double> shrunk;
  const auto r = place_labels_making_room(forms, roomy, w, h, kSpacing, obs, &shrunk);
  EXPECT_EQ(r[0].form, 1);
  EXPECT_EQ(shrunk[0], 1.0);
}

// A laid-out body scene's closeups, fans and foreground as the labels'
// obstacles, with label i of size label_size(item i).
struct LabelScene {
  std::vector<Outline> closeups;
  std::vector<glm::dvec2> sizes;
  LabelObstacles obstacles;
};
template <class SizeOf>
LabelScene label_scene(const Scene& s, SizeOf label_size) {
  LabelScene ls;
  ls.obstacles.foreground = s.alpha.data();
  ls.obstacles.threshold = 128;
  for (const Item& it : run_layout(s.input).items) {
    ls.closeups.push_back(outline_of(it));
    ls.obstacles.fans.push_back(fan_for(ls.closeups.back(), it.anchor_px));
    ls.sizes.push_back(label_size(it));
  }
  return ls;
}

// Laid-out body scenes: every label off the body; most touch their closeup.
TEST(LabelPlacement, TwentyBodyScenesKeepLabelsOffTheForeground) {
  long on_foreground = 0;
  int touching = 0, labels = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const int n = 4 + int(seed % 9);
    const Scene s = body_scene(n, seed, 512, 512);
    const LabelScene ls = label_scene(s, [](const Item& it) {
      return glm::dvec2(60.0 + 5.0 * (it.id % 4), 12.0 * (1 + it.id % 2));
    });
    const std::vector<Outline>& cs = ls.closeups;
    const std::vector<glm::dvec2>& sizes = ls.sizes;
    const LabelObstacles& obs = ls.obstacles;
    const auto p = place_labels(sizes, cs, 512, 512, kSpacing, obs);
    for (size_t i = 0; i < p.size(); ++i) {
      const long fg = mask_pixels(s.alpha, 512, 512, p[i].origin_px, p[i].origin_px + sizes[i]);
      EXPECT_EQ(fg, 0) << "seed " << seed << " label " << i;
      on_foreground += fg;
    }
    const LabelQuality q = measure_labels(sizes, cs, p, 512, 512, obs);
    EXPECT_EQ(q.foreground_px, 0);
    // Where closeups make room for their labels, too.
    std::vector<Outline> roomy = cs;
    const auto pr = place_labels_making_room(sizes, roomy, 512, 512, kSpacing, obs);
    const LabelQuality qr = measure_labels(sizes, roomy, pr, 512, 512, obs);
    EXPECT_EQ(qr.foreground_px, 0) << "seed " << seed << ", making room";
    EXPECT_GE(qr.touching, q.touching) << "seed " << seed;
    touching += q.touching;
    labels += int(p.size());
  }
  EXPECT_EQ(on_foreground, 0);
  // Where closeups stack in a column between body and border, no side of
  // one is free and its label goes away from it (the layout reserves no
  // room for labels): about a third of them in these scenes.
  EXPECT_GE(touching, labels / 2) << "most labels touch their closeups";
}

// No side of the closeup is free at full size, nor at 85%: at 70% (radius
// 35, box 65..135 x 20..90) the label fits below it, centred: origin
// (100 - 30, 90 + 4), its bottom at 108 = 110 - margin.
TEST(LabelPlacement, TheCloseupShrinksBeforeItsLabelLeavesIt) {
  const std::vector<glm::dvec2> sizes = {{60.0, 14.0}};
  const std::vector<Outline> full = {circle(100.0, 55.0, 50.0)};
  const auto plain = place_labels(sizes, full, 200, 110, kSpacing);
  EXPECT_GE(int(plain[0].side), int(LabelSide::Away)) << "no touching place at full size";
  std::vector<Outline> cs = full;
  std::vector<double> shrunk;
  const auto p = place_labels_making_room(sizes, cs, 200, 110, kSpacing, {}, &shrunk);
  ASSERT_EQ(shrunk.size(), 1u);
  EXPECT_NEAR(shrunk[0], 0.70, kTol);
  EXPECT_NEAR(cs[0].radius_px, 35.0, kTol);
  EXPECT_NEAR(glm::distance(cs[0].center_px, full[0].center_px), 0.0, kTol);
  EXPECT_EQ(p[0].side, LabelSide::Below);
  EXPECT_NEAR(p[0].origin_px.x, 70.0, kTol);
  EXPECT_NEAR(p[0].origin_px.y, 94.0, kTol);
  expect_clear(sizes, cs, p, 200, 110);
}

// Crowded body scenes at 1024 px with labels as wide as the frame's
// ("CT+PT  2.0x  SUVmax 10.0" at 14 px: 212 x 14): where closeups make room, no label
// pixel lies on the foreground, no label covers a closeup or another label,
// more labels touch their closeups and they lie nearer on average.
TEST(LabelPlacement, CrowdedBodyScenesMakeRoomOffTheForeground) {
  for (const int n : {16, 32}) {
    const Scene s = body_scene(n, 7, 1024, 1024, true);
    const LabelScene ls = label_scene(s, [](const Item&) { return glm::dvec2(212.0, 14.0); });
    const std::vector<Outline>& cs = ls.closeups;
    const std::vector<glm::dvec2>& sizes = ls.sizes;
    const LabelObstacles& obs = ls.obstacles;
    const LabelQuality before = measure_labels(sizes, cs, place_labels(sizes, cs, 1024, 1024, kSpacing, obs), 1024,
                                               1024, obs);
    std::vector<Outline> roomy = cs;
    const auto p = place_labels_making_room(sizes, roomy, 1024, 1024, kSpacing, obs);
    for (size_t i = 0; i < p.size(); ++i) {
      EXPECT_EQ(mask_pixels(s.alpha, 1024, 1024, p[i].origin_px, p[i].origin_px + sizes[i]), 0)
          << n << " closeups, label " << i;
      EXPECT_LE(roomy[i].radius_px, cs[i].radius_px + kTol);
    }
    // Against the closeups' exact outlines (the rule's test; a label may
    // sit in the corner of a circle's bounding box) and the other labels.
    for (size_t i = 0; i < p.size(); ++i) {
      const Outline label = rect(p[i].origin_px.x + sizes[i].x / 2, p[i].origin_px.y + sizes[i].y / 2, sizes[i].x,
                                 sizes[i].y);
      for (size_t j = 0; j < roomy.size(); ++j)
        EXPECT_GE(gap_between(label, roomy[j]).distance_px, -1e-6) << n << " closeups: label " << i << ", closeup " << j;
      for (size_t j = 0; j < i; ++j)
        EXPECT_FALSE(overlap({p[i].origin_px, p[i].origin_px + sizes[i]}, {p[j].origin_px, p[j].origin_px + sizes[j]}))
            << n << " closeups: label " << i << " covers label " << j;
    }
    const LabelQuality after = measure_labels(sizes, roomy, p, 1024, 1024, obs);
    EXPECT_EQ(after.foreground_px, 0) << n << " closeups";
    EXPECT_GE(after.touching, before.touching) << n << " closeups";
    EXPECT_LE(after.mean_distance_px, before.mean_distance_px) << n << " closeups";
  }
}

}  // namespace
}  // namespace closeup::layout
