// The batched in-scattering query of the C API (vrcQueryInScattering and its OpenCL-buffer twin):
// the requested components (bits of VRC_COMPONENT_*) evaluated one after the other and summed, each
// with its own random numbers (the seed mixed with its bit). Arguments are checked by lib/api.
#pragma once
#include <cstddef>
#include "render/single_scatter.h"

namespace vrc {

// Host arrays in and out (layouts of vrcQueryInScattering). On failure radiance and gradient are untouched.
void query_in_scattering(const DeviceScene& scene, const InScatterBatch& batch, unsigned components, float* radiance,
                         float* gradient);

// The caller's buffers on the scene's device (vrcQueryInScatteringCL): points and directions packed
// xyz (directions may be null), radiance 3 and gradient 9 floats per point (gradient may be null).
// Everything runs on the device's queue; the call returns once the results are in the buffers.
// batch.points, directions and device are ignored.
void query_in_scattering_cl(const DeviceScene& scene, const InScatterBatch& batch, unsigned components,
                            _cl_mem* points, _cl_mem* directions, _cl_mem* radiance, _cl_mem* gradient);

}  // namespace vrc
