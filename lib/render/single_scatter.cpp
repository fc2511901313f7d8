#include "render/single_scatter.h"

#include "api/error.h"
#include "device/device.h"
#include "scene/device_scene.h"

namespace vrc {

void single_scatter_device(const DeviceScene& scene, const InScatterBatch& batch, float* value, float* gradient,
                           float* metric) {
  Device& device = scene.device();
  const size_t n = batch.count;
  if (n == 0) return;
  std::vector<cl_float4> points(n), dirs(batch.directions ? n : 1);
  for (size_t i = 0; i < n; ++i) {
    points[i] = {{batch.points[3 * i], batch.points[3 * i + 1], batch.points[3 * i + 2], 0.0f}};
    if (batch.directions)
      dirs[i] = {{batch.directions[3 * i], batch.directions[3 * i + 1], batch.directions[3 * i + 2], 0.0f}};
  }
  Buffer info_buf(device, sizeof(vrc_scene_info), CL_MEM_READ_ONLY);
  info_buf.write(device, &scene.info(), sizeof(vrc_scene_info));
  Buffer points_buf = Buffer::upload(device, points), dirs_buf = Buffer::upload(device, dirs);
  Buffer value_buf(device, n * sizeof(cl_float4)), grad_buf(device, 3 * n * sizeof(cl_float4)),
      metric_buf(device, 2 * n * sizeof(cl_float4));

  cl_int err = CL_SUCCESS;
  cl_kernel kernel = clCreateKernel(device.program("ss.cl"), "vrc_single_scatter", &err);
  check_cl(err, "clCreateKernel(vrc_single_scatter)");
  try {
    const cl_int has_dirs = batch.directions ? 1 : 0, count = cl_int(n), samples = batch.samples;
    const cl_uint seed = batch.seed;
    int arg = 0;
    auto set = [&](size_t size, const void* v) {
      check_cl(clSetKernelArg(kernel, arg++, size, v), "clSetKernelArg(vrc_single_scatter)");
    };
    set(sizeof(cl_mem), info_buf.arg());
    set(sizeof(cl_mem), scene.triangles_buf.arg());
    set(sizeof(cl_mem), scene.bvh_buf.arg());
    set(sizeof(cl_mem), scene.materials_buf.arg());
    set(sizeof(cl_mem), scene.media_buf.arg());
    set(sizeof(cl_mem), scene.lights_buf.arg());
    set(sizeof(cl_mem), points_buf.arg());
    set(sizeof(cl_mem), dirs_buf.arg());
    set(sizeof(cl_int), &has_dirs);
    set(sizeof(cl_int), &count);
    set(sizeof(cl_int), &samples);
    set(sizeof(cl_uint), &seed);
    set(sizeof(cl_mem), value_buf.arg());
    set(sizeof(cl_mem), grad_buf.arg());
    set(sizeof(cl_mem), metric_buf.arg());
    size_t global = n;
    check_cl(clEnqueueNDRangeKernel(device.queue(), kernel, 1, nullptr, &global, nullptr, 0, nullptr, nullptr),
             "clEnqueueNDRangeKernel(vrc_single_scatter)");
    check_cl(clFinish(device.queue()), "clFinish(vrc_single_scatter)");
  } catch (...) {
    clReleaseKernel(kernel);
    throw;
  }
  clReleaseKernel(kernel);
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

}  // namespace vrc
