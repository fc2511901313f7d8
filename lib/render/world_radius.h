// World-space valid radii for the components whose records are Monte Carlo estimates too noisy to
// differentiate reliably (multiple scattering, single scattering from surfaces; docs/rc.md).
//
// Such a record's radius must not depend on its own samples (a sample that overestimates L also
// has the steeper gradient: radii from the samples bias the blend low), so it comes from the scene
// alone, from the lengths over which these components can change:
//   R = scale * min(max(d_geometry, mfp), d_light)
// - d_geometry: distance to the nearest surface or medium boundary (probe rays in 26 directions):
//   light reflected off a surface, and the boundary layer of a medium, vary on that scale;
// - mfp = 1 / max sigma_t: inside a medium, multiply scattered light is smooth over a mean free
//   path even next to a boundary, so d_geometry never pushes R below it;
// - d_light: distance to the nearest light (point, or the closest point of an area light): light
//   that scattered a few times near a source still follows its 1/r fall-off.
// The result is then clamped to the world and pixel limits. A record whose ball reaches a surface
// (d_geometry < R) may only serve queries that see its centre (near_surface).
#pragma once
#include <cstdint>
#include <vector>
#include "cache/radius.h"
#include "render/wave_scheduler.h"
#include "scene/density_grid.h"
#include "shared/types.h"

namespace vrc {

class DeviceScene;

// Radii for records at `at` (in the same order), already clamped to `limits`.
// diffuse: multiple scattering, whose length inside a medium is the larger of the mean free path and
// the diffusion length (below).
void world_radii(const DeviceScene& scene, const std::vector<CacheQuery>& at, float scale, bool diffuse,
                 const RadiusLimits& limits, std::vector<float>& radii, std::vector<uint8_t>& near_surface);

// The three lengths of the model above, for tests and the debug views.
// Distance from x to the nearest triangle (surfaces only, or boundaries too), at most up_to.
float distance_to_geometry(const DeviceScene& scene, const vec3& x, float up_to, bool surfaces_only);
float distance_to_lights(const DeviceScene& scene, const vec3& x);
// 1 / sqrt(3 sigma_a sigma_t (1 - g)), the shortest over the channels (infinite without absorption):
// the length over which multiply scattered light changes deep in a dense medium.
float diffusion_length(const vrc_medium& m);

// Grid media. The largest channel of sigma_t at x (homogeneous: the constant).
float local_sigma_t(const DeviceScene& scene, int medium, const vec3& x);
// The largest radius up to `radius` whose ball keeps the density within kDensityRadiusFraction of
// its own level, |rho(y) - rho(x)| <= fraction (rho(x) + floor), with a floor of kDensityFloor times
// the grid's maximum (thin wisps do not pin records to the pixel limit), tested on shells of the
// ball. Every component's light carries the transmittance of connections through the grid and
// sigma_s of the walks' vertices, which vary on this scale, and a record blended across a jump of
// the density mixes the light of two media: radii shrink where the density varies, within the
// ball and not only at its centre.
constexpr float kDensityFloor = 0.1f;
constexpr float kDensityRadiusFraction = 0.5f;
float density_ball_radius(const DensityGrid& g, const vec3& x, float radius);
void cap_radii_in_grids(const DeviceScene& scene, const std::vector<CacheQuery>& at, const RadiusLimits& limits,
                        std::vector<float>& radii);

}  // namespace vrc
