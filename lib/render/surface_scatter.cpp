#include "render/surface_scatter.h"

#include <vector>
#include "core/error.h"
#include "device/device.h"
#include "render/scene_kernel.h"
#include "scene/device_scene.h"

namespace vrc {

void surface_scatter_device(const DeviceScene& scene, const InScatterBatch& batch, float* value, float* gradient,
                            float* metric) {
  require(batch.count == 0 || batch.points || batch.device, "surface_scatter_device: points must not be null");
  require(batch.samples > 0, "surface_scatter_device: samples must be > 0");
  // Without a metric to return, the kernel skips the Hessians (device/ss_accumulate.h).
  require(batch.sh_order >= 0 && batch.sh_order <= 8, "surface_scatter_device: sh_order must be in [0, 8]");
  run_inscatter_kernel(scene, "ss_surfaces.cl", "vrc_surface_scatter", batch, value, gradient, metric,
                       {cl_int(batch.sh_order)},
                       std::string(metric ? "" : "-DVRC_SS_NO_METRIC ") + sh_build_options(batch, gradient));
}

}  // namespace vrc
