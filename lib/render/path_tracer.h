// Integrator "pt": the unbiased reference volumetric path tracer (kernels/pt.cl).
#pragma once
#include "device/device.h"
#include "render/renderer.h"
#include "render/single_scatter.h"

namespace vrc {

class PathTracer : public Integrator {
 public:
  explicit PathTracer(Device& device);
  ~PathTracer() override;
  void render(const DeviceScene& scene, const std::map<std::string, double>& options, const ProgressFn& progress,
              std::vector<float>& rgb, RenderStats& stats) override;

 private:
  Device& device_;
  cl_kernel kernel_ = nullptr;
};

// The options of the surface term that rc and pm take from the path tracer: the paths whose first
// interaction from the eye is at a surface (surface_first 1; 2: also the isotropic segments after
// it only attenuate, for rc's gather; 3: the segments in every cached medium, for a gather that
// reads spherical-harmonic records), with at most max_depth interactions, the camera segments in
// media with |g| <= cache_max_g only attenuating and taking single scattering from the lights by
// `direct_lights` connections; `surface_spp` paths per pixel, 0: 16 x `spp` (its noise dominates
// while a path costs far less than the lookups of a marched camera ray, docs/rc.md).
std::map<std::string, double> surface_term_options(const std::map<std::string, double>& options, int max_depth,
                                                   int surface_first, double cache_max_g);

// Reference for the cached in-scattering components, by path tracing from each point (kernels/pt.cl,
// vrc_pt_inscatter): E[L(x, wi)] with wi drawn from the phase function about the direction (uniform
// without directions), emitters hit before the first interaction excluded (single scattering from
// lights is estimated separately). surface_first = true, max_depth = 1: exactly single scattering
// from surfaces; surface_first = false, max_depth large: single scattering from surfaces plus
// multiple scattering. value: 3 per point. batch.eye_distances is ignored (the direction is fixed).
void inscatter_reference_device(const DeviceScene& scene, const InScatterBatch& batch, int max_depth, bool surface_first,
                                float* value);

}  // namespace vrc
