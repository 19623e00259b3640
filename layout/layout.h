// Closeup layout (paper 3.2): importance to size, and the force model that
// places closeups between the image border and the overview rendering, near
// their anchors, without overlaps. Box2D runs it; none of its types appear
// here. Plain structs in, plain structs out.
//
// Units: pixels (px), x right, y down, as in docs/design.md; time in seconds of
// simulated time (the physics' fixed step), not wall-clock.
//
// The model, step by step (run_layout):
//  1. Sizes from importance (or fixed by hand); if the unpinned closeups
//     would cover more than max_fill of the free area, all of them shrink by
//     one factor (Result::fit_scale).
//  2. Start: where a closeup already is (has_position, pinned). In a fresh
//     layout around a silhouette (no closeup has a position), the closeups
//     start in boundary order: on the ring halfway between silhouette and
//     image border, in their anchors' angular order around the silhouette's
//     centre, spread so that neighbours keep a gap (layout/boundary_order.h),
//     and pairs whose fans still cross swap places where that lowers the
//     crossings (layout/fan_order.h). Otherwise a new closeup starts at the
//     free spot nearest to its point on the ring (no silhouette: its
//     anchor), or, added to a laid-out set, near its anchor: at the nearest
//     free spot whose fan crosses no other, out to four of its sizes beyond
//     the nearest free spot, else where it crosses fewest; new ones take
//     their spots in order of importance.
//  3. Physics: the image border and the silhouette are static one-sided
//     chains (a closeup can leave the body but not enter it); each step
//     applies, in item order,
//       F_c = c_c (N_img g_ov + N_ov g_img) / (g_img + g_ov)  (zero halfway:
//             g = border-to-border gaps, N = the borders' normals; the four
//             image edges' normals blended by softmin so corners don't flip),
//       F_d = c_d i_k V_kj/|V_kj| from every closeup k closer than
//             distribution_range (tapering to 0 there),
//       F_a = c_a i (anchor - centre)/|anchor - centre| (tapered within
//             anchor_taper_radii of the anchor),
//     until the kinetic energy stays below settle_energy, or no closeup moves
//     more than settle_step_frac per step, or max_steps; after
//     cool_after_steps the forces fade so that jitter dies out.
//  4. Jams (pairs pressed more than ~1 px into each other): the less
//     important closeup shrinks by 8% and the physics goes on (max_reliefs).
//  5. A double-precision separation pass pushes remaining overlaps apart
//     (less important closeups move more, pinned ones not) and, only if that
//     cannot work, shrinks all unpinned closeups by a common factor. It
//     ignores the silhouette: where space runs out, closeups may cover the
//     body rather than each other.
//  6. Fan order: an unpinned closeup that did not start at rest (below)
//     and whose fan still crosses others moves to the nearest spot within
//     four of its sizes, free of the image border, the silhouette and the
//     other closeups, where it crosses fewer; where no such spot exists at
//     its size, at 85%, 70% or 55% of it. When every place crosses, the
//     fewest crossings win. Then pairs of closeups without a position whose
//     fans still cross trade places, or are placed again one after the
//     other (out to eight sizes), where that lowers their crossings, and
//     the moves run once more (layout/fan_order.h).
// A re-layout moves only what needs it: a closeup with a position that lies
// free there (inside the image, off the silhouette and the other closeups)
// starts asleep in the physics and moves only when another pushes it.
//
// Bad input (non-finite numbers, importance outside (0, 1], non-positive
// sizes, empty image) throws std::invalid_argument with one line naming the
// field, e.g. "layout: items[3].importance: must be in (0, 1], got 1.5".
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "layout/geometry.h"

namespace closeup::layout {

// One closeup's screen domain, as the layout sees it.
struct Item {
  Shape shape = Shape::Circle;   // Circle: 3D closeup; Rect: 2D closeup
  glm::dvec2 anchor_px{0.0};     // the anchor's projection in the overview, px
  double importance = 0.5;       // (0, 1]: sets the size and weights the forces
  double aspect = 1.0;           // Rect: width / height of the shown section (> 0); Circle: unused
  // false: the size follows the importance (size_for_importance);
  // true: radius_px / size_px below are the wanted size (set by a resize).
  bool fixed_size = false;
  double radius_px = 0.0;        // Circle radius, px: input when fixed_size, output always (Rect: half the smaller side)
  glm::dvec2 size_px{0.0};       // Rect width, height, px: input when fixed_size, output always
  glm::dvec2 center_px{0.0};     // centre, px: input when has_position or pinned, output always
  bool has_position = false;     // start from center_px (coherence); false: start near the anchor
  // Placed by hand: stays at center_px (clamped into the image); of two
  // pinned closeups that overlap, the less important one gives way.
  bool pinned = false;
  // (0, 1]: how much smaller than its wanted size (after the common crowding
  // factor) the layout had to make this closeup to relieve a jam. Output; an
  // input with has_position starts from it, so a re-layout stays where the
  // last one ended. LayoutSession resets it to 1 when size or importance change.
  double squeeze = 1.0;
  int id = -1;                   // caller's tag, passed through unchanged
  // What the closeup shows, in the overview: a disc of this radius about
  // the anchor (its domain's projection, px; 0: none). Bright structure
  // there is not hidden when another closeup covers it (layout/saliency.h).
  double shows_radius_px = 0.0;
};

struct Params {
  // Importance to size: the diameter of a circle goes linearly from
  // min_size_frac (importance -> 0) to max_size_frac (importance 1) times
  // min(width, height); a rectangle of the same importance has the same area.
  double min_size_frac = 0.08;
  double max_size_frac = 0.24;
  // When the wanted closeups (not pinned) cover more than this fraction of
  // the free area (image minus overview hull, at least a quarter of the
  // image), all of them shrink by one common factor before the physics.
  double max_fill = 0.45;

