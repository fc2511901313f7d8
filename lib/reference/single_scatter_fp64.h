// The FP64 host reference of the single-scattering kernel (kernels/ss.cl): the same estimator, the
// same samples and the shared light math (kernels/shared) in double precision, for the tests that
// hold the kernel to it. Part of the reference library, linked by tests and benchmarks only.
#pragma once
#include "render/single_scatter.h"

namespace vrc {

// Outputs in the layouts of single_scatter_device.
void single_scatter_fp64(const DeviceScene& scene, const InScatterBatch& batch, double* value, double* gradient,
                         double* metric = nullptr);

}  // namespace vrc
