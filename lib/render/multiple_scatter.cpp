#include "render/multiple_scatter.h"

#include "core/error.h"
#include "device/device.h"
#include "render/scene_kernel.h"
#include "scene/device_scene.h"

namespace vrc {

void multiple_scatter_device(const DeviceScene& scene, const InScatterBatch& batch, float* value, float* gradient,
                             float* metric, int max_depth, bool equiangular) {
  if (batch.count == 0) return;
  require(batch.samples >= 1, "multiple_scatter_device: samples must be >= 1");
  require(max_depth >= 0, "multiple_scatter_device: max_depth must be >= 0");
  require(batch.sh_order >= 0 && batch.sh_order <= 8, "multiple_scatter_device: sh_order must be in [0, 8]");
  // Eye distances (w) are not used by ms.cl: the direction is held fixed.
  run_inscatter_kernel(scene, "ms.cl", "vrc_multiple_scatter", batch, value, gradient, metric,
                       {cl_int(max_depth), cl_int(equiangular ? 1 : 0), cl_int(batch.sh_order)},
                       sh_build_options(batch, gradient));
}

}  // namespace vrc
