#include "cache/record.h"

#include <algorithm>
#include <cmath>

namespace vrc {

namespace {
constexpr float kMaxRise = 4.0f;

// One channel of value L whose gradient along the offset is dL (see extrapolate).
float extrapolate_channel(const CacheRecord& r, float L, float dL) {
  if (r.constant) return L;
  if (r.linear) {
    // A least-squares plane through noisy neighbours: the model the fit assumed. Blends of planes
    // are exact for linear fields; the exponential's convexity would turn the fit's noise into
    // bias where L is small and its fitted gradient large (the edge of a lit region).
    return L + std::clamp(dL, -L, L);
  }
  // Below this the ratio grad/L is noise: fall back to the clamped linear model.
  if (!(L > 1e-12f)) return std::fmax(0.0f, L + dL);
  // Falling: the exponential. Rising: its second-order Taylor polynomial, which agrees to
  // O(t^3) but grows only quadratically: near an emission edge (a spot cone) L vanishes linearly,
  // grad L / L is huge, and exp(t) there would explode where the truth grows linearly.
  // Within a valid radius t stays O(1); the cap only keeps a misjudged record from producing an
  // outlier (at t = 4 the polynomial is 13 L).
  const float t = std::fmin(dL / L, kMaxRise);
  return t <= 0.0f ? L * std::exp(t) : L * (1.0f + t + 0.5f * t * t);
}
}  // namespace

vec3 extrapolate(const CacheRecord& r, const vec3& x) {
  const vec3 dx = x - r.position;
  vec3 out;
  for (int c = 0; c < 3; ++c) out[c] = extrapolate_channel(r, r.value[c], dot(r.gradient[c], dx));
  return out;
}

vec3 extrapolate_sh(const CacheRecord& r, const vec3& x, const float* basis, int count) {
  const vec3 dx = x - r.position;
  const size_t n = std::min(r.sh.size() / 3, size_t(count));
  vec3 L(0.0f), dL(0.0f);
  for (size_t k = 0; k < n; ++k) {
    for (int c = 0; c < 3; ++c) {
      L[c] += basis[k] * r.sh[3 * k + c];
      if (!r.constant) dL[c] += basis[k] * dot(r.sh_gradient[3 * k + c], dx);
    }
  }
  vec3 out;
  // Below 0 the truncated series rang (or its coefficients are noisy): nothing scatters that way.
  for (int c = 0; c < 3; ++c) {
    const float v = extrapolate_channel(r, std::fmax(L[c], 0.0f), dL[c]);
    out[c] = std::isfinite(v) ? std::fmax(v, 0.0f) : 0.0f;
  }
  return out;
}

}  // namespace vrc
