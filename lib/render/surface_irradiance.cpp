#include "render/surface_irradiance.h"

#include <tbb/parallel_for.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include "geometry/host_ray.h"
#include "render/scene_kernel.h"
#include "render/world_radius.h"
#include "scene/device_scene.h"
#include "scene/host_medium.h"

namespace vrc {

void surface_irradiance_device(const DeviceScene& scene, const std::vector<CacheQuery>& at, int samples,
                               uint32_t seed, float* value, bool light_volumes) {
  Device& device = scene.device();
  const size_t n = at.size();
  if (n == 0) return;
  std::vector<cl_float4> points(n), normals(n);
  for (size_t i = 0; i < n; ++i) {
    points[i] = {{at[i].position.x, at[i].position.y, at[i].position.z, float(at[i].tri)}};
    normals[i] = {{at[i].direction.x, at[i].direction.y, at[i].direction.z, float(at[i].medium)}};
  }
  Buffer points_buf = Buffer::upload(device, points), normals_buf = Buffer::upload(device, normals);
  Buffer value_buf(device, n * sizeof(cl_float4));
  SceneKernel(scene, "pt.cl", "vrc_surface_irradiance", "", light_volumes)
      .run(SurfaceIrradianceArgs{points_buf.mem(), normals_buf.mem(), cl_int(n), samples, seed, value_buf.mem()}, n);
  std::vector<cl_float4> v(n);
  value_buf.read(device, v.data(), n * sizeof(cl_float4));
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) value[3 * i + c] = v[i].s[c];
}

void surface_radii(const DeviceScene& scene, const std::vector<CacheQuery>& at, float scale, const RadiusLimits& limits,
                   std::vector<float>& radii) {
  radii.resize(at.size());
  tbb::parallel_for(size_t(0), at.size(), [&](size_t k) {
    const CacheQuery& q = at[k];
    const float cap = clamp_radius(std::numeric_limits<float>::infinity(), limits, q.depth) / scale;
    float best = std::min(cap, distance_to_lights(scene, q.position));
    const vrc_triangle& own = scene.triangles[size_t(q.tri)];
    const vec3* dirs = probe_directions();
    for (int j = 0; j < kProbeDirections; ++j) {
      const vec3& d = dirs[j];
      if (dot(d, q.direction) < 0.1f) continue;
      // From the point itself, past the rounding of its own plane.
      float t = best;
      const int hit = scene.closest_hit(q.position, d, leave_tmin(own, d), t, best);
      if (hit < 0) continue;
      const vrc_triangle& tri = scene.triangles[size_t(hit)];
      if (tri.medium >= 0 && std::fabs(dot(triangle_normal(tri), q.direction)) > 0.7f) {
        // A medium boundary parallel to the surface (a layer over it): the medium behind it glows
        // smoothly over its mean free path, so it counts as a source that much farther (fog
        // resting 1 cm above a floor does not make the floor's records 1 cm wide). A boundary
        // across the surface (a fog box standing beside a floor) is where the floor's light
        // changes: it counts as it is.
        const int entered = scene.medium_after(tri, d);
        if (entered >= 0) {
          const HostMedium m(scene, entered);
          // The medium's extinction at its densest (its thinnest mean free path).
          const float sigma = max_component(m.sigma_t()) * m.density_max();
          t += sigma > 0.0f ? 1.0f / sigma : std::numeric_limits<float>::infinity();
        }
      }
      best = std::min(best, t);
    }
    radii[k] = clamp_radius(scale * best, limits, q.depth);
  });
}

}  // namespace vrc
