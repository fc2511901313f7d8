// The components of the in-scattered radiance Li = Ls + Lm (ARCHITECTURE.md sections 1-2), in one
// registry: single scattering from the lights (ss_lights), from the surfaces (ss_surfaces) and
// multiple scattering (ms). Each one's name (rc's option switch, the planner's effect, the stats
// key), its VRC_COMPONENT_* bit, kernel and host launcher, random streams, typed options, record
// model and radius policy live here; rc, vrcQueryInScattering and the planner's pilot iterate over
// the registry instead of naming the components one by one.
#pragma once
#include <cstdint>
#include <vector>
#include "render/options.h"
#include "render/single_scatter.h"

namespace vrc {

class DeviceScene;

// What a record of the component holds.
enum class RecordModel {
  Extrapolated,  // value, gradient and metric from the kernel's samples; extrapolated along the gradient
  Estimated,     // a Monte Carlo estimate: blended as a constant, its gradient fitted to its neighbours
};

// How a record's valid radius is chosen.
enum class RadiusPolicy {
  Metric,     // the single-scattering error metric (cache/radius.h, rc's `metric`), halved at shadow
              // and emission boundaries (shrink_radii_at_boundaries)
  FreePath,   // world space from the distances to surfaces and lights and the mean free path (render/world_radius.h)
  Diffusion,  // the same with the diffusion length of the medium instead of its mean free path
};

// The host launcher of a component's kernel over a batch of points: value (3 per point, or 3 K with
// spherical harmonics), gradient (9 per point, may be null) and metric (kMetricFloats, may be null).
using ComponentLauncher = void (*)(const DeviceScene& scene, const InScatterBatch& batch, float* value, float* gradient,
                                   float* metric);

struct Component {
  const char* name;             // "ss_lights", "ss_surfaces", "ms"
  unsigned bit;                 // VRC_COMPONENT_* of vrcQueryInScattering
  const char* kernel;           // its kernel file (kernels/)
  ComponentLauncher launch;
  uint32_t query_stream;        // xor-ed into the caller's seed by vrcQueryInScattering (shared/streams.h)
  uint32_t pilot_stream;        // the planner pilot's share of the component
  uint32_t rc_stream;           // the waves of rc's cache that holds it
  int RcOptions::*enabled;      // rc's switch of the component
  int RcOptions::*samples;      // rc's samples per record
  RecordModel records;
  RadiusPolicy radius;
  bool projects_sh;             // its kernel can project onto spherical harmonics (InScatterBatch::sh_order)
  // rc's surface term evaluates it along the camera segments instead of a cache while rc's
  // direct_lights > 0 (light connections per segment, kernels/pt.cl)
  bool direct_in_surface_term;
};

// Every component, in the order of their VRC_COMPONENT_* bits.
const std::vector<Component>& components();
// The component of a name; throws VRC_ERROR_INVALID_ARGUMENT for another.
const Component& component(const char* name);
// The bits of every component (the components argument vrcQueryInScattering accepts).
unsigned component_bits();

}  // namespace vrc
