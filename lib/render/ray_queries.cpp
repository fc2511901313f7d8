#include "render/ray_queries.h"

#include <cstring>
#include "render/scene_kernel.h"

namespace vrc {

DeviceRayBatch::DeviceRayBatch(const DeviceScene& scene, const std::vector<RaySegment>& rays)
    : scene_(scene), count_(rays.size()) {
  // The layout of kernels/trace.cl: origin (w: tmin), direction (w: tmax).
  std::vector<cl_float4> o(rays.size()), d(rays.size());
  for (size_t i = 0; i < rays.size(); ++i) {
    const RaySegment& r = rays[i];
    o[i] = {{r.o[0], r.o[1], r.o[2], r.tmin}};
    d[i] = {{r.d[0], r.d[1], r.d[2], r.tmax}};
  }
  origins_ = Buffer::upload(scene.device(), o);
  dirs_ = Buffer::upload(scene.device(), d);
}

void DeviceRayBatch::trace(const char* kernel, const Buffer& out) const {
  SceneKernel(scene_, "trace.cl", kernel)
      .run(RayTraceArgs{origins_.mem(), dirs_.mem(), cl_int(count_), out.mem()}, count_);
}

std::vector<RayHit> DeviceRayBatch::closest() const {
  std::vector<RayHit> out(count_);
  if (count_ == 0) return out;
  Device& device = scene_.device();
  Buffer hits(device, count_ * sizeof(cl_float4));
  trace("vrc_trace_closest", hits);
  std::vector<cl_float4> h(count_);
  hits.read(device, h.data(), h.size() * sizeof(cl_float4));
  for (size_t i = 0; i < count_; ++i) {
    out[i].t = h[i].s[0];
    out[i].b1 = h[i].s[1];
    out[i].b2 = h[i].s[2];
    std::memcpy(&out[i].tri, &h[i].s[3], sizeof(int));
  }
  return out;
}

std::vector<int> DeviceRayBatch::occluded() const {
  std::vector<int> out(count_);
  if (count_ == 0) return out;
  Device& device = scene_.device();
  Buffer blocked(device, count_ * sizeof(cl_int));
  trace("vrc_trace_occluded", blocked);
  blocked.read(device, out.data(), out.size() * sizeof(cl_int));
  return out;
}

}  // namespace vrc
