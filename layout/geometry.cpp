#include "layout/geometry.h"

#include <algorithm>
#include <cmath>
#include <vector>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace closeup::layout {

glm::dvec2 golden_direction(int k) {
  constexpr int kTabled = 1024;
  static const std::vector<glm::dvec2> table = [] {
    std::vector<glm::dvec2> t(kTabled);
    for (int j = 0; j < kTabled; ++j) {
      const double ang = kGoldenAngle * j;
      t[std::size_t(j)] = glm::dvec2(std::cos(ang), std::sin(ang));
    }
    return t;
  }();
  if (k >= 0 && k < kTabled) return table[std::size_t(k)];
  const double ang = kGoldenAngle * k;
  return glm::dvec2(std::cos(ang), std::sin(ang));
}

namespace {

double cross(glm::dvec2 a, glm::dvec2 b) { return a.x * b.y - a.y * b.x; }

// Sign of v, with the fallback's sign where v is exactly 0, so coincident
// centres still separate in a defined direction.
double sign_or(double v, double fallback) {
  if (v > 0.0) return 1.0;
  if (v < 0.0) return -1.0;
  return fallback < 0.0 ? -1.0 : 1.0;
}

// Gap from rectangle r to circle c; normal from r towards c.
Gap rect_to_circle(const Outline& r, const Outline& c, glm::dvec2 fallback) {
  const glm::dvec2 d = c.center_px - r.center_px;
  const glm::dvec2 h = r.half_px;
  Gap g;
  if (std::abs(d.x) > h.x || std::abs(d.y) > h.y) {
    const glm::dvec2 q = glm::clamp(d, -h, h);
    const glm::dvec2 v = d - q;
    const double len = glm::length(v);  // > 0: d lies outside the box
    g.distance_px = len - c.radius_px;
    g.normal = v / len;
    return g;
  }
  // Centre inside the rectangle: leave through the nearest edge.
  const double ex = h.x - std::abs(d.x), ey = h.y - std::abs(d.y);
  if (ex <= ey) {
    g.distance_px = -(ex + c.radius_px);
    g.normal = {sign_or(d.x, fallback.x), 0.0};
  } else {
    g.distance_px = -(ey + c.radius_px);
    g.normal = {0.0, sign_or(d.y, fallback.y)};
  }
  return g;
}

// Area of circle (centre c, radius r) inside [x0,x1] x [y0,y1]: integral
// over the circle's chords, substituted x = cx + r sin(t) so the integrand is
// smooth at the circle's sides; composite Simpson.
double circle_rect_area(glm::dvec2 c, double r, double x0, double x1, double y0, double y1) {
  if (r <= 0.0) return 0.0;
  const double t0 = std::asin(std::clamp((x0 - c.x) / r, -1.0, 1.0));
  const double t1 = std::asin(std::clamp((x1 - c.x) / r, -1.0, 1.0));
  if (t1 <= t0) return 0.0;
  auto f = [&](double t) {
    const double half = r * std::cos(t);
    const double lo = std::max(c.y - half, y0), hi = std::min(c.y + half, y1);
    return std::max(hi - lo, 0.0) * r * std::cos(t);
  };
  const int n = 8192;  // even
  const double h = (t1 - t0) / n;
  double s = f(t0) + f(t1);
  for (int i = 1; i < n; ++i) s += f(t0 + i * h) * ((i & 1) ? 4.0 : 2.0);
  return s * h / 3.0;
}

}  // namespace

glm::dvec2 closest_on_segment(glm::dvec2 a, glm::dvec2 b, glm::dvec2 p) {
  const glm::dvec2 e = b - a;
  const double ee = glm::dot(e, e);
  if (ee <= 0.0) return a;
  const double t = std::clamp(glm::dot(p - a, e) / ee, 0.0, 1.0);
  return a + e * t;
}

glm::dvec2 half_extent(const Outline& o) {
  return o.shape == Shape::Circle ? glm::dvec2(o.radius_px) : o.half_px;
}

double row_half_width(const Outline& o, double y_centre) {
  if (o.shape != Shape::Circle) return o.half_px.x;
  const double dy = y_centre - o.center_px.y, r2 = o.radius_px * o.radius_px - dy * dy;
  return r2 <= 0.0 ? -1.0 : std::sqrt(r2);
}

double area(const Outline& o) {
  return o.shape == Shape::Circle ? std::numbers::pi * o.radius_px * o.radius_px
                                  : 4.0 * o.half_px.x * o.half_px.y;
}

