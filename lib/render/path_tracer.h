// Integrator "pt": the unbiased reference volumetric path tracer (kernels/pt.cl).
#pragma once
#include "device/device.h"
#include "render/renderer.h"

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

}  // namespace vrc
