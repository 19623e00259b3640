// Interaction with a laid-out set of closeups (paper 3.3), for the viewer:
// add, remove, move (pushes the others aside, never overlaps), resize,
// change importance or anchor, pin/unpin, re-layout. Every re-layout starts
// from the current positions, so a change moves the others only a little.
// Closeups are named by handles that stay valid until removed.
#pragma once

#include <vector>

#include "layout/layout.h"

namespace closeup::layout {

class LayoutSession {
 public:
  using Handle = int;

  // Image size in px (> 0). Throws std::invalid_argument otherwise.
  LayoutSession(int width_px, int height_px, Params params = {});

  void set_image_size(int width_px, int height_px);
  // The overview silhouette (px), e.g. convex_hull_of_mask of its alpha.
  void set_overview_hull(std::vector<glm::dvec2> hull_px);
  void set_params(const Params& params);

  // Adds a closeup; item.id is replaced by the returned handle. Without
  // has_position it starts near its anchor at the next relayout.
  Handle add(Item item);
  // Unknown handles throw std::invalid_argument.
  void remove(Handle h);
  // Places the closeup's centre at center_px (px) by hand and pins it; at
  // the next relayout it travels there from where it is, pushing the others.
  void move(Handle h, glm::dvec2 center_px);
  // Multiplies the closeup's current (laid-out) size by scale (> 0); from
  // then on its size is fixed instead of following its importance.
  void resize(Handle h, double scale);
  // New importance in (0, 1]; the size follows the importance again.
  void set_importance(Handle h, double importance);
  void set_anchor(Handle h, glm::dvec2 anchor_px);
  void pin(Handle h, bool pinned);

  // Runs the layout from the current state and keeps its positions.
  const Result& relayout();
  // The last relayout's result; its items carry their handle as id.
  const Result& result() const { return result_; }
  // The wanted state of a closeup (the input of the next relayout).
  const Item& item(Handle h) const;
  // Handles in layout order (the order of adding).
  std::vector<Handle> handles() const;
  bool contains(Handle h) const { return index_of(h) >= 0; }

 private:
  int index_of(Handle h) const;
  int checked(Handle h) const;

  int width_, height_;
  Params params_;
  std::vector<glm::dvec2> hull_;
  std::vector<Item> items_;
  std::vector<glm::dvec2> sweep_from_;  // per item; NaN = no move pending
  Result result_;
  Handle next_ = 1;
};

}  // namespace closeup::layout
