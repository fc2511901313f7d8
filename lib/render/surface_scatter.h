// Single scattering from surfaces at a batch of points: Ls_surf(x, omega) and grad_x Ls_surf, on the
// device (kernels/ss_surfaces.cl). Ls_surf is the in-scattered radiance of light that left a light,
// was reflected once by a diffuse surface (direct lighting there, through media) and scatters at x;
// emission of surfaces seen from x is not part of it (single_scatter_device counts it), so
//   single_scatter_device + surface_scatter_device
// is the in-scattered radiance of every path light -> [surface] -> x with at most one surface
// reflection and no other medium scattering. See docs/single-scattering.md.
#pragma once
#include "render/single_scatter.h"

namespace vrc {

// Same batch, layouts and metric as single_scatter_device (render/single_scatter.h): value 3 per
// point (RGB), gradient 9 per point (d/dx d/dy d/dz of R, then G, then B), metric (may be null)
// kMetricFloats per point. batch.samples: directions per point (one surface hit and one light sample
// each). Points outside every medium get 0. The gradient holds visibility from x constant: it leaves
// out the silhouette terms (occlusion outlines between surfaces of different radiance, as seen from x).
void surface_scatter_device(const DeviceScene& scene, const InScatterBatch& batch, float* value, float* gradient,
                            float* metric = nullptr);

}  // namespace vrc
