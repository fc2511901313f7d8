// SegmentOcclusion over a committed scene's surfaces (medium boundaries do not block), with Embree.
#pragma once
#include "cache/record.h"

namespace vrc {

class DeviceScene;

class SurfaceOcclusion : public SegmentOcclusion {
 public:
  explicit SurfaceOcclusion(const DeviceScene& scene);
  bool blocked(const vec3& a, const vec3& b) const override;

 private:
  const DeviceScene& scene_;
  float eps_;
};

}  // namespace vrc
