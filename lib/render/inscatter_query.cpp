#include "render/inscatter_query.h"

#include <algorithm>
#include <vector>
#include "device/device.h"
#include "device/kernel.h"
#include "render/kernel_args.h"
#include "render/components.h"
#include "scene/device_scene.h"
#include "vrc.h"

namespace vrc {
namespace {

// Every requested component (render/components.h) with its own seed, in the registry's order; `run`
// gets each one's batch.
template <class Run>
void for_each_component(const InScatterBatch& batch, unsigned components_mask, Run&& run) {
  bool first = true;
  for (const Component& c : components()) {
    if (!(components_mask & c.bit)) continue;
    InScatterBatch b = batch;
    b.seed = batch.seed ^ c.query_stream;
    run(c, b, first);
    first = false;
  }
}

// A kernel of inscatter_io.cl run over `n` items with its typed arguments (blocking).
template <class KernelArgs>
void run_io(Device& device, const char* name, const KernelArgs& args, size_t n) {
  Kernel kernel(device, "inscatter_io.cl", name);
  run_kernel(kernel, args, n);
}

}  // namespace

void query_in_scattering(const DeviceScene& scene, const InScatterBatch& batch, unsigned components, float* radiance,
                         float* gradient) {
  const size_t n = batch.count;
  // Into temporaries first: a failed query leaves the caller's arrays untouched.
  std::vector<float> value(3 * n, 0.0f), grad(9 * n, 0.0f), v(3 * n), g(9 * n);
  for_each_component(batch, components, [&](const Component& c, const InScatterBatch& b, bool) {
    c.launch(scene, b, v.data(), g.data(), nullptr);
    for (size_t i = 0; i < value.size(); ++i) value[i] += v[i];
    for (size_t i = 0; i < grad.size(); ++i) grad[i] += g[i];
  });
  std::copy(value.begin(), value.end(), radiance);
  if (gradient) std::copy(grad.begin(), grad.end(), gradient);
}

void query_in_scattering_cl(const DeviceScene& scene, const InScatterBatch& batch, unsigned components,
                            cl_mem points, cl_mem directions, cl_mem radiance, cl_mem gradient) {
  Device& device = scene.device();
  const size_t n = batch.count;
  if (n == 0) return;
  const cl_int count = cl_int(n), has_dirs = directions ? 1 : 0, has_grad = gradient ? 1 : 0;
  // A buffer argument a kernel does not read still has to be a valid one.
  Buffer placeholder(device, sizeof(cl_float4));
  const cl_mem dirs_in = directions ? directions : placeholder.mem();
  Buffer points4(device, n * sizeof(cl_float4)), dirs4(device, (directions ? n : 1) * sizeof(cl_float4));
  Buffer value4(device, n * sizeof(cl_float4)), grad4(device, 3 * n * sizeof(cl_float4));
  run_io(device, "vrc_io_pack", IoPackArgs{points, dirs_in, has_dirs, count, points4.mem(), dirs4.mem()}, n);

  InScatterDeviceIO io;
  io.points = points4.mem();
  io.directions = directions ? dirs4.mem() : nullptr;
  io.value = value4.mem();
  io.gradient = grad4.mem();
  InScatterBatch on_device = batch;
  on_device.points = on_device.directions = on_device.eye_distances = nullptr;
  on_device.device = &io;
  // Summed in buffers of vrc's, copied into the caller's at the end: a failure anywhere leaves them as they were.
  Buffer radiance_sum(device, 3 * n * sizeof(float)), gradient_sum(device, (gradient ? 9 * n : 1) * sizeof(float));
  for_each_component(on_device, components, [&](const Component& c, const InScatterBatch& b, bool first) {
    c.launch(scene, b, nullptr, nullptr, nullptr);
    run_io(device, "vrc_io_unpack",
           IoUnpackArgs{value4.mem(), grad4.mem(), points, dirs_in, has_dirs, count, first ? 0 : 1, has_grad,
                        radiance_sum.mem(), gradient_sum.mem()},
           n);
  });
  copy_buffer(device, radiance_sum.mem(), radiance, 3 * n * sizeof(float));
  if (gradient) copy_buffer(device, gradient_sum.mem(), gradient, 9 * n * sizeof(float));
}

}  // namespace vrc
