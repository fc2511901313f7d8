#include "cache/radius.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include "core/error.h"

namespace vrc {

namespace {
const double kSqrt20 = std::sqrt(20.0);
constexpr float kInf = std::numeric_limits<float>::infinity();
}  // namespace

RadiusMetric parse_radius_metric(const std::string& name) {
  if (name == "first") return RadiusMetric::First;
  if (name == "second") return RadiusMetric::Second;
  if (name == "fixed") return RadiusMetric::Fixed;
  fail(VRC_ERROR_INVALID_ARGUMENT, "unknown radius metric '" + name + "' (available: first, second, fixed)");
}

double spectral_norm_sym3(const double m[6]) {
  // Eigenvalues of a symmetric 3x3 matrix in closed form (trigonometric solution of the cubic).
  const double a = m[0], b = m[1], c = m[2], d = m[3], e = m[4], f = m[5];
  const double p1 = d * d + e * e + f * f;
  const double q = (a + b + c) / 3.0;
  if (p1 <= 1e-30 * (a * a + b * b + c * c)) return std::max({std::fabs(a), std::fabs(b), std::fabs(c)});
  const double p2 = (a - q) * (a - q) + (b - q) * (b - q) + (c - q) * (c - q) + 2.0 * p1;
  const double p = std::sqrt(p2 / 6.0);
  // B = (A - q I) / p; r = det(B) / 2
  const double ba = (a - q) / p, bb = (b - q) / p, bc = (c - q) / p, bd = d / p, be = e / p, bf = f / p;
  const double det = ba * (bb * bc - bf * bf) - bd * (bd * bc - bf * be) + be * (bd * bf - bb * be);
  const double r = std::clamp(det / 2.0, -1.0, 1.0);
  const double phi = std::acos(r) / 3.0;
  const double l1 = q + 2.0 * p * std::cos(phi);
  const double l3 = q + 2.0 * p * std::cos(phi + 2.0 * M_PI / 3.0);
  return std::max(std::fabs(l1), std::fabs(l3));
}

float metric_radius(RadiusMetric metric, const RadiusInput& in, float eps) {
  if (metric == RadiusMetric::Fixed || !(in.L > 0.0f)) return kInf;  // nothing to extrapolate but zeros
  const double L = in.L;
  if (metric == RadiusMetric::First) {
    if (!(in.gradient_abs > 0.0f)) return kInf;
    return float(std::sqrt(2.0 * kSqrt20 * eps) * L / in.gradient_abs);
  }
  const vec3& g = in.gradient;
  double h[6] = {in.hessian[0] - g.x * g.x / L, in.hessian[1] - g.y * g.y / L, in.hessian[2] - g.z * g.z / L,
                 in.hessian[3] - g.x * g.y / L, in.hessian[4] - g.x * g.z / L, in.hessian[5] - g.y * g.z / L};
  double curvature = spectral_norm_sym3(h);
  if (!(curvature > 0.0)) return kInf;
  return float(std::sqrt(kSqrt20 * eps * L / curvature));
}

float clamp_radius(float radius, const RadiusLimits& limits, float depth) {
  float r = std::isfinite(radius) ? radius : limits.max_world;
  if (limits.pixel_angle > 0.0f && depth > 0.0f) {
    float px = depth * limits.pixel_angle;
    r = std::clamp(r, limits.min_px * px, std::max(limits.min_px * px, limits.max_px * px));
  }
  return std::clamp(r, limits.min_world, std::max(limits.min_world, limits.max_world));
}

}  // namespace vrc
