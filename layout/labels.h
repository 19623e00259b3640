// Text placement (docs/design.md gives it to layout/): where each closeup's label
// box goes. A label sits in free space touching its closeup: below it, else
// above, right or left of it, first centred on that side, then slid along
// it; free means inside the image and covering neither the overview's
// foreground, a closeup, an earlier label, a fan nor a mark drawn over the
// overview (its scale bar and orientation letters). Where no such place
// touches the closeup, the nearest free place away from it (up to a
// quarter of the image, then anywhere); else the first touching place
// that covers only fans, then the nearest place away covering only fans;
// where there is none at all, the place covering the fewest closeups and
// labels, then the least foreground (text over text is unreadable). Plain
// geometry: the caller measures the text, this only places boxes.
//
// Units: px, x right, y down (docs/design.md); a label box is the axis-aligned
// rectangle [origin, origin + size).
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "layout/fan.h"
#include "layout/geometry.h"

namespace closeup::layout {

// Distances of the rule. No defaults here: the frame's decoration style owns
// the values (host/frame/decoration_style.h).
struct LabelSpacing {
  double below_above_px;  // gap between the closeup's box and a label below or above it
  double side_px;         // gap between the closeup's box and a label right or left of it
  double image_margin_px; // a label keeps this far from the image border
};

// What a label must not cover besides closeups and other labels.
struct LabelObstacles {
  // The overview's foreground: width*height bytes, row-major, row 0 at the
  // top; a pixel whose value exceeds `threshold` is foreground. Null: none.
  const std::uint8_t* foreground = nullptr;
  int threshold = 0;
  std::vector<Fan> fans;  // the fans as drawn (any number, in any order)
  // Optional: closeup i's anchor, with fans[i] closeup i's fan (one each).
  // place_labels_making_room may then move a closeup (its fan follows).
  std::vector<glm::dvec2> anchors;
  // Boxes drawn over the overview that text must not cover (its scale bar
  // and orientation letters): [lo, hi), px.
  struct Mark {
    glm::dvec2 lo, hi;
  };
  std::vector<Mark> marks;
};

// The place a label took. Below..Left: touching its closeup on that side
// (possibly slid along it); Away: in free space off its closeup; Clamped:
// no free place anywhere, the place off the foreground that covers least.
enum class LabelSide { Below, Above, Right, Left, Away, Clamped };

struct PlacedLabel {
  glm::dvec2 origin_px{0.0};  // top-left corner of the label box, px
  LabelSide side = LabelSide::Below;
  bool free = true;           // inside the image, covering no foreground, closeup, earlier label, fan nor mark
  int form = 0;               // which of the label's forms (place_labels with forms) took the place
};

// Places label i (box size `sizes[i]`, px, >= 0) next to closeup i
// (`closeups[i]`, its screen domain) in index order, so that earlier labels
// take their places first. Closeups are compared by their exact outlines,
// fans by their triangles. Every label stays inside the image whenever it
// fits. `sizes` and `closeups` have the same length (asserted). Nothing here
// throws: any input gives positions.
std::vector<PlacedLabel> place_labels(const std::vector<glm::dvec2>& sizes, const std::vector<Outline>& closeups,
                                      int width_px, int height_px, const LabelSpacing& spacing,
                                      const LabelObstacles& obstacles = {});

// The same where label i may take any of forms[i] (box sizes, e.g. its text
// on one, two or three lines; at least one each), preferred in that order:
// a place touching the closeup in any form wins over a place away from it,
// which takes the first form. PlacedLabel::form says which was used.
std::vector<PlacedLabel> place_labels(const std::vector<std::vector<glm::dvec2>>& forms,
                                      const std::vector<Outline>& closeups, int width_px, int height_px,
                                      const LabelSpacing& spacing, const LabelObstacles& obstacles = {});

// As place_labels, but before a label goes away from its closeup (or over
// a fan), the closeup gives way: it shrinks about its centre to 85%, 70%
// or 55% of its size where that frees a place touching it; else, given
// obstacles.anchors, it moves (up to three of its sizes, at 100/85/70% of
// its size, centre on a whole pixel) to the nearest spot where its label
// touches it, inside the image, off the other closeups and placed labels,
// on no more foreground and crossing no more fans than before, its fan
// covering no placed label. `closeups` holds the sizes and places used on
// return; `shrunk`, when given, gets each closeup's size factor (1: unchanged).
// A closeup with pinned[i] true (where given) neither shrinks nor moves.
std::vector<PlacedLabel> place_labels_making_room(const std::vector<glm::dvec2>& sizes,
                                                  std::vector<Outline>& closeups, int width_px, int height_px,
                                                  const LabelSpacing& spacing, const LabelObstacles& obstacles = {},
                                                  std::vector<double>* shrunk = nullptr,
                                                  const std::vector<bool>& pinned = {});
// With forms, as place_labels with forms: every form is tried touching the
// closeup before it shrinks, at each size before it moves.
std::vector<PlacedLabel> place_labels_making_room(const std::vector<std::vector<glm::dvec2>>& forms,
                                                  std::vector<Outline>& closeups, int width_px, int height_px,
                                                  const LabelSpacing& spacing, const LabelObstacles& obstacles = {},
                                                  std::vector<double>* shrunk = nullptr,
                                                  const std::vector<bool>& pinned = {});

// Figures of a label placement: how many label pixels (pixel centres in a
// label box) lie on the foreground, and how far labels are from their
// closeups (box to outline, px; 0 when touching within the spacing).
struct LabelQuality {
  long foreground_px = 0;
  double mean_distance_px = 0.0, max_distance_px = 0.0;
  int touching = 0;  // labels placed on a side of their closeup
  // Overlaps (open: touching is none): label-closeup pairs (the closeups'
  // exact outlines), label-label pairs, label-fan pairs (visible fans) and
  // label-mark pairs (obstacles.marks).
  int over_closeups = 0, over_labels = 0, over_fans = 0, over_marks = 0;
};
LabelQuality measure_labels(const std::vector<glm::dvec2>& sizes, const std::vector<Outline>& closeups,
                            const std::vector<PlacedLabel>& placed, int width_px, int height_px,
                            const LabelObstacles& obstacles);

}  // namespace closeup::layout
