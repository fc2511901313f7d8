// Integrator "pm": volumetric photon mapping (Jensen & Christensen 1998), the baseline the seed
// compares radiance caching with. The light that reached a point straight from its emitter comes
// from the path-traced surface term, as in rc (direct light at the first surface and single
// scattering from the lights along the camera rays); everything that interacted at least once
// after its emitter comes from two photon maps (kernels/pm.cl): a volume map read by ray marching
// the camera rays (rc's camera pass) and a surface map read at the first surface they meet.
// Density estimates use a fixed radius per map (photon_map.cpp); more photons, less noise, the
// same bias until the radius shrinks with them. That bias is estimated in the same gather and
// reported as the stats' bias_estimate (render/kernel_bias.h).
#pragma once
#include "render/path_tracer.h"
#include "render/renderer.h"

namespace vrc {

class PhotonMapIntegrator : public Integrator {
 public:
  explicit PhotonMapIntegrator(Device& device);
  void render(const DeviceScene& scene, const OptionMap& options, const ProgressFn& progress,
              std::vector<float>& rgb, RenderStats& stats) override;

 private:
  Device& device_;
  PathTracer surface_;
};

}  // namespace vrc
