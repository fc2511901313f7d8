// Integrator "pt": the unbiased reference volumetric path tracer (kernels/pt.cl).
#pragma once
#include "device/device.h"
#include "render/options.h"
#include "render/renderer.h"
#include "render/single_scatter.h"

namespace vrc {

// What one launch of the path tracer renders: pt's own options, and the path filters that rc and pm
// set for their surface term and the planner's pilot for its image (kernels/device/walk.h, vrc_path_limits).
struct PathTraceParams {
  PtOptions pt;
  int surface_first = 0;     // see surface_term_params
  int direct_lights = 0;     // light connections per camera segment in the surface term (rc, pm)
  double cache_max_g = 2.0;  // surface_first holds in media with |g| <= this
  int image_downscale = 1;   // the planner's pilot renders the camera at 1/this of the resolution
  bool light_volumes = false;  // connections through grids from the light transmittance volumes (rc)
};

class PathTracer : public Integrator {
 public:
  explicit PathTracer(Device& device);
  ~PathTracer() override;
  // Integrator "pt": trace() with pt's options and no filters.
  void render(const DeviceScene& scene, const OptionMap& options, const ProgressFn& progress,
              std::vector<float>& rgb, RenderStats& stats) override;
  void trace(const DeviceScene& scene, const PathTraceParams& params, const ProgressFn& progress,
             std::vector<float>& rgb, RenderStats& stats);

 private:
  Device& device_;
  cl_kernel kernel_ = nullptr;
};

// The surface term that rc and pm take from the path tracer: the paths whose first
// interaction from the eye is at a surface (surface_first 1; 2: also the isotropic segments after
// it only attenuate, for rc's gather; 3: the segments in every cached medium, for a gather that
// reads spherical-harmonic records), with at most max_depth interactions, the camera segments in
// media with |g| <= cache_max_g only attenuating and taking single scattering from the lights by
// `direct_lights` connections; `surface_spp` paths per pixel, 0: 16 x `spp` (its noise dominates
// while a path costs far less than the lookups of a marched camera ray, docs/rc.md); seed and
// rr_depth are the caller's.
PathTraceParams surface_term_params(int spp, int surface_spp, int seed, int rr_depth, int direct_lights, int max_depth,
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
