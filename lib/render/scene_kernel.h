// Launch helper shared by the point-batch kernels (ss.cl, ss_surfaces.cl, ms.cl, ...).
#pragma once
#include <initializer_list>
#include <string>
#include <vector>
#include "core/error.h"
#include "device/device.h"
#include "render/single_scatter.h"
#include "scene/device_scene.h"

namespace vrc {

// A kernel whose first arguments are the scene (info and buffers, in the order of every vrc kernel:
// info, triangles, BVH nodes, materials, media, lights, grids, light hierarchy: VRC_SCENE_PARAMS), then its own, set in order with set().
class SceneKernel {
 public:
  // `options`: build options of the program (defines), "" for the plain build. light_volumes: the
  // kernel's light connections read the scene's light transmittance volumes (scene/light_volumes.h).
  SceneKernel(const DeviceScene& scene, const char* file, const char* name, const std::string& options = "",
              bool light_volumes = false)
      : SceneKernel(scene, file, name, with_light_volumes(scene.info(), light_volumes), options) {}
  // The same with the scene info the kernel reads given (the path tracer's: the pilot's smaller image).
  SceneKernel(const DeviceScene& scene, const char* file, const char* name, const vrc_scene_info& info,
              const std::string& options)
      : device_(scene.device()) {
    vrc_scene_info launch = info;
    launch.light_sampler = scene.light_sampler();  // the renderer's light_sampler, set per render
    info_ = Buffer(device_, sizeof(vrc_scene_info), CL_MEM_READ_ONLY);
    info_.write(device_, &launch, sizeof(vrc_scene_info));
    cl_int err = CL_SUCCESS;
    kernel_ = clCreateKernel(device_.program(file, options), name, &err);
    check_cl(err, name);
    for (const Buffer* b : {static_cast<const Buffer*>(&info_), &scene.triangles_buf, &scene.bvh_buf,
                            &scene.materials_buf, &scene.media_buf, &scene.lights_buf, &scene.grids_buf,
                            &scene.light_nodes_buf})
      set(sizeof(cl_mem), b->arg());
  }
  ~SceneKernel() { clReleaseKernel(kernel_); }
  SceneKernel(const SceneKernel&) = delete;
  SceneKernel& operator=(const SceneKernel&) = delete;
  void set(size_t size, const void* value) {
    check_cl(clSetKernelArg(kernel_, arg_++, size, value), "clSetKernelArg");
    if (size == sizeof(cl_mem)) ++buffers_;  // at most the buffers (Device::wait's settled count)
  }
  // The index the next set() gives its argument, and a scalar argument set again between runs.
  cl_uint next_argument() const { return arg_; }
  void reset(cl_uint index, size_t size, const void* value) {
    check_cl(clSetKernelArg(kernel_, index, size, value), "clSetKernelArg");
  }
  // One work item per point, in groups of Device::local_size (see choose_work_group_size), blocking.
  // The settled count is the buffers set() counted: a count typed by hand went stale when the
  // grids joined the scene's buffers (vrc_pt waited for 1 + 9 of its 10, spun out Device::wait's
  // second and stopped waiting for the whole process).
  void run(size_t n) {
    size_t local = device_.local_size(kernel_), global = Device::global_size(n, local);
    cl_event done = nullptr;
    check_cl(clEnqueueNDRangeKernel(device_.queue(), kernel_, 1, nullptr, &global, &local, 0, nullptr, &done),
             "clEnqueueNDRangeKernel");
    device_.wait(done, "clEnqueueNDRangeKernel", 1 + buffers_);
  }

 private:
  static vrc_scene_info with_light_volumes(vrc_scene_info info, bool light_volumes) {
    info.use_light_volumes = light_volumes ? 1 : 0;
    return info;
  }

  Device& device_;
  cl_kernel kernel_ = nullptr;
  Buffer info_;
  cl_uint arg_ = 0, buffers_ = 0;
};

// The build options of a spherical-harmonic projection (batch.sh_order > 0) whose caller reads no
// gradient: the kernel then forms none (device/sh_accumulate.h).
inline std::string sh_build_options(const InScatterBatch& batch, const float* gradient) {
  return batch.sh_order > 0 && !gradient ? "-DVRC_SH_NO_GRADIENT" : "";
}

// 3 floats per element to float4 (w = 0), the layout of the kernels' point and direction buffers.
inline std::vector<cl_float4> to_float4(const float* xyz, size_t n) {
  std::vector<cl_float4> out(n);
  for (size_t i = 0; i < n; ++i) out[i] = {{xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2], 0.0f}};
  return out;
}

// Runs a point-batch kernel of the common signature — scene arguments, points, directions (w: eye
// distance), has_directions, count, samples, seed, value, gradient, metric, then `extra` ints — and
// reads its outputs back in the layouts of single_scatter_device (gradient and metric may be null),
// with batch.sh_order > 0 for every spherical-harmonic coefficient of every point.
// `options`: the program's build options (kernels that skip work nobody reads when told so by a define).
void run_inscatter_kernel(const DeviceScene& scene, const char* file, const char* kernel, const InScatterBatch& batch,
                          float* value, float* gradient, float* metric, std::initializer_list<cl_int> extra = {},
                          const std::string& options = "");

}  // namespace vrc
