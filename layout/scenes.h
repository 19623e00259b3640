// Synthetic layout scenes with known structure, shared by the tests, the
// benchmarks and the demo: an elliptical "body" silhouette (45% of the image
// wide, 80% high) with anchors inside it, or anchors with no silhouette.
// Deterministic for a seed on every platform (own generator, no <random>
// distributions, whose results differ between standard libraries).
#pragma once

#include <cstdint>
#include <vector>

#include "layout/layout.h"

namespace closeup::layout {

struct Scene {
  Input input;                      // width x height, hull, n items (ids 0..n-1), default params
  std::vector<std::uint8_t> alpha;  // overview alpha, width*height (255 body, 0 air); empty without a body
};

// n closeups (60% circles, 40% rectangles with aspect 0.75..1.5, importance
// 0.2..1). with_body: anchors uniform in the inner 90% of the body ellipse,
// hull = convex_hull_of_mask(alpha); otherwise anchors uniform in the
// central 60% of the image and no hull.
Scene body_scene(int n, std::uint64_t seed, int width = 1024, int height = 1024, bool with_body = true);

// Small deterministic generator (splitmix64) for scenes and tests.
class SceneRng {
 public:
  explicit SceneRng(std::uint64_t seed) : s_(seed) {}
  std::uint64_t next();
  double uniform();  // [0, 1), 53 bits
 private:
  std::uint64_t s_;
};

}  // namespace closeup::layout
