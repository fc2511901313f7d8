// The indirect light arriving at points on diffuse surfaces (kernels/pt.cl, vrc_surface_irradiance):
// the records of the radiance cache's surface component, and their world-space radii.
#pragma once
#include <cstdint>
#include <vector>
#include "cache/radius.h"
#include "render/wave_scheduler.h"

namespace vrc {

class DeviceScene;

// For each point (CacheQuery::position on triangle CacheQuery::tri, direction = unit normal on the side
// that is lit, medium = the medium on that side): the cosine-weighted mean radiance of the light
// that interacted at least once after leaving its emitter (3 per point), from `samples` paths.
void surface_irradiance_device(const DeviceScene& scene, const std::vector<CacheQuery>& at, int samples,
                               uint32_t seed, float* value, bool light_volumes = false);

// Radii of surface records: scale x the smaller of the distance to the geometry the hemisphere
// above the point sees (surfaces and medium boundaries, along the 26 probe directions within 84 deg
// of the normal) and the distance to the nearest light, clamped to `limits`: the indirect light at a
// surface changes over the distance to what it sees (the split-sphere argument of Ward's irradiance
// cache), and a medium lit nearby is such a source (a floor beside a glowing fog box).
void surface_radii(const DeviceScene& scene, const std::vector<CacheQuery>& at, float scale, const RadiusLimits& limits,
                   std::vector<float>& radii);

}  // namespace vrc