  // The paper's force constants. Closeups have unit mass, so forces are
  // accelerations; each constant is in px/s^2 per px of image diagonal, so
  // the layout scales with the image (the paper makes c_a proportional to
  // the image size; we do the same for c_c and c_d).
  double c_c = 5.0;   // centering: halfway between image border and overview border
  double c_d = 1.5;   // distribution: repulsion between adjacent closeups, times i_k
  double c_a = 2.0;   // anchor attraction, times i_k
  // Closeups closer than this (border to border, fraction of the diagonal)
  // are adjacent; the distribution force tapers linearly to 0 there.
  double distribution_range_frac = 0.08;
  // The anchor force tapers linearly to 0 within this many closeup radii of
  // the anchor, so a closeup that reaches its anchor rests instead of jittering.
  double anchor_taper_radii = 0.5;
  double damping = 4.0;  // linear damping, 1/s

  // Simulation: fixed step and iteration counts (determinism). A fortieth
  // of a second: a layout takes a fifth fewer steps than at 1/60 s, and
  // sixteen velocity iterations keep 1/60 s's crossings and labels (at
  // 1/40 s twelve put body-32's labels farther after their room step, and
  // at 1/30 s the others move more when one closeup is added;
  // bench/README.md, layout, physics pass).
  double time_step_s = 1.0 / 40.0;
  int velocity_iterations = 16;
  int position_iterations = 8;
  // After cool_after_steps, or as soon as the kinetic energy stops falling
  // (a 25-step window's mean above 0.8 times the previous one), all forces
  // fade by cool_rate per step, down to min_temperature of their strength:
  // the equilibrium stays, but the contact jitter of bodies pressed together
  // dies out and the motion settles.
  int cool_after_steps = 600;
  double cool_rate = 0.975;
  double min_temperature = 0.01;
  int min_steps = 20;
  int max_steps = 2000;  // main run; each jam relief may run max(200, max_steps / 4) more
  // Settled when the mean kinetic energy per closeup, 0.5 v^2 with v in
  // image diagonals per second, stays below this for settle_window steps.
  double settle_energy = 2e-7;
  // ... or while no closeup moves more than this per step (image
  // diagonals; 3.5e-5 is 0.05 px at 1024 px): the bodies have settled even
  // where a few still creep, and the separation and fan passes follow.
  double settle_step_frac = 3.5e-5;
  int settle_window = 10;

  // Jams: closeups that the physics leaves more than ~1 px (at 1024 px)
  // deep in one another are squeezed; the less important of each such pair
  // shrinks by 8% and the physics goes on, at most this many times.
  int max_reliefs = 8;

  // Fan order: a fresh layout starts in boundary order, and closeups without
  // a position whose fans cross move (or shrink) to cross fewer (steps 2, 6).
  bool fan_order = true;

  // Final separation: every pair ends at least this far apart, px.
  double separation_margin_px = 0.01;
};

struct Input {
  int width = 0, height = 0;  // image size, px (> 0)
  // Convex polygon of the overview foreground (px), e.g. convex_hull_of_mask
  // of the overview alpha; any point set is accepted (its convex hull is
  // used). Empty: no overview border, no centering force.
  std::vector<glm::dvec2> overview_hull;
  std::vector<Item> items;  // processed in this order (determinism)
  Params params;
  // The overview's displayed intensity (width*height bytes, row-major, row 0
  // at the top; empty: none): after the fans, closeups that hide bright
  // structure move to hide less (layout/saliency.h).
  std::vector<std::uint8_t> saliency;
};

struct Result {
  std::vector<Item> items;  // same order as the input; sizes and centres filled, has_position set
  double fit_scale = 1.0;   // common factor the crowding checks applied to unpinned sizes (<= 1)
  int steps = 0;            // physics steps run, jam reliefs included
  bool settled = false;     // motion fell below settle_energy before max_steps
  double ms = 0.0;          // wall-clock time of run_layout, ms (measurement only)
  // Wall-clock time of its stages, ms (measurement only): sizes and start
  // positions (steps 1-2), the force loop and Box2D's steps (3-4), the
  // separation (5), the fan order's moves (6), the saliency moves (7).
  struct StageMs {
    double start = 0.0, forces = 0.0, box2d = 0.0, separation = 0.0, fan_order = 0.0, saliency = 0.0;
  } stage_ms;
};

// Diameter (px) of a circle closeup of this importance in a width x height
// image: min + (max - min) * importance, monotone increasing.
double size_for_importance(double importance, int width, int height, const Params& p = {});
// The wanted screen size of an item (ignores position): radius for circles,
// (w, h) with w / h = aspect and the circle's area for rectangles.
Item sized(const Item& item, int width, int height, const Params& p = {});
// The item's outline (shape, centre, radius or half size).
Outline outline_of(const Item& item);

// The force layout. Deterministic: the same Input gives the same Result
// (bit for bit, apart from `ms`) on every run of the same binary.
// Guarantees: no two closeups overlap (every gap >= separation_margin_px up
// to rounding), all lie inside the image, nothing is NaN. Where the
// physics cannot make room, unpinned closeups shrink by a common factor.
Result run_layout(const Input& in);

}  // namespace closeup::layout
