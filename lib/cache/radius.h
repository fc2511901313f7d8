// Valid radius of a cache record from an error tolerance eps (ARCHITECTURE.md section 2).
//
// Error model: along a line through the record, exponential extrapolation leaves the residual
// (1/2) h s^2 with h = L'' - L'^2 / L (the curvature the exponential does not capture). Its relative
// L2 error over [-R, R] is |h| R^2 / (sqrt(20) L), so the largest admissible radius is
//   R = sqrt(sqrt(20) eps L / |h|).
// "second": h from the Hessian the kernel returns, |h| = spectral norm of H - g g^T / L.
// "first":  the seed's first-order idea, made bounded: the curvature implied by the per-sample
//           gradient magnitudes G = sum_k |grad f_k| / pdf_k of a point light, h = G^2 / (2 L) (exact
//           for L ~ 1/r^2), so R = sqrt(2 sqrt(20) eps) L / G. G stays large where the gradients of
//           several lights cancel (a saddle between two lights), where |grad L| alone would vanish.
#pragma once
#include <string>
#include "math/vec3.h"

namespace vrc {

// Fixed: no metric, the radius is the largest the limits allow. For noisy components (multiple
// scattering, single scattering from surfaces) a radius computed from the record's own samples is
// correlated with their noise — a sample that overestimates L has a steeper gradient still, so
// overestimates get smaller radii and the cache is biased low (measured: -7 % on the fog scene);
// a radius independent of the samples keeps the blend unbiased.
enum class RadiusMetric { First, Second, Fixed };

RadiusMetric parse_radius_metric(const std::string& name);  // "first" | "second" | "fixed"; throws otherwise

struct RadiusInput {
  float L = 0;              // luminance of the record's value
  vec3 gradient;            // luminance gradient
  float gradient_abs = 0;   // sum over samples of |luminance gradient of sample k| / pdf_k / n
  float hessian[6] = {0};   // luminance Hessian xx yy zz xy xz yz
};

struct RadiusLimits {
  float min_world = 0, max_world = 1e30f;
  // Screen space: R is clamped to [min_px, max_px] pixels at distance `depth` from the camera, where
  // one pixel spans pixel_angle radians.
  float min_px = 0, max_px = 1e30f;
  float pixel_angle = 0;  // 0: no screen-space limits
};

// The metric's radius (unclamped, may be +inf where the model sees no variation).
float metric_radius(RadiusMetric metric, const RadiusInput& in, float eps);
// The radius clamped to the world and screen-space limits for a record at camera distance depth.
float clamp_radius(float radius, const RadiusLimits& limits, float depth);
// Largest |eigenvalue| of a symmetric 3x3 matrix given as xx yy zz xy xz yz.
double spectral_norm_sym3(const double m[6]);

}  // namespace vrc
