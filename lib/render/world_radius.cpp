#include "render/world_radius.h"

#include <tbb/parallel_for.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include "geometry/host_ray.h"
#include "scene/device_scene.h"
#include "scene/host_medium.h"

namespace vrc {
namespace {

vec3 v3(const cl_float4& v) { return vec3(v.s[0], v.s[1], v.s[2]); }

// Closest point of triangle (a, b, c) to p (Ericson, Real-Time Collision Detection, 5.1.5).
vec3 closest_on_triangle(const vec3& p, const vec3& a, const vec3& b, const vec3& c) {
  const vec3 ab = b - a, ac = c - a, ap = p - a;
  const float d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const vec3 bp = p - b;
  const float d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const vec3 cp = p - c;
  const float d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const float denom = 1.0f / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

}  // namespace

float diffusion_length(const vrc_medium& m) {
  // Per channel 1 / sqrt(3 sigma_a sigma_t (1 - g)); the shortest channel sets the scale.
  float best = std::numeric_limits<float>::infinity();
  for (int c = 0; c < 3; ++c) {
    const float st = m.sigma_t.s[c], sa = std::max(st - m.sigma_s.s[c], 0.0f);
    const float k = 3.0f * sa * st * std::max(1.0f - m.g, 1e-3f);
    if (k > 0.0f) best = std::min(best, 1.0f / std::sqrt(k));
  }
  return best;
}

float distance_to_geometry(const DeviceScene& scene, const vec3& x, float up_to, bool surfaces_only) {
  return probe_distance(surfaces_only ? scene.embree_surfaces() : scene.embree_scene(), x, up_to);
}

float distance_to_lights(const DeviceScene& scene, const vec3& x) {
  float best = std::numeric_limits<float>::infinity();
  for (const vrc_light& l : scene.lights) {
    if (l.type == VRC_LIGHT_DIRECTIONAL || l.type == VRC_LIGHT_CONSTANT) continue;
    if (l.type == VRC_LIGHT_AREA) {
      const vrc_triangle& t = scene.triangles[size_t(l.triangle)];
      const vec3 a = v3(t.v0);
      best = std::min(best, length(x - closest_on_triangle(x, a, a + v3(t.e1), a + v3(t.e2))));
    } else {
      best = std::min(best, length(x - v3(l.position)));
    }
  }
  return best;
}

void world_radii(const DeviceScene& scene, const std::vector<CacheQuery>& at, float scale, bool diffuse,
                 const RadiusLimits& limits, std::vector<float>& radii, std::vector<uint8_t>& near_surface) {
  radii.resize(at.size());
  near_surface.assign(at.size(), 0);
  tbb::parallel_for(size_t(0), at.size(), [&](size_t k) {
    const CacheQuery& q = at[k];
    const float sigma = q.medium >= 0 ? local_sigma_t(scene, q.medium, q.position) : 0.0f;
    float mfp = sigma > 0.0f ? 1.0f / sigma : std::numeric_limits<float>::infinity();
    if (diffuse && q.medium >= 0) mfp = std::max(mfp, diffusion_length(scene.media[size_t(q.medium)]));
    const float d_light = distance_to_lights(scene, q.position);
    // Probing farther than the other terms allow changes nothing.
    const float cap = std::min(d_light, clamp_radius(std::numeric_limits<float>::infinity(), limits, q.depth) / scale);
    const float d_surface = distance_to_geometry(scene, q.position, cap, true);
    const float r = clamp_radius(scale * std::min(std::max(d_surface, mfp), d_light), limits, q.depth);
    radii[k] = r;
    near_surface[k] = d_surface < r ? 1 : 0;
  });
  cap_radii_in_grids(scene, at, limits, radii);
}

float local_sigma_t(const DeviceScene& scene, int medium, const vec3& x) {
  const HostMedium m(scene, medium);
  return max_component(m.sigma_t()) * m.density(x);
}

float density_ball_radius(const DensityGrid& g, const vec3& x, float radius, float sigma_scale) {
  // Shells at R/8, R/4, R/2 and R, each sampled along the 6 axes and the 8 diagonals, innermost
  // first: the ball ends inside the first shell where the extinction differs from the centre's by
  // more than kBallOpticalDifference per radius and the density by more than kDensityRelativeChange
  // of its level. The centre's gradient alone (the first rule)
  // missed a dense core next to a flat thin fringe: the fringe's records got radii of a tenth of
  // the scene, reached into the cloud and read its light low (a cloud of albedo 0.99 at 0.964 of
  // pt). A rule relative to the density instead of optical shrank the records of thin wispy smoke
  // that its light does not see (smoke_point at 128^2: 3985 records, 12.6 s; in optical units 1226,
  // 9.4 s, the same error). A bound of 1 instead of 1/4 (276 records) read a thin 256^3 smoke at
  // 0.89 of pt (tests/hard/test_grid_extremes.cpp; 0.98 at 1/4). A point also passes within half
  // the centre's density level (plus a tenth of the grid's maximum): deep in a dense cloud the
  // optical bound alone pinned the records to a few mean free paths (bench/scenes/cloud.json at
  // 128^2: 5,936 records, 21.6 s; with it 3,356, 8.1 s, the same error and mean).
  static const float kDiag = 0.57735027f;
  static const vec3 kDirections[14] = {
      {1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1},
      {kDiag, kDiag, kDiag}, {kDiag, kDiag, -kDiag}, {kDiag, -kDiag, kDiag}, {kDiag, -kDiag, -kDiag},
      {-kDiag, kDiag, kDiag}, {-kDiag, kDiag, -kDiag}, {-kDiag, -kDiag, kDiag}, {-kDiag, -kDiag, -kDiag}};
  const float rho = sample_density(g, x), relative = kDensityRelativeChange * (rho + kDensityFloor * g.max_value);
  // Four rounds: a ball that failed its innermost shell is tested again at a sixteenth of its size.
  for (int round = 0; round < 4; ++round) {
    float passed = 0.0f;
    for (int shell = 3; shell >= 0; --shell) {
      const float s = radius / float(1 << shell);
      bool ok = true;
      for (const vec3& d : kDirections) {
        const float change = std::fabs(sample_density(g, x + d * s) - rho);
        ok = change * sigma_scale * s <= kBallOpticalDifference || change <= relative;
        if (!ok) break;  // no further samples of a failed shell
      }
      if (!ok) break;
      passed = s;
    }
    if (passed > 0.0f) return passed;
    radius /= 16.0f;
  }
  return radius;
}

void cap_radii_in_grids(const DeviceScene& scene, const std::vector<CacheQuery>& at, const RadiusLimits& limits,
                        std::vector<float>& radii) {
  tbb::parallel_for(size_t(0), at.size(), [&](size_t k) {
    const CacheQuery& q = at[k];
    if (q.medium < 0) return;
    const HostMedium m(scene, q.medium);
    if (m.homogeneous()) return;  // nothing varies within the radius
    radii[k] = clamp_radius(density_ball_radius(*m.grid(), q.position, radii[k], max_component(m.sigma_t())), limits,
                            q.depth);
  });
}

}  // namespace vrc
