#include "cache/record.h"

#include <cmath>

namespace vrc {

vec3 extrapolate(const CacheRecord& r, const vec3& x) {
  const vec3 dx = x - r.position;
  vec3 out;
  for (int c = 0; c < 3; ++c) {
    float L = r.value[c];
    float dL = dot(r.gradient[c], dx);
    // Below this the ratio grad/L is noise: fall back to the clamped linear model.
    if (L > 1e-12f) {
      out[c] = L * std::exp(std::fmin(dL / L, 30.0f));
    } else {
      out[c] = std::fmax(0.0f, L + dL);
    }
  }
  return out;
}

}  // namespace vrc
