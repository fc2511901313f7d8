#include "cache/record.h"

#include <algorithm>
#include <cmath>

namespace vrc {

namespace {
constexpr float kMaxRise = 4.0f;
}

vec3 extrapolate(const CacheRecord& r, const vec3& x) {
  const vec3 dx = x - r.position;
  vec3 out;
  for (int c = 0; c < 3; ++c) {
    float L = r.value[c];
    float dL = dot(r.gradient[c], dx);
    // Below this the ratio grad/L is noise: fall back to the clamped linear model.
    if (r.constant) {
      out[c] = L;
    } else if (r.linear) {
      // A least-squares plane through noisy neighbours: the model the fit assumed. Blends of planes
      // are exact for linear fields; the exponential's convexity would turn the fit's noise into
      // bias where L is small and its fitted gradient large (the edge of a lit region).
      out[c] = L + std::clamp(dL, -L, L);
    } else if (L > 1e-12f) {
      float t = dL / L;
      // Falling: the exponential. Rising: its second-order Taylor polynomial, which agrees to
      // O(t^3) but grows only quadratically: near an emission edge (a spot cone) L vanishes linearly,
      // grad L / L is huge, and exp(t) there would explode where the truth grows linearly.
      // Within a valid radius t stays O(1); the cap only keeps a misjudged record from producing an
      // outlier (at t = 4 the polynomial is 13 L).
      t = std::fmin(t, kMaxRise);
      out[c] = t <= 0.0f ? L * std::exp(t) : L * (1.0f + t + 0.5f * t * t);
    } else {
      out[c] = std::fmax(0.0f, L + dL);
    }
  }
  return out;
}

}  // namespace vrc
