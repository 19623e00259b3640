#include "layout/labels.h"

#include <algorithm>
#include <cassert>

namespace closeup::layout {

namespace {

struct Box {
  glm::dvec2 lo, hi;
};

// Open boxes: labels that only touch do not overlap.
bool overlap(const Box& a, const Box& b) {
  return a.lo.x < b.hi.x && a.hi.x > b.lo.x && a.lo.y < b.hi.y && a.hi.y > b.lo.y;
}

}  // namespace

std::vector<PlacedLabel> place_labels(const std::vector<glm::dvec2>& sizes, const std::vector<Outline>& closeups,
                                      int width_px, int height_px, const LabelSpacing& spacing) {
  assert(sizes.size() == closeups.size());
  const double W = width_px, H = height_px, m = spacing.image_margin_px;
  std::vector<Box> taken;  // every closeup's box, then each label as it is placed
  for (const Outline& o : closeups) {
    const glm::dvec2 he = half_extent(o);
    taken.push_back({o.center_px - he, o.center_px + he});
  }
  std::vector<PlacedLabel> out;
  for (size_t i = 0; i < sizes.size(); ++i) {
    const glm::dvec2 tb = sizes[i], c = closeups[i].center_px, half = half_extent(closeups[i]);
    const glm::dvec2 candidates[4] = {{c.x - tb.x / 2.0, c.y + half.y + spacing.below_above_px},
                                      {c.x - tb.x / 2.0, c.y - half.y - spacing.below_above_px - tb.y},
                                      {c.x + half.x + spacing.side_px, c.y - tb.y / 2.0},
                                      {c.x - half.x - spacing.side_px - tb.x, c.y - tb.y / 2.0}};
    auto free = [&](glm::dvec2 org) {
      if (org.x < m || org.y < m || org.x + tb.x > W - m || org.y + tb.y > H - m) return false;
      const Box b{org, org + tb};
      return std::none_of(taken.begin(), taken.end(), [&](const Box& t) { return overlap(b, t); });
    };
    PlacedLabel p{candidates[0], LabelSide::Clamped};
    for (int k = 0; k < 4; ++k)
      if (free(candidates[k])) {
        p = {candidates[k], LabelSide(k)};
        break;
      }
    p.origin_px.x = std::clamp(p.origin_px.x, m, std::max(m, W - tb.x - m));
    p.origin_px.y = std::clamp(p.origin_px.y, m, std::max(m, H - tb.y - m));
    taken.push_back({p.origin_px, p.origin_px + tb});
    out.push_back(p);
  }
  return out;
}

}  // namespace closeup::layout
