#include "host/frame/cine.h"

#include <glm/gtc/quaternion.hpp>

namespace closeup {

Scene cine_scene(const Scene& start, const std::vector<Closeup>& previous, double turn_deg) {
  Scene s = start;
  s.overview.azimuth_deg = start.overview.azimuth_deg + turn_deg;
  if (previous.size() == start.closeups.size()) s.closeups = previous;
  // The rotation from the start's, not the previous frame's: no drift over
  // many frames.
  const glm::dquat about_z = glm::angleAxis(glm::radians(turn_deg), glm::dvec3(0, 0, 1));
  for (size_t k = 0; k < s.closeups.size(); ++k)
    if (s.closeups[k].kind == CloseupKind::Volume3D) {
      const glm::dvec4& q0 = start.closeups[k].rotation;
      const glm::dquat q = about_z * glm::dquat(q0.x, q0.y, q0.z, q0.w);
      s.closeups[k].rotation = {q.w, q.x, q.y, q.z};
    }
  return s;
}

}  // namespace closeup