double signed_distance(const Outline& o, glm::dvec2 p) {
  if (o.shape == Shape::Circle) return glm::length(p - o.center_px) - o.radius_px;
  const glm::dvec2 q = glm::abs(p - o.center_px) - o.half_px;
  return glm::length(glm::max(q, glm::dvec2(0.0))) + std::min(std::max(q.x, q.y), 0.0);
}

Gap gap_between(const Outline& a, const Outline& b, glm::dvec2 fallback) {
  Gap g;
  if (a.shape == Shape::Circle && b.shape == Shape::Circle) {
    const glm::dvec2 d = b.center_px - a.center_px;
    const double len = glm::length(d);
    g.distance_px = len - a.radius_px - b.radius_px;
    g.normal = len > 0.0 ? d / len : fallback;
    return g;
  }
  if (a.shape == Shape::Rect && b.shape == Shape::Rect) {
    const glm::dvec2 d = b.center_px - a.center_px;
    const double ox = std::abs(d.x) - (a.half_px.x + b.half_px.x);
    const double oy = std::abs(d.y) - (a.half_px.y + b.half_px.y);
    const double sx = sign_or(d.x, fallback.x), sy = sign_or(d.y, fallback.y);
    if (ox > 0.0 && oy > 0.0) {
      g.distance_px = std::hypot(ox, oy);
      g.normal = glm::dvec2(sx * ox, sy * oy) / g.distance_px;
    } else if (ox > 0.0 || (oy <= 0.0 && ox >= oy)) {
      g.distance_px = ox;
      g.normal = {sx, 0.0};
    } else {
      g.distance_px = oy;
      g.normal = {0.0, sy};
    }
    return g;
  }
  if (a.shape == Shape::Rect) return rect_to_circle(a, b, fallback);
  g = rect_to_circle(b, a, -fallback);
  g.normal = -g.normal;
  return g;
}

Gap gap_to_image(const Outline& o, int width_px, int height_px) {
  const glm::dvec2 h = half_extent(o), c = o.center_px;
  const double gaps[4] = {c.x - h.x, width_px - c.x - h.x, c.y - h.y, height_px - c.y - h.y};
  const glm::dvec2 normals[4] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  int best = 0;
  for (int i = 1; i < 4; ++i)
    if (gaps[i] < gaps[best]) best = i;
  return Gap{gaps[best], normals[best]};
}

void scale(Outline& o, double f) {
  o.radius_px *= f;
  o.half_px *= f;
}

bool clamp_into_image(Outline& o, int width_px, int height_px) {
  bool changed = false;
  glm::dvec2 h = half_extent(o);
  const double s = std::min({1.0, width_px / (2.0 * h.x), height_px / (2.0 * h.y)});
  if (s < 1.0) {
    scale(o, s);
    h = half_extent(o);
    changed = true;
  }
  const glm::dvec2 c = glm::clamp(o.center_px, h, glm::dvec2(width_px, height_px) - h);
  if (c != o.center_px) changed = true;
  o.center_px = c;
  return changed;
}

double signed_area(const std::vector<glm::dvec2>& poly) {
  double a = 0.0;
  const std::size_t n = poly.size();
  for (std::size_t i = 0; i < n; ++i) a += cross(poly[i], poly[(i + 1) % n]);
  return 0.5 * a;
}

