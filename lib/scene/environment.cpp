#include "scene/environment.h"

#include <algorithm>

namespace vrc {

float environment_power_factor(float scene_radius) {
  const float r2 = std::max(scene_radius * scene_radius, 1e-6f);
  return 4.0f * 3.14159265f * 3.14159265f * r2;
}

}  // namespace vrc
