// Multiple scattering at a batch of points: Lm(x, omega) and its translation gradient, on the device
// (kernels/ms.cl, docs/multiple-scattering.md). Lm is the in-scattered radiance of every path that is
// neither single scattering from lights (single_scatter.h) nor single scattering from surfaces
// (x <- surface <- light), so the three components add up to the full in-scattered radiance.
#pragma once
#include "render/single_scatter.h"

namespace vrc {

// Same batch and output layout as single_scatter_device: value 3 per point (RGB); gradient 9 per point
// (d/dx d/dy d/dz of R, then G, then B; may be null); metric (may be null) kMetricFloats per point: the
// sum over samples of |luminance gradient of the sample| / n, then six zeros (no Hessian estimate is
// made for multiple scattering). batch.samples random walks per point, the first direction
// stratified over them. max_depth: most interactions per walk after x (as in
// inscatter_reference_device); Russian roulette from 5 on. batch.eye_distances is ignored: the
// gradient holds omega fixed. equiangular: the value of point-like lights (point, cosine, spot) by
// pt's segment estimator (distance-sampled vertex + equiangular point, balance heuristic) instead of
// plain NEE from the distance-sampled vertices, whose variance diverges near the light; the gradient
// is plain NEE's either way (bit-identical), the exact derivative of the plain estimator under
// common random numbers.
void multiple_scatter_device(const DeviceScene& scene, const InScatterBatch& batch, float* value, float* gradient,
                             float* metric = nullptr, int max_depth = 1024, bool equiangular = true);

}  // namespace vrc
