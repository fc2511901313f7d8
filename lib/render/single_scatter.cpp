#include "render/single_scatter.h"

#include "api/error.h"
#include "device/device.h"
#include "render/scene_kernel.h"
#include "scene/device_scene.h"

namespace vrc {

void single_scatter_device(const DeviceScene& scene, const InScatterBatch& batch, float* value, float* gradient,
                           float* metric) {
  Device& device = scene.device();
  const size_t n = batch.count;
  if (n == 0) return;
  std::vector<cl_float4> points = to_float4(batch.points, n);
  std::vector<cl_float4> dirs = batch.directions ? to_float4(batch.directions, n) : std::vector<cl_float4>(1);
  if (batch.directions && batch.eye_distances)
    for (size_t i = 0; i < n; ++i) dirs[i].s[3] = batch.eye_distances[i];
  Buffer points_buf = Buffer::upload(device, points), dirs_buf = Buffer::upload(device, dirs);
  Buffer value_buf(device, n * sizeof(cl_float4)), grad_buf(device, 3 * n * sizeof(cl_float4)),
      metric_buf(device, 2 * n * sizeof(cl_float4));
  SceneKernel k(scene, "ss.cl", "vrc_single_scatter");
  const cl_int has_dirs = batch.directions ? 1 : 0, count = cl_int(n), samples = batch.samples;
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
  k.run(n);
  std::vector<cl_float4> v(n), g(3 * n);
  value_buf.read(device, v.data(), n * sizeof(cl_float4));
  grad_buf.read(device, g.data(), 3 * n * sizeof(cl_float4));
  std::vector<cl_float4> m(metric ? 2 * n : 0);
  if (metric) metric_buf.read(device, m.data(), 2 * n * sizeof(cl_float4));
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      value[3 * i + c] = v[i].s[c];
      if (gradient)
        for (int k = 0; k < 3; ++k) gradient[9 * i + 3 * c + k] = g[3 * i + c].s[k];
    }
  if (metric)
    for (size_t i = 0; i < n; ++i)
      for (int k = 0; k < kMetricFloats; ++k) metric[kMetricFloats * i + k] = m[2 * i + k / 4].s[k % 4];
}

void shrink_radii_at_boundaries(const DeviceScene& scene, const InScatterBatch& batch, float* radii, int halvings,
                                uint8_t* near_surface) {
  Device& device = scene.device();
  const size_t n = batch.count;
  if (n == 0) return;
  Buffer points_buf = Buffer::upload(device, to_float4(batch.points, n));
  Buffer radii_buf(device, n * sizeof(float));
  radii_buf.write(device, radii, n * sizeof(float));
  Buffer flags_buf(device, n * sizeof(cl_int));
  SceneKernel k(scene, "ss.cl", "vrc_visibility_radius");
  const cl_int count = cl_int(n), samples = batch.samples, h = halvings;
  const cl_uint seed = batch.seed;
  k.set(sizeof(cl_mem), points_buf.arg());
  k.set(sizeof(cl_mem), radii_buf.arg());
  k.set(sizeof(cl_mem), flags_buf.arg());
  k.set(sizeof(cl_int), &count);
  k.set(sizeof(cl_int), &samples);
  k.set(sizeof(cl_uint), &seed);
  k.set(sizeof(cl_int), &h);
  k.run(n);
  radii_buf.read(device, radii, n * sizeof(float));
  if (near_surface) {
    std::vector<cl_int> flags(n);
    flags_buf.read(device, flags.data(), n * sizeof(cl_int));
    for (size_t i = 0; i < n; ++i) near_surface[i] = flags[i] ? 1 : 0;
  }
}

}  // namespace vrc
