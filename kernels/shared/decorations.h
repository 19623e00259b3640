// Signed distances of the screen-space shapes the composite pass draws
// (closeup outlines, shadows, fans), negative inside, in pixels.
#ifndef CLOSEUP_DECORATIONS_H
#define CLOSEUP_DECORATIONS_H

#include "cl_compat.h"

CU_FN float sd_circle(float px, float py, float cx, float cy, float r) {
  const float dx = px - cx, dy = py - cy;
  return sqrt(dx * dx + dy * dy) - r;
}

// Axis-aligned box of half size (hx, hy) about (cx, cy).
CU_FN float sd_box(float px, float py, float cx, float cy, float hx, float hy) {
  const float qx = fabs(px - cx) - hx, qy = fabs(py - cy) - hy;
  const float ox = fmax(qx, 0.0f), oy = fmax(qy, 0.0f);
  return sqrt(ox * ox + oy * oy) + fmin(fmax(qx, qy), 0.0f);
}

// Distance from p to segment a-b.
CU_FN float seg_dist(float px, float py, float ax, float ay, float bx, float by) {
  const float ex = bx - ax, ey = by - ay, wx = px - ax, wy = py - ay;
  const float ee = ex * ex + ey * ey;
  const float t = ee > 0.0f ? clamp((wx * ex + wy * ey) / ee, 0.0f, 1.0f) : 0.0f;
  const float dx = wx - ex * t, dy = wy - ey * t;
  return sqrt(dx * dx + dy * dy);
}

// Triangle a, b, c (either winding).
CU_FN float sd_triangle(float px, float py, float ax, float ay, float bx, float by, float cx, float cy) {
  const float d = fmin(seg_dist(px, py, ax, ay, bx, by), fmin(seg_dist(px, py, bx, by, cx, cy), seg_dist(px, py, cx, cy, ax, ay)));
  const float c0 = (bx - ax) * (py - ay) - (by - ay) * (px - ax);
  const float c1 = (cx - bx) * (py - by) - (cy - by) * (px - bx);
  const float c2 = (ax - cx) * (py - cy) - (ay - cy) * (px - cx);
  const bool inside = (c0 >= 0.0f && c1 >= 0.0f && c2 >= 0.0f) || (c0 <= 0.0f && c1 <= 0.0f && c2 <= 0.0f);
  return inside ? -d : d;
}

// One-pixel anti-aliased coverage of a shape at signed distance d.
CU_FN float coverage(float d) { return clamp(0.5f - d, 0.0f, 1.0f); }

#endif
