#include "render/multiple_scatter.h"

#include "api/error.h"
#include "device/device.h"
#include "render/scene_kernel.h"
#include "scene/device_scene.h"

namespace vrc {

void multiple_scatter_device(const DeviceScene& scene, const InScatterBatch& batch, float* value, float* gradient,
                             float* metric, int max_depth, bool equiangular) {
  Device& device = scene.device();
  const size_t n = batch.count;
  if (n == 0) return;
  require(batch.samples >= 1, "multiple_scatter_device: samples must be >= 1");
  require(max_depth >= 0, "multiple_scatter_device: max_depth must be >= 0");
  Buffer points_buf = Buffer::upload(device, to_float4(batch.points, n));
  // Eye distances (w) are not used by ms.cl: the direction is held fixed.
  Buffer dirs_buf = Buffer::upload(device, batch.directions ? to_float4(batch.directions, n) : std::vector<cl_float4>(1));
  Buffer value_buf(device, n * sizeof(cl_float4)), grad_buf(device, 3 * n * sizeof(cl_float4)),
      metric_buf(device, 2 * n * sizeof(cl_float4));
  SceneKernel k(scene, "ms.cl", "vrc_multiple_scatter");
  const cl_int has_dirs = batch.directions ? 1 : 0, count = cl_int(n), samples = batch.samples, depth = max_depth,
               eq = equiangular ? 1 : 0;
  const cl_uint seed = batch.seed;
  k.set(sizeof(cl_mem), points_buf.arg());
  k.set(sizeof(cl_mem), dirs_buf.arg());
  k.set(sizeof(cl_int), &has_dirs);
  k.set(sizeof(cl_int), &count);
  k.set(sizeof(cl_int), &samples);
  k.set(sizeof(cl_uint), &seed);
  k.set(sizeof(cl_mem), value_buf.arg());
  k.set(sizeof(cl_mem), grad_buf.arg());
  k.set(sizeof(cl_mem), metric_buf.arg());
  k.set(sizeof(cl_int), &depth);
  k.set(sizeof(cl_int), &eq);
  k.run(n);
  std::vector<cl_float4> v(n);
  value_buf.read(device, v.data(), n * sizeof(cl_float4));
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) value[3 * i + c] = v[i].s[c];
  if (gradient) {
    std::vector<cl_float4> g(3 * n);
    grad_buf.read(device, g.data(), 3 * n * sizeof(cl_float4));
    for (size_t i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c)
        for (int a = 0; a < 3; ++a) gradient[9 * i + 3 * c + a] = g[3 * i + c].s[a];
  }
  if (metric) {
    std::vector<cl_float4> m(2 * n);
    metric_buf.read(device, m.data(), 2 * n * sizeof(cl_float4));
    for (size_t i = 0; i < n; ++i)
      for (int a = 0; a < kMetricFloats; ++a) metric[kMetricFloats * i + a] = m[2 * i + a / 4].s[a % 4];
  }
}

}  // namespace vrc