std::vector<glm::dvec2> convex_hull(std::vector<glm::dvec2> pts, double min_spacing_px) {
  for (const glm::dvec2& p : pts)
    if (!std::isfinite(p.x) || !std::isfinite(p.y))
      throw std::invalid_argument("layout: convex hull: a point is not finite");
  std::sort(pts.begin(), pts.end(),
            [](glm::dvec2 a, glm::dvec2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
  if (pts.size() < 3) return {};
  std::vector<glm::dvec2> h(2 * pts.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {  // lower hull
    while (k >= 2 && cross(h[k - 1] - h[k - 2], pts[i] - h[k - 2]) <= 0.0) --k;
    h[k++] = pts[i];
  }
  for (std::size_t i = pts.size() - 1, t = k + 1; i-- > 0;) {  // upper hull
    while (k >= t && cross(h[k - 1] - h[k - 2], pts[i] - h[k - 2]) <= 0.0) --k;
    h[k++] = pts[i];
  }
  h.resize(k - 1);
  // Drop vertices too close to their predecessor (Box2D chains need distinct
  // vertices); removing a vertex keeps a convex polygon convex.
  std::vector<glm::dvec2> out;
  for (const glm::dvec2& p : h)
    if (out.empty() || glm::distance(out.back(), p) >= min_spacing_px) out.push_back(p);
  while (out.size() >= 2 && glm::distance(out.back(), out.front()) < min_spacing_px) out.pop_back();
  if (out.size() < 3 || signed_area(out) <= 1e-9) return {};
  return out;
}

namespace {

// distance_to_convex's answer once the nearest edge is known.
PolygonDistance on_edge(const std::vector<glm::dvec2>& poly, glm::dvec2 p, std::size_t edge, bool inside) {
  PolygonDistance r;
  const glm::dvec2 a = poly[edge], b = poly[(edge + 1) % poly.size()];
  r.nearest = closest_on_segment(a, b, p);
  const double best = glm::distance(p, r.nearest);
  const glm::dvec2 e = b - a;
  const double el = glm::length(e);
  const glm::dvec2 edge_normal = el > 0.0 ? glm::dvec2(e.y, -e.x) / el : glm::dvec2(1.0, 0.0);
  if (inside) {
    r.distance_px = -best;
    r.outward = edge_normal;
  } else {
    r.distance_px = best;
    r.outward = best > 0.0 ? (p - r.nearest) / best : edge_normal;
  }
  return r;
}

// Every edge: the nearest one (the first of equals) into `edge`.
PolygonDistance scan_edges(const std::vector<glm::dvec2>& poly, glm::dvec2 p, std::size_t& edge) {
  const std::size_t n = poly.size();
  if (n == 0) {
    PolygonDistance r;
    r.distance_px = std::numeric_limits<double>::infinity();
    return r;
  }
  // Squared distances, one division per edge at most: the layout asks this
  // for every closeup at every step.
  bool inside = n >= 3;
  double best = std::numeric_limits<double>::infinity();
  edge = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dvec2 a = poly[i], e = poly[i + 1 < n ? i + 1 : 0] - a, v = p - a;
    const double c = cross(e, v);
    if (c < 0.0) inside = false;
    const double t = glm::dot(v, e), ee = glm::dot(e, e);
    double d2;
    if (t <= 0.0 || ee <= 0.0) d2 = glm::dot(v, v);
    else if (t >= ee) d2 = glm::dot(v - e, v - e);
    else d2 = c * c / ee;
    if (d2 < best) {
      best = d2;
      edge = i;
    }
  }
  return on_edge(poly, p, edge, inside);
}

}  // namespace

PolygonDistance distance_to_convex(const std::vector<glm::dvec2>& poly, glm::dvec2 p) {
  std::size_t edge = 0;
  return scan_edges(poly, p, edge);
}

PolygonDistance distance_to_convex(const std::vector<glm::dvec2>& poly, glm::dvec2 p, std::size_t& hint) {
  const std::size_t n = poly.size();
  // Outside an edge's line and over its inside: every other border point
  // lies on the polygon's side of that line (convexity), so the foot on
  // this edge is the nearest point.
  for (const std::size_t step : {std::size_t(0), std::size_t(1), n - 1}) {
    if (n < 3 || hint >= n) break;
    const std::size_t i = (hint + step) % n;
    const glm::dvec2 a = poly[i], e = poly[i + 1 < n ? i + 1 : 0] - a, v = p - a;
    const double t = glm::dot(v, e);
    if (cross(e, v) < 0.0 && t > 0.0 && t < glm::dot(e, e)) {
      hint = i;
      return on_edge(poly, p, i, false);
    }
  }
  return scan_edges(poly, p, hint);
}

Gap gap_to_convex(const Outline& o, const std::vector<glm::dvec2>& poly) {
  std::size_t edge = SIZE_MAX;
  return gap_to_convex(o, poly, edge);
}

Gap gap_to_convex(const Outline& o, const std::vector<glm::dvec2>& poly, std::size_t& hint) {
  const PolygonDistance pd = distance_to_convex(poly, o.center_px, hint);
  const glm::dvec2 h = half_extent(o);
  const double support = o.shape == Shape::Circle
                             ? o.radius_px
                             : std::abs(pd.outward.x) * h.x + std::abs(pd.outward.y) * h.y;
  return Gap{pd.distance_px - support, pd.outward};
}

std::vector<glm::dvec2> convex_hull_of_mask(const std::uint8_t* alpha, int width, int height,
                                            int threshold) {
  if (width < 0 || height < 0)
    throw std::invalid_argument("layout: alpha mask: negative size " + std::to_string(width) +
                                "x" + std::to_string(height));
  if (width == 0 || height == 0) return {};
  if (!alpha) throw std::invalid_argument("layout: alpha mask: null pointer");
  std::vector<glm::dvec2> pts;
  for (int y = 0; y < height; ++y) {
    const std::uint8_t* row = alpha + static_cast<std::size_t>(y) * width;
    int xl = -1, xr = -1;
    for (int x = 0; x < width; ++x)
      if (row[x] > threshold) {
        if (xl < 0) xl = x;
        xr = x;
      }
    if (xl < 0) continue;
    pts.push_back({double(xl), double(y)});
    pts.push_back({double(xl), double(y + 1)});
    pts.push_back({double(xr + 1), double(y)});
    pts.push_back({double(xr + 1), double(y + 1)});
  }
  return convex_hull(std::move(pts));
}

double overlap_area(const Outline& a, const Outline& b) {
  if (gap_between(a, b).distance_px >= 0.0) return 0.0;
  if (a.shape == Shape::Circle && b.shape == Shape::Circle) {
    const double d = glm::distance(a.center_px, b.center_px);
    const double r1 = a.radius_px, r2 = b.radius_px;
    if (d <= std::abs(r1 - r2)) return std::numbers::pi * std::pow(std::min(r1, r2), 2);
    const double c1 = std::clamp((d * d + r1 * r1 - r2 * r2) / (2.0 * d * r1), -1.0, 1.0);
    const double c2 = std::clamp((d * d + r2 * r2 - r1 * r1) / (2.0 * d * r2), -1.0, 1.0);
    const double k = (-d + r1 + r2) * (d + r1 - r2) * (d - r1 + r2) * (d + r1 + r2);
    return r1 * r1 * std::acos(c1) + r2 * r2 * std::acos(c2) - 0.5 * std::sqrt(std::max(k, 0.0));
  }
  if (a.shape == Shape::Rect && b.shape == Shape::Rect) {
    const glm::dvec2 lo = glm::max(a.center_px - a.half_px, b.center_px - b.half_px);
    const glm::dvec2 hi = glm::min(a.center_px + a.half_px, b.center_px + b.half_px);
    return std::max(hi.x - lo.x, 0.0) * std::max(hi.y - lo.y, 0.0);
  }
  const Outline& c = a.shape == Shape::Circle ? a : b;
  const Outline& r = a.shape == Shape::Circle ? b : a;
  return circle_rect_area(c.center_px, c.radius_px, r.center_px.x - r.half_px.x,
                          r.center_px.x + r.half_px.x, r.center_px.y - r.half_px.y,
                          r.center_px.y + r.half_px.y);
}

double signed_distance_convex_any(const glm::dvec2* v, int n, glm::dvec2 p) {
  if (n <= 0) return std::numeric_limits<double>::infinity();
  if (n == 1) return glm::distance(v[0], p);
  double a = 0.0;
  for (int i = 0; i < n; ++i) a += cross(v[i], v[(i + 1) % n]);
  const double orient = a >= 0.0 ? 1.0 : -1.0;
  bool inside = n >= 3 && std::abs(a) > 1e-12;
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    const glm::dvec2 s = v[i], e = v[(i + 1) % n];
    if (orient * cross(e - s, p - s) < 0.0) inside = false;
    best = std::min(best, glm::distance(p, closest_on_segment(s, e, p)));
  }
  return inside ? -best : best;
}

bool segments_cross(glm::dvec2 p0, glm::dvec2 p1, glm::dvec2 q0, glm::dvec2 q1) {
  const double o1 = cross(p1 - p0, q0 - p0), o2 = cross(p1 - p0, q1 - p0);
  const double o3 = cross(q1 - q0, p0 - q0), o4 = cross(q1 - q0, p1 - q0);
  return ((o1 > 0.0 && o2 < 0.0) || (o1 < 0.0 && o2 > 0.0)) &&
         ((o3 > 0.0 && o4 < 0.0) || (o3 < 0.0 && o4 > 0.0));
}

// Distance from p along unit u to the border of the convex polygon
// (positive area) that contains p; 0 when p is not inside.
double exit_distance(const std::vector<glm::dvec2>& poly, glm::dvec2 p, glm::dvec2 u) {
  double t = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const glm::dvec2 a = poly[i], b = poly[(i + 1) % poly.size()];
    const glm::dvec2 n(b.y - a.y, a.x - b.x);  // outward
    const double dn = glm::dot(n, u);
    if (dn > 0.0) t = std::min(t, std::max(glm::dot(n, a - p) / dn, 0.0));
  }
  return std::isfinite(t) ? t : 0.0;
}

}  // namespace closeup::layout
