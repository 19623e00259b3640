// Screen-domain geometry of closeups in double precision: outlines (circle or
// axis-aligned rectangle), signed gaps between them and to the image border,
// convex polygons (the overview silhouette), overlap areas. Pure functions;
// the force layout, the fans, the shadows and the quality figures share them.
//
// Screen coordinates are pixels, x right, y down (image rows top to bottom);
// pixel (x, y) covers [x, x+1) x [y, y+1), its centre is (x + 0.5, y + 0.5).
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

namespace closeup::layout {

// 3D closeups are circles, 2D closeups rectangles (paper 3.1).
enum class Shape { Circle, Rect };

// A closeup's screen domain.
struct Outline {
  Shape shape = Shape::Circle;
  glm::dvec2 center_px{0.0};  // px
  double radius_px = 0.0;     // Circle: radius, px (>= 0)
  glm::dvec2 half_px{0.0};    // Rect: half width, half height, px (>= 0)
};

// Golden-angle spiral (the searches for a free spot): the unit direction
// of point k, (cos, sin) of k times pi (3 - sqrt 5); point k lies at
// sqrt(k) steps from the centre in that direction. Tabled (the first 1024
// points), bit for bit the same values as computed.
inline constexpr double kGoldenAngle = 2.39996322972865332;  // rad
glm::dvec2 golden_direction(int k);

// Scales the outline's size (radius or half size) by f about its centre.
void scale(Outline& o, double f);
// Half extents of the outline's bounding box, px.
glm::dvec2 half_extent(const Outline& o);
// Half the width of the outline along the image row whose centre is at
// height y_centre, px; negative where the row misses it.
double row_half_width(const Outline& o, double y_centre);
// Area in px^2.
double area(const Outline& o);
// Signed distance from p to the outline's border, px: negative inside.
double signed_distance(const Outline& o, glm::dvec2 p);

// Shortest border-to-border vector between two outlines (the paper's V_kj).
struct Gap {
  double distance_px = 0.0;  // >= 0: free space between the borders; < 0: penetration depth
  glm::dvec2 normal{1.0, 0.0};  // unit, from a towards b (the direction that separates them)
};
// `fallback` (unit) is the normal used where the direction is undefined
// (coincident centres), so callers stay deterministic and NaN-free.
Gap gap_between(const Outline& a, const Outline& b, glm::dvec2 fallback = {1.0, 0.0});

// Gap between the outline and the border of the image [0,w] x [0,h]: the
// smallest free distance to any of the four edges (negative: sticks out),
// normal = the inward normal of that edge.
Gap gap_to_image(const Outline& o, int width_px, int height_px);

// Moves the outline (and shrinks it, keeping its aspect, when it is larger
// than the image) so that it lies inside [0,w] x [0,h]. Returns true when it
// changed anything.
bool clamp_into_image(Outline& o, int width_px, int height_px);

// --- convex polygons -------------------------------------------------------

// Signed area (shoelace) in px^2. The polygons of this module are ordered so
// that it is positive (counter-clockwise as numbers; on screen, with y down,
// that looks clockwise). Then the right-hand normal (dy, -dx) of each edge
// points outwards.
double signed_area(const std::vector<glm::dvec2>& poly);

// Convex hull (Andrew's monotone chain) of points, positive signed area, no
// repeated first vertex, collinear points and points closer than
// `min_spacing_px` to the previous vertex removed. Fewer than 3 distinct
// points give an empty hull. Deterministic: input order does not matter.
std::vector<glm::dvec2> convex_hull(std::vector<glm::dvec2> points, double min_spacing_px = 0.5);

// Signed distance from p to a convex polygon (positive signed area), px:
// negative inside. `outward` is the unit normal of the polygon at the nearest
// border point pointing away from the polygon interior.
struct PolygonDistance {
  double distance_px = 0.0;
  glm::dvec2 nearest{0.0};
  glm::dvec2 outward{1.0, 0.0};
};
PolygonDistance distance_to_convex(const std::vector<glm::dvec2>& poly, glm::dvec2 p);
// The same, for a point that moves a little between queries: `hint` (in
// and out; any value at first) is the nearest edge of the last query. Where
// p lies outside that edge or a neighbour of it, over its inside, that edge
// is the nearest one (convexity) and the others are not looked at; else all
// are, as above, and hint becomes the nearest. The answers agree (up to
// rounding where two edges are equally near).
PolygonDistance distance_to_convex(const std::vector<glm::dvec2>& poly, glm::dvec2 p, std::size_t& hint);

// Approximate gap between an outline and a convex polygon: signed distance
// of the centre minus the outline's support along the normal at the nearest
// point (exact for circles and wherever the nearest feature is an edge).
Gap gap_to_convex(const Outline& o, const std::vector<glm::dvec2>& poly);
// The same from the hinted nearest edge (distance_to_convex above).
Gap gap_to_convex(const Outline& o, const std::vector<glm::dvec2>& poly, std::size_t& hint);

// Distance from p along unit u to the border of the convex polygon
// (positive area) that contains p; 0 when p is not inside.
double exit_distance(const std::vector<glm::dvec2>& poly, glm::dvec2 p, glm::dvec2 u);

// The overview silhouette: convex hull of the pixels whose alpha exceeds
// `threshold` (0..255), built from the outer corners of each row's leftmost
// and rightmost such pixel. alpha is row-major, width*height bytes, row 0 at
// the top. Empty when fewer than one pixel passes.
std::vector<glm::dvec2> convex_hull_of_mask(const std::uint8_t* alpha, int width, int height,
                                            int threshold);

// --- areas -----------------------------------------------------------------

// Area of the intersection of two outlines, px^2. Exact for circle/circle and
// rect/rect; circle/rect by quadrature (relative error below 1e-6).
double overlap_area(const Outline& a, const Outline& b);

// Signed distance from p to a convex polygon given by its vertices in either
// order (for fan triangles), px, negative inside. Degenerate polygons (a
// segment or a point) give the distance to that segment or point.
double signed_distance_convex_any(const glm::dvec2* v, int n, glm::dvec2 p);

// The point of segment [a, b] nearest to p (a when a = b).
glm::dvec2 closest_on_segment(glm::dvec2 a, glm::dvec2 b, glm::dvec2 p);

// True when segments p0-p1 and q0-q1 cross properly (intersect in one point
// interior to both).
bool segments_cross(glm::dvec2 p0, glm::dvec2 p1, glm::dvec2 q0, glm::dvec2 q1);

}  // namespace closeup::layout
