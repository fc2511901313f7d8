// Integrator "rc": volumetric radiance caching. Single scattering from lights is cached (octree of
// records with gradients, filled in waves) and gathered along camera rays by ray marching; the
// surface term (emission and attenuated direct light at the first surface) comes from the path
// tracer restricted to that path space (max_scatter 0, max_depth 1). Its path space is exactly that
// of `pt` with max_depth = 1 (ARCHITECTURE.md, docs/rc.md).
#pragma once
#include <cstdint>
#include <memory>
#include <vector>
#include "cache/record_cache.h"
#include "render/path_tracer.h"
#include "render/renderer.h"

namespace vrc {

class RadianceCacheIntegrator : public Integrator {
 public:
  explicit RadianceCacheIntegrator(Device& device);
  void render(const DeviceScene& scene, const OptionMap& options, const ProgressFn& progress,
              std::vector<float>& rgb, RenderStats& stats) override;
  // While on, every render reuses the records of the first render since it went on (the passes of
  // one progressive render: same camera and content, options but the seed and spp the same), and
  // direction-dependent records too; off, the records stay for the next render by the usual rule.
  void hold_records(bool on) override;

 private:
  Device& device_;
  PathTracer surface_;
  // The caches of the last render, kept for the next when it renders the same content
  // (DeviceScene::content_hash) with the same options and direction-free records (isotropic
  // media): a camera fly-through of a static cloud reuses its records and adds only those its new
  // views need. Anything else that changes (a new frame of the medium, a light) starts afresh.
  uint64_t kept_key_ = 0;
  std::vector<std::unique_ptr<RecordCache>> kept_;
  bool holding_ = false;
  uint64_t held_key_ = 0;   // while holding: the key of the held records, without spp and surface_spp
  uint64_t after_key_ = 0;  // while holding: kept_key_ once it ends (0: the records go)
};

}  // namespace vrc
