// Direction sampling on the host, the twins of kernels/device/sampling.h for the host-side walks
// (the camera pass's gather rays, the planner's light-reach walks).
#pragma once
#include <algorithm>
#include <cmath>
#include "math/vec3.h"

namespace vrc {

// Cosine-weighted direction about unit n (the distribution of kernels/device/sampling.h).
inline vec3 cosine_direction(float u1, float u2, const vec3& n) {
  const vec3 a = std::fabs(n.x) > 0.9f ? vec3(0, 1, 0) : vec3(1, 0, 0);
  const vec3 b1 = normalize(cross(a, n)), b2 = cross(n, b1);
  const float r = std::sqrt(u1), phi = 6.2831853f * u2;
  return b1 * (r * std::cos(phi)) + b2 * (r * std::sin(phi)) + n * std::sqrt(std::max(0.0f, 1.0f - u1));
}

}  // namespace vrc
