// Batches of rays traced on the device through the kernels' own BVH traversal (kernels/trace.cl):
// what tests compare with Embree and the traversal benchmark times.
#pragma once
#include <vector>
#include "device/device.h"
#include "scene/device_scene.h"

namespace vrc {

// A segment o + t d, t in (tmin, tmax), d unit.
struct RaySegment {
  float o[3];
  float tmin;
  float d[3];
  float tmax;
};

struct RayHit {
  float t;  // tmax when nothing is hit
  float b1, b2;
  int tri;  // index into DeviceScene::triangles, -1: none
};

// The segments uploaded once, traced as often as asked (the benchmark times repeats).
class DeviceRayBatch {
 public:
  DeviceRayBatch(const DeviceScene& scene, const std::vector<RaySegment>& rays);
  // Closest triangle on each segment (boundaries and surfaces, the path tracer's tie-break).
  std::vector<RayHit> closest() const;
  // 1 where a surface (not a medium boundary) lies on the segment.
  std::vector<int> occluded() const;

 private:
  void trace(const char* kernel, const Buffer& out) const;  // one launch of a kernels/trace.cl query
  const DeviceScene& scene_;
  size_t count_;
  Buffer origins_, dirs_;
};

}  // namespace vrc
