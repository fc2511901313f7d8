#include "render/inscatter_query.h"

#include <algorithm>
#include <vector>
#include "device/device.h"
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

// A kernel of inscatter_io.cl, its arguments set in order, run over `n` items (blocking).
class IoKernel {
 public:
  IoKernel(Device& device, const char* name) : device_(device) {
    cl_int err = CL_SUCCESS;
    kernel_ = clCreateKernel(device.program("inscatter_io.cl"), name, &err);
    check_cl(err, name);
  }
  ~IoKernel() { clReleaseKernel(kernel_); }
  IoKernel(const IoKernel&) = delete;
  IoKernel& operator=(const IoKernel&) = delete;
  IoKernel& mem(cl_mem m) {
    ++buffers_;
    return arg(sizeof(cl_mem), &m);
  }
  IoKernel& integer(cl_int v) { return arg(sizeof(cl_int), &v); }
  void run(size_t n) {
    const size_t local = device_.local_size(kernel_), global = Device::global_size(n, local);
    cl_event done = nullptr;
    check_cl(clEnqueueNDRangeKernel(device_.queue(), kernel_, 1, nullptr, &global, &local, 0, nullptr, &done),
             "clEnqueueNDRangeKernel(inscatter_io)");
    device_.wait(done, "clEnqueueNDRangeKernel(inscatter_io)", 1 + buffers_);
  }

 private:
  IoKernel& arg(size_t size, const void* value) {
    check_cl(clSetKernelArg(kernel_, index_++, size, value), "clSetKernelArg(inscatter_io)");
    return *this;
  }
  Device& device_;
  cl_kernel kernel_ = nullptr;
  cl_uint index_ = 0, buffers_ = 0;
};

void copy_buffer(Device& device, cl_mem from, cl_mem to, size_t bytes) {
  cl_event done = nullptr;
  check_cl(clEnqueueCopyBuffer(device.queue(), from, to, 0, 0, bytes, 0, nullptr, &done), "clEnqueueCopyBuffer");
  device.wait(done, "clEnqueueCopyBuffer", 3);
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
  IoKernel(device, "vrc_io_pack").mem(points).mem(dirs_in).integer(has_dirs).integer(count).mem(points4.mem())
      .mem(dirs4.mem()).run(n);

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
    IoKernel(device, "vrc_io_unpack").mem(value4.mem()).mem(grad4.mem()).mem(points).mem(dirs_in).integer(has_dirs)
        .integer(count).integer(first ? 0 : 1).integer(has_grad).mem(radiance_sum.mem()).mem(gradient_sum.mem())
        .run(n);
  });
  copy_buffer(device, radiance_sum.mem(), radiance, 3 * n * sizeof(float));
  if (gradient) copy_buffer(device, gradient_sum.mem(), gradient, 9 * n * sizeof(float));
}

}  // namespace vrc
