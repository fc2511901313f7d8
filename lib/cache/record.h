// A radiance-cache record and its extrapolation (ARCHITECTURE.md section 2).
#pragma once
#include <array>
#include <cmath>
#include <vector>
#include "math/vec3.h"

namespace vrc {

struct CacheRecord {
  vec3 position;
  vec3 value;                    // RGB in-scattered radiance at position
  std::array<vec3, 3> gradient;  // gradient[c] = grad of channel c with respect to position
  float radius = 0;              // valid radius R (world units)
  int medium = -1;               // records only serve queries in their own medium
  bool near_surface = false;     // a surface lies within R: serve only queries that see the centre
  float clearance = 0;           // ... but no surface lies within this distance: no check needed there
  bool constant = false;         // no extrapolation: the value as it is (noisy components: see extrapolate)
  bool linear = false;           // first-order extrapolation, clamped to [0, 2L] (gradients fitted to neighbours)
  // A record on a surface: its unit normal (zero for records in media). It serves only queries on
  // a surface facing the same way (within ~18 deg) and within 5 % of R of its plane, so a floor
  // record does not serve a box top above it or a wall meeting it.
  vec3 normal{0.0f};
  // Spherical-harmonic records (anisotropic media, docs/rc.md): the incident radiance's
  // coefficients, sh[3 k + c] for basis function k (kernels/shared/sh.h) and channel c, and their
  // gradients, sh_gradient[3 k + c]; value then holds the direction average (the l = 0 term). Empty
  // for RGB records, which pay nothing for them.
  std::vector<float> sh;
  std::vector<vec3> sh_gradient;
};

// Y_00 = 1 / sqrt(4 pi): a spherical-harmonic record's direction average is c_00 Y_00.
constexpr float kShY00 = 0.282094792f;

// The record's surface normal, or null for a record in a medium.
inline const vec3* surface_normal(const CacheRecord& r) { return dot(r.normal, r.normal) > 0.0f ? &r.normal : nullptr; }

// Whether a surface record may serve a query on a surface with unit normal n at x (see normal); a
// query in a medium (n null) only records in media.
inline bool serves_surface(const CacheRecord& r, const vec3& x, const vec3* n) {
  if (!n) return !surface_normal(r);
  return dot(r.normal, *n) > 0.95f && std::fabs(dot(x - r.position, r.normal)) < 0.05f * r.radius;
}

// Whether a surface blocks the straight way between two points (the cache asks it for records
// flagged near_surface).
class SegmentOcclusion {
 public:
  virtual ~SegmentOcclusion() = default;
  virtual bool blocked(const vec3& a, const vec3& b) const = 0;
  // A distance from x within which no surface lies (0 if unknown), looked for up to up_to.
  virtual float clearance(const vec3& x, float up_to) const { return 0.0f; }
};

// L_c(x) = L_c exp(t), t = (x - x_i).grad L_c / L_c, per channel where it falls (t <= 0): positive,
// and exact for the exponential fall-off that media produce; where it rises, 1 + t + t^2/2 (the same
// to second order, but bounded growth). A channel at 0 extrapolates linearly, clamped at 0.
// Records flagged `constant` return their value unchanged. For multiple scattering and single
// scattering from surfaces the per-record gradient is a heavy-tailed Monte Carlo estimate (near a
// point light the translated-path gradient grows like 1/r^3): the convex exponential turned its
// noise into an upward bias (+4.5 % on the fog scene at 8-pixel radii), linear extrapolation into
// outliers (relMSE 0.16); the value alone, blended within radii independent of the samples, is
// unbiased (measured -0.2 %). These components vary slowly, so little is lost.
vec3 extrapolate(const CacheRecord& r, const vec3& x);

// A spherical-harmonic record's radiance at x toward the direction whose convolved basis is
// `basis` (its first `count` coefficients: basis[k] = HG band weight of k times Y_k(w),
// cache/sh_convolution.h): the coefficients and gradients contracted with it, then extrapolated as
// `extrapolate` does an RGB record; at least 0, never NaN (a truncated series can go negative).
vec3 extrapolate_sh(const CacheRecord& r, const vec3& x, const float* basis, int count);

// The blending weight of a record at distance d: (1 - (d/R)^2)^2, smooth and 0 at R, so a blend of
// records is continuous in space wherever at least one covers.
inline float blend_weight(float d, float radius) {
  float s = 1.0f - (d * d) / (radius * radius);
  return s > 0.0f ? s * s : 0.0f;
}

}  // namespace vrc
