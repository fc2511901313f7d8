// Whether a render fits in memory, decided before anything is allocated: a resolution (x spp x
// march points for rc) too large is refused with what it would need, instead of failing in the
// driver or the allocator after minutes (an empty 16384^2 pt render took 11.6 GB and 67 s).
#pragma once
#include <string>
#include "render/options.h"

namespace vrc {

class Device;

struct MemoryEstimate {
  double host_bytes = 0;     // host memory of the render (images, march points, ...)
  double device_bytes = 0;   // device buffers together
  double largest_buffer = 0; // the largest single device buffer
};

// What rc and pm need besides the path tracer's launch, added to e (the integrator registry's
// `memory`, render/integrators.h): march points, and pm's photons.
void rc_memory(double pixels, const OptionMap& options, MemoryEstimate& e);
void pm_memory(double pixels, const OptionMap& options, MemoryEstimate& e);

// What integrator `name` needs for a width x height image with `options` (lower bounds of the
// per-pixel buffers; the scene's own buffers are allocated at commit and not counted). An option
// `options` lacks has its default (render/options.h).
MemoryEstimate estimate_render_memory(const std::string& name, int width, int height,
                                      const OptionMap& options);

// Throws VRC_ERROR_OUT_OF_MEMORY naming the need and the limit when the estimate exceeds half the
// host's physical memory, three quarters of the device's global memory or its largest allocation.
void check_memory_budget(const Device& device, const std::string& name, int width, int height,
                         const OptionMap& options);

}  // namespace vrc
