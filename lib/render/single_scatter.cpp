#include "render/single_scatter.h"

#include "core/error.h"
#include "device/device.h"
#include "render/scene_kernel.h"
#include "scene/device_scene.h"

namespace vrc {

void single_scatter_device(const DeviceScene& scene, const InScatterBatch& batch, float* value, float* gradient,
                           float* metric) {
  // Without a metric to return, the kernel skips the Hessians (device/ss_accumulate.h).
  run_inscatter_kernel(scene, "ss.cl", "vrc_single_scatter", batch, value, gradient, metric, {},
                       metric ? "" : "-DVRC_SS_NO_METRIC");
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
  SceneKernel(scene, "ss.cl", "vrc_visibility_radius")
      .run(VisibilityRadiusArgs{points_buf.mem(), radii_buf.mem(), flags_buf.mem(), cl_int(n), batch.samples,
                                batch.seed, halvings},
           n);
  radii_buf.read(device, radii, n * sizeof(float));
  if (near_surface) {
    std::vector<cl_int> flags(n);
    flags_buf.read(device, flags.data(), n * sizeof(cl_int));
    for (size_t i = 0; i < n; ++i) near_surface[i] = flags[i] ? 1 : 0;
  }
}

}  // namespace vrc
