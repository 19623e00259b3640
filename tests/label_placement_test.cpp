// Label placement (layout/labels.h) on real geometry: the order of
// preference below, above, right, left; labels never cover a closeup or an
// earlier label when there is room; labels stay inside the image. Expected
// positions are worked out by hand from the rule in docs/design-notes.md.
#include <gtest/gtest.h>

#include <vector>

#include "layout/labels.h"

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

}  // namespace
}  // namespace closeup::layout
