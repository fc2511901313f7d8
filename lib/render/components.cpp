#include "render/components.h"

#include <cstring>
#include <string>
#include "core/error.h"
#include "render/multiple_scatter.h"
#include "render/surface_scatter.h"
#include "shared/streams.h"
#include "vrc.h"

namespace vrc {

const std::vector<Component>& components() {
  static const std::vector<Component> registry = {
      {"ss_lights", VRC_COMPONENT_SS_LIGHTS, "ss.cl",
       [](const DeviceScene& s, const InScatterBatch& b, float* v, float* g, float* m) {
         single_scatter_device(s, b, v, g, m);
       },
       VRC_STREAM_QUERY_SS_LIGHTS, VRC_STREAM_PILOT_SS_LIGHTS, VRC_STREAM_RC_SS_LIGHTS, &RcOptions::ss_lights, &RcOptions::record_samples,
       RecordModel::Extrapolated, RadiusPolicy::Metric, false, true},
      {"ss_surfaces", VRC_COMPONENT_SS_SURFACES, "ss_surfaces.cl",
       [](const DeviceScene& s, const InScatterBatch& b, float* v, float* g, float* m) {
         surface_scatter_device(s, b, v, g, m);
       },
       VRC_STREAM_QUERY_SS_SURFACES, VRC_STREAM_PILOT_SS_SURFACES, VRC_STREAM_RC_INDIRECT,
       &RcOptions::ss_surfaces,
       &RcOptions::record_samples_surfaces, RecordModel::Estimated, RadiusPolicy::FreePath, true, false},
      {"ms", VRC_COMPONENT_MS, "ms.cl",
       [](const DeviceScene& s, const InScatterBatch& b, float* v, float* g, float* m) {
         multiple_scatter_device(s, b, v, g, m);
       },
       VRC_STREAM_QUERY_MS, VRC_STREAM_PILOT_MS, VRC_STREAM_RC_INDIRECT, &RcOptions::ms, &RcOptions::record_samples_ms,
       RecordModel::Estimated, RadiusPolicy::Diffusion, true, false},
  };
  return registry;
}

const Component& component(const char* name) {
  for (const Component& c : components())
    if (std::strcmp(c.name, name) == 0) return c;
  fail(VRC_ERROR_INVALID_ARGUMENT, std::string("unknown component '") + name + "'");
}

unsigned component_bits() {
  unsigned bits = 0;
  for (const Component& c : components()) bits |= c.bit;
  return bits;
}

}  // namespace vrc
