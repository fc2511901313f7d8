// Integrator "rc": volumetric radiance caching. Single scattering from lights is cached (octree of
// records with gradients, filled in waves) and gathered along camera rays by ray marching; the
// surface term (emission and attenuated direct light at the first surface) comes from the path
// tracer restricted to that path space (max_scatter 0, max_depth 1). Its path space is exactly that
// of `pt` with max_depth = 1 (ARCHITECTURE.md, docs/rc.md).
#pragma once
#include "render/path_tracer.h"
#include "render/renderer.h"

namespace vrc {

class RadianceCacheIntegrator : public Integrator {
 public:
  explicit RadianceCacheIntegrator(Device& device);
  void render(const DeviceScene& scene, const std::map<std::string, double>& options, const ProgressFn& progress,
              std::vector<float>& rgb, RenderStats& stats) override;

 private:
  Device& device_;
  PathTracer surface_;
};

}  // namespace vrc
