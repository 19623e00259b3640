// The tiles a set of closeups covers on screen, for tests of what a frame
// re-casts (frame_test, viewer_controller_test).
#pragma once

#include <set>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include "host/scene/scene.h"

namespace closeup {

// The tiles (CU_TILE px, tile (tx, ty) covers x in [16 tx, 16 tx + 16)) that
// the bounding boxes of the closeups' screen domains touch, one px of margin
// each side: what moving a closeup from `a` to `b`, or editing both, must
// re-cast.
inline size_t tiles_of(const std::vector<Closeup>& cs, int W, int H) {
  std::set<std::pair<int, int>> t;
  for (const Closeup& c : cs) {
    const glm::dvec2 half = c.kind == CloseupKind::Volume3D ? glm::dvec2(*c.radius_px) : 0.5 * *c.size_px;
    const glm::dvec2 lo = glm::max(glm::floor((*c.center_px - half - 1.0) / 16.0), glm::dvec2(0));
    const glm::dvec2 hi = glm::min(glm::floor((*c.center_px + half + 1.0) / 16.0),
                                   glm::dvec2((W + 15) / 16 - 1, (H + 15) / 16 - 1));
    for (int y = int(lo.y); y <= int(hi.y); ++y)
      for (int x = int(lo.x); x <= int(hi.x); ++x) t.insert({x, y});
  }
  return t.size();
}

}  // namespace closeup
