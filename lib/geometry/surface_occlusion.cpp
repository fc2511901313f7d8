#include "geometry/surface_occlusion.h"

#include <embree3/rtcore.h>
#include "geometry/host_ray.h"
#include "scene/device_scene.h"

namespace vrc {

SurfaceOcclusion::SurfaceOcclusion(const DeviceScene& scene) : scene_(scene), eps_(scene.info().ray_epsilon) {}

float SurfaceOcclusion::clearance(const vec3& x, float up_to) const {
  return 0.8f * probe_distance(scene_.embree_surfaces(), x, up_to);
}

bool SurfaceOcclusion::blocked(const vec3& a, const vec3& b) const {
  vec3 d = b - a;
  float len = length(d);
  if (len <= 2.0f * eps_) return false;
  d = d / len;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray;
  ray.org_x = a.x;
  ray.org_y = a.y;
  ray.org_z = a.z;
  ray.dir_x = d.x;
  ray.dir_y = d.y;
  ray.dir_z = d.z;
  ray.tnear = eps_;
  ray.tfar = len - eps_;
  ray.mask = 0xFFFFFFFFu;
  ray.time = 0.0f;
  ray.flags = 0;
  rtcOccluded1(scene_.embree_surfaces(), &context, &ray);
  return ray.tfar < 0.0f;  // Embree marks an occluded ray with tfar = -inf
}

}  // namespace vrc
