// Integrator "pt": the unbiased reference volumetric path tracer (kernels/pt.cl).
#pragma once
#include "device/device.h"
#include "math/fp64.h"  // fp64::vrc_cache_split
#include "render/options.h"
#include "render/renderer.h"
#include "render/single_scatter.h"

namespace vrc {

// What one launch of the path tracer renders: pt's own options, and the path filters that rc and pm
// set for their surface term and the planner's pilot for its image (kernels/device/walk.h, vrc_path_limits).
struct PathTraceParams {
  PtOptions pt;
  // The segments the caches own only attenuate (shared/cache_split.h); pt: none.
  fp64::vrc_cache_split split = fp64::vrc_cache_split_make(VRC_SPLIT_NONE, VRC_SPLIT_EVERY_MEDIUM);
  int direct_lights = 0;     // light connections per camera segment in the surface term (rc, pm)
  int image_downscale = 1;   // the planner's pilot renders the camera at 1/this of the resolution
  bool light_volumes = false;  // connections through grids from the light transmittance volumes (rc)
  // Adaptive sampling (render/adaptive_sampling.h): only these pixels (distinct, row-major indices)
  // are traced, the others are 0 in the image; null or empty: every pixel.
  const std::vector<int>* active_pixels = nullptr;
  // When set, with 2 spp or more: the image of the first spp / 2 samples alone (pm's noise from its
  // halves, render/pm_pass_noise.h); the launches end there, the image is the same samples'.
  std::vector<float>* first_half = nullptr;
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
  // The next render() traces only these pixels (progressive passes with adaptive sampling); the list
  // is used once and cleared.
  bool set_active_pixels(std::vector<int> pixels) override;
  // The last trace's random numbers drawn per sample by pixel (kernels/pt.cl, vrc_pt_draws; 0 for a
  // pixel it did not trace).
  std::vector<float> pixel_cost() const override { return pixel_draws_; }

 private:
  Device& device_;
  std::vector<int> active_pixels_;
  std::vector<float> pixel_draws_;
};

// The max_depth of a surface term whose light after the first surface comes from elsewhere (rc's
// surface cache, pm's photons): emission and the direct light at the first surface only.
constexpr int kDirectAtFirstSurface = 1;

// The surface term that rc and pm take from the path tracer: the paths that the caches' `split`
// leaves to it (shared/cache_split.h: the segments it gives the caches only attenuate, and take
// single scattering from the lights by `direct_lights` connections), with at most max_depth
// interactions; `surface_spp` paths per pixel, 0: 16 x `spp` (its noise dominates while a path
// costs far less than the lookups of a marched camera ray, docs/rc.md); seed and rr_depth are the
// caller's.
PathTraceParams surface_term_params(int spp, int surface_spp, int seed, int rr_depth, int direct_lights, int max_depth,
                                    const fp64::vrc_cache_split& split);

// Reference for the cached in-scattering components, by path tracing from each point (kernels/pt.cl,
// vrc_pt_inscatter): E[L(x, wi)] with wi drawn from the phase function about the direction (uniform
// without directions), emitters hit before the first interaction excluded (single scattering from
// lights is estimated separately). surface_first = true (the eye segments of every medium only
// attenuate: VRC_SPLIT_CAMERA), max_depth = 1: exactly single scattering from surfaces;
// surface_first = false, max_depth large: single scattering from surfaces plus multiple scattering.
// value: 3 per point. batch.eye_distances is ignored (the direction is fixed).
void inscatter_reference_device(const DeviceScene& scene, const InScatterBatch& batch, int max_depth, bool surface_first,
                                float* value);

}  // namespace vrc
