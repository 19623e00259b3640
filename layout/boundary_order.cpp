#include "layout/boundary_order.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace closeup::layout::detail {

namespace {

constexpr int kRingSamples = 720;    // ring points, one every half degree seen from the centre
constexpr double kCentreFrac = 0.02;  // anchors this near the centre (image diagonals) have no direction

// The ring, sampled: points by angle around the silhouette's centre and
// their arc length from angle 0.
struct Ring {
  glm::dvec2 centre{0.0};
  std::vector<glm::dvec2> point;  // kRingSamples + 1 (the last repeats the first)
  std::vector<double> length;     // arc length at each point
  double perimeter() const { return length.back(); }

  // Arc length at angle ang (rad, any value), linear between samples.
  double at_angle(double ang) const {
    double f = ang / (2.0 * std::numbers::pi);
    f = (f - std::floor(f)) * kRingSamples;
    const int m = std::min(int(f), kRingSamples - 1);
    return length[m] + (f - m) * (length[m + 1] - length[m]);
  }
  // Point and unit tangent at arc length s (any value; wraps).
  void at_length(double s, glm::dvec2& p, glm::dvec2& tangent) const {
    s -= std::floor(s / perimeter()) * perimeter();
    const std::size_t m =
        std::min(std::size_t(std::upper_bound(length.begin(), length.end(), s) - length.begin()), length.size() - 1);
    const std::size_t a = m == 0 ? 0 : m - 1;
    const double seg = length[a + 1] - length[a];
    const double t = seg > 0.0 ? (s - length[a]) / seg : 0.0;
    p = point[a] + t * (point[a + 1] - point[a]);
    const glm::dvec2 d = point[a + 1] - point[a];
    const double len = glm::length(d);
    tangent = len > 0.0 ? d / len : glm::dvec2(1.0, 0.0);
  }
};

Ring make_ring(const std::vector<glm::dvec2>& hull, int w, int h) {
  Ring r;
  for (const glm::dvec2& v : hull) r.centre += v;
  r.centre /= double(hull.size());
  const std::vector<glm::dvec2> image = {{0.0, 0.0}, {double(w), 0.0}, {double(w), double(h)}, {0.0, double(h)}};
  const glm::dvec2 inside = glm::clamp(r.centre, glm::dvec2(0.0), glm::dvec2(w, h));
  for (int m = 0; m <= kRingSamples; ++m) {
    const double ang = 2.0 * std::numbers::pi * double(m % kRingSamples) / kRingSamples;
    const glm::dvec2 u(std::cos(ang), std::sin(ang));
    const double t_hull = exit_distance(hull, r.centre, u);
    const double t_image = std::max(exit_distance(image, inside, u), t_hull);
    r.point.push_back(r.centre + u * (0.5 * (t_hull + t_image)));
    r.length.push_back(m == 0 ? 0.0 : r.length.back() + glm::distance(r.point[m - 1], r.point[m]));
  }
  return r;
}

// Nondecreasing y minimising sum w_k (y_k - z_k)^2 (pool adjacent violators).
std::vector<double> isotonic(const std::vector<double>& z, const std::vector<double>& wt) {
  struct Block {
    double sum_wz, sum_w;
    std::size_t count;
    double mean() const { return sum_wz / sum_w; }
  };
  std::vector<Block> blocks;
  for (std::size_t k = 0; k < z.size(); ++k) {
    blocks.push_back({wt[k] * z[k], wt[k], 1});
    while (blocks.size() >= 2 && blocks[blocks.size() - 2].mean() >= blocks.back().mean()) {
      const Block b = blocks.back();
      blocks.pop_back();
      blocks.back().sum_wz += b.sum_wz;
      blocks.back().sum_w += b.sum_w;
      blocks.back().count += b.count;
    }
  }
  std::vector<double> y;
  for (const Block& b : blocks) y.insert(y.end(), b.count, b.mean());
  return y;
}

}  // namespace

std::vector<std::size_t> boundary_order_starts(std::vector<Outline>& o, const std::vector<glm::dvec2>& anchors,
                                               const std::vector<double>& weights,
                                               const std::vector<std::size_t>& which_all,
                           const std::vector<glm::dvec2>& hull, int w, int h, double gap_px) {
  if (which_all.empty() || hull.size() < 3) return which_all;
  const Ring ring = make_ring(hull, w, h);
  const double per = ring.perimeter();
  if (!(per > 0.0)) return which_all;
  // An anchor near the centre has no clear direction: left to the caller.
  const double near_centre = kCentreFrac * std::hypot(double(w), double(h));
  std::vector<std::size_t> which, left;
  for (const std::size_t i : which_all)
    (glm::distance(anchors[i], ring.centre) > near_centre ? which : left).push_back(i);
  const std::size_t n = which.size();
  if (n == 0) return left;
  // Each closeup's wanted arc length and its length along the ring there.
  std::vector<double> want(n), extent(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = which[k];
    const glm::dvec2 a = anchors[i] - ring.centre;
    want[k] = ring.at_angle(std::atan2(a.y, a.x));
    glm::dvec2 p, t;
    ring.at_length(want[k], p, t);
    const glm::dvec2 he = half_extent(o[i]);
    extent[k] = 2.0 * (std::abs(t.x) * he.x + std::abs(t.y) * he.y) + gap_px;
  }
  std::vector<std::size_t> seq(n);
  for (std::size_t k = 0; k < n; ++k) seq[k] = k;
  std::stable_sort(seq.begin(), seq.end(), [&](std::size_t a, std::size_t b) { return want[a] < want[b]; });
  // Open the loop at the widest gap between wanted places.
  std::size_t first = 0;
  double widest = -1.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double prev = k == 0 ? want[seq[n - 1]] - per : want[seq[k - 1]];
    if (want[seq[k]] - prev > widest) {
      widest = want[seq[k]] - prev;
      first = k;
    }
  }
  std::rotate(seq.begin(), seq.begin() + std::ptrdiff_t(first), seq.end());
  // Spacing of neighbours, shrunk by one factor when the ring is too short.
  std::vector<double> spacing(n, 0.0);
  double total = 0.5 * (extent[seq[0]] + extent[seq[n - 1]]);
  for (std::size_t k = 1; k < n; ++k) total += spacing[k] = 0.5 * (extent[seq[k - 1]] + extent[seq[k]]);
  const double fit = n > 1 && total > per ? per / total : 1.0;
  std::vector<double> z(n), wt(n), offset(n, 0.0);
  double unrolled = want[seq[0]];
  for (std::size_t k = 0; k < n; ++k) {
    if (k > 0) {
      offset[k] = offset[k - 1] + fit * spacing[k];
      double t = want[seq[k]];
      while (t < unrolled) t += per;
      unrolled = t;
    }
    z[k] = unrolled - offset[k];
    wt[k] = weights[which[seq[k]]];
  }
  const std::vector<double> y = isotonic(z, wt);
  for (std::size_t k = 0; k < n; ++k) {
    Outline& c = o[which[seq[k]]];
    glm::dvec2 p, t;
    ring.at_length(y[k] + offset[k], p, t);
    c.center_px = p;
    clamp_into_image(c, w, h);
  }
  return left;
}

}  // namespace closeup::layout::detail
