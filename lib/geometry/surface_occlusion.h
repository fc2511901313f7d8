// SegmentOcclusion over a committed scene's surfaces (medium boundaries do not block), with Embree.
#pragma once
#include "cache/record.h"

namespace vrc {

class DeviceScene;

class SurfaceOcclusion : public SegmentOcclusion {
 public:
  explicit SurfaceOcclusion(const DeviceScene& scene);
  bool blocked(const vec3& a, const vec3& b) const override;
  // 0.8 x the 26-direction probe distance (host_ray.h): a margin for the probe's overestimate of a
  // plane's distance.
  float clearance(const vec3& x, float up_to) const override;

 private:
  const DeviceScene& scene_;
  float eps_;
};

}  // namespace vrc
