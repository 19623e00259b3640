#include "layout/scenes.h"

#include <cmath>
#include <numbers>

namespace closeup::layout {

std::uint64_t SceneRng::next() {
  std::uint64_t z = (s_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double SceneRng::uniform() { return double(next() >> 11) * 0x1.0p-53; }

Scene body_scene(int n, std::uint64_t seed, int width, int height, bool with_body) {
  Scene s;
  s.input.width = width;
  s.input.height = height;
  const glm::dvec2 c(0.5 * width, 0.5 * height);
  const double a = 0.225 * width, b = 0.40 * height;  // semi-axes
  if (with_body) {
    s.alpha.assign(std::size_t(width) * height, 0);
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) {
        const double u = (x + 0.5 - c.x) / a, v = (y + 0.5 - c.y) / b;
        if (u * u + v * v <= 1.0) s.alpha[std::size_t(y) * width + x] = 255;
      }
    s.input.overview_hull = convex_hull_of_mask(s.alpha.data(), width, height, 0);
  }
  SceneRng rng(seed);
  for (int i = 0; i < n; ++i) {
    Item it;
    if (with_body) {
      const double r = 0.9 * std::sqrt(rng.uniform()), t = 2.0 * std::numbers::pi * rng.uniform();
      it.anchor_px = c + glm::dvec2(a * r * std::cos(t), b * r * std::sin(t));
    } else {
      it.anchor_px = {width * (0.2 + 0.6 * rng.uniform()), height * (0.2 + 0.6 * rng.uniform())};
    }
    it.importance = 0.2 + 0.8 * rng.uniform();
    it.shape = rng.uniform() < 0.6 ? Shape::Circle : Shape::Rect;
    it.aspect = 0.75 + 0.75 * rng.uniform();
    it.id = i;
    s.input.items.push_back(it);
  }
  return s;
}

}  // namespace closeup::layout
