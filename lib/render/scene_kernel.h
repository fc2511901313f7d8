// Launch helper shared by the point-batch kernels (ss.cl, ss_surfaces.cl, ms.cl, ...).
#pragma once
#include <initializer_list>
#include <string>
#include <vector>
#include "core/error.h"
#include "device/device.h"
#include "device/kernel.h"
#include "render/kernel_args.h"
#include "render/single_scatter.h"
#include "scene/device_scene.h"

namespace vrc {

// A kernel whose first arguments are the scene (info and buffers, in the order of every vrc kernel:
// info, triangles, BVH nodes, materials, media, lights, grids, light hierarchy: VRC_SCENE_PARAMS),
// then its own, given as its typed argument struct (render/kernel_args.h).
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
      : info_(scene.device(), sizeof(vrc_scene_info), CL_MEM_READ_ONLY), kernel_(scene.device(), file, name, options) {
    vrc_scene_info launch = info;
    launch.light_sampler = scene.light_sampler();  // the renderer's light_sampler, set per render
    info_.write(scene.device(), &launch, sizeof(vrc_scene_info));
    Kernel::Args a = kernel_.args();
    a.buffer(info_);
    for (const Buffer* b : {&scene.triangles_buf, &scene.bvh_buf, &scene.materials_buf, &scene.media_buf,
                            &scene.lights_buf, &scene.grids_buf, &scene.light_nodes_buf})
      a.buffer(*b);
    own_first_ = a.next();
  }
  // Sets the kernel's own arguments from `args` (a struct of render/kernel_args.h; set again for
  // every launch, so a field may change between them) and runs one work item per point, blocking.
  template <class KernelArgs>
  void run(const KernelArgs& args, size_t n) {
    Kernel::Args a = kernel_.args(own_first_);
    args.set(a);
    kernel_.run(n);
  }

 private:
  static vrc_scene_info with_light_volumes(vrc_scene_info info, bool light_volumes) {
    info.use_light_volumes = light_volumes ? 1 : 0;
    return info;
  }

  Buffer info_;
  Kernel kernel_;
  cl_uint own_first_ = 0;  // the kernel's own arguments follow the scene's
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
