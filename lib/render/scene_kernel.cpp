#include "render/scene_kernel.h"

namespace vrc {

void run_inscatter_kernel(const DeviceScene& scene, const char* file, const char* kernel, const InScatterBatch& batch,
                          float* value, float* gradient, float* metric, std::initializer_list<cl_int> extra,
                          const std::string& options) {
  Device& device = scene.device();
  const size_t n = batch.count;
  if (n == 0) return;
  // Values per point: 1, or the spherical-harmonic coefficients (InScatterBatch::sh_order); the
  // caller's device buffers (batch.device) are sized for them.
  const size_t K = size_t(batch.sh_order + 1) * size_t(batch.sh_order + 1), nk = n * K;
  const InScatterDeviceIO* io = batch.device;
  const bool has_dirs = io ? io->directions != nullptr : batch.directions != nullptr;
  Buffer points_buf, dirs_buf, value_buf, grad_buf;
  if (!io) {
    std::vector<cl_float4> points = to_float4(batch.points, n);
    std::vector<cl_float4> dirs = batch.directions ? to_float4(batch.directions, n) : std::vector<cl_float4>(1);
    if (batch.directions && batch.eye_distances)
      for (size_t i = 0; i < n; ++i) dirs[i].s[3] = batch.eye_distances[i];
    points_buf = Buffer::upload(device, points);
    dirs_buf = Buffer::upload(device, dirs);
    value_buf = Buffer(device, nk * sizeof(cl_float4));
    grad_buf = Buffer(device, 3 * nk * sizeof(cl_float4));
  } else if (!has_dirs) {
    dirs_buf = Buffer(device, sizeof(cl_float4));  // never read: has_directions is 0
  }
  const cl_mem points_mem = io ? io->points : points_buf.mem();
  const cl_mem dirs_mem = io && has_dirs ? io->directions : dirs_buf.mem();
  const cl_mem value_mem = io ? io->value : value_buf.mem();
  const cl_mem grad_mem = io ? io->gradient : grad_buf.mem();
  Buffer metric_buf(device, 2 * n * sizeof(cl_float4));
  SceneKernel k(scene, file, kernel, options, batch.light_volumes);
  k.run(InScatterArgs{points_mem, dirs_mem, has_dirs ? 1 : 0, cl_int(n), batch.samples, batch.seed, value_mem,
                      grad_mem, metric_buf.mem(), extra},
        n);
  if (io) return;  // the results stay on the device
  std::vector<cl_float4> v(nk), g(gradient ? 3 * nk : 0), m(metric ? 2 * n : 0);
  value_buf.read(device, v.data(), nk * sizeof(cl_float4));
  if (gradient) grad_buf.read(device, g.data(), 3 * nk * sizeof(cl_float4));
  if (metric) metric_buf.read(device, m.data(), 2 * n * sizeof(cl_float4));
  for (size_t i = 0; i < nk; ++i)
    for (int c = 0; c < 3; ++c) {
      value[3 * i + c] = v[i].s[c];
      if (gradient)
        for (int a = 0; a < 3; ++a) gradient[9 * i + 3 * c + a] = g[3 * i + c].s[a];
    }
  if (metric)
    for (size_t i = 0; i < n; ++i)
      for (int j = 0; j < kMetricFloats; ++j) metric[kMetricFloats * i + j] = m[2 * i + j / 4].s[j % 4];
}

}  // namespace vrc
