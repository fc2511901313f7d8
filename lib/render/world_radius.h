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
// The largest radius up to `radius` whose ball sees about the extinction of its centre: for every
// point y of the ball, |sigma_t(y) - sigma_t(x)| |y - x| <= kBallOpticalDifference or
// |rho(y) - rho(x)| <= kDensityRelativeChange (rho(x) + kDensityFloor rho_max) (sigma_scale: the
// medium's largest channel of sigma_t per unit density), tested on shells of the ball. The light a
// record holds changes with the optical distances around it, and a record blended across a jump of
// the density mixes the light of two media: radii shrink where the extinction varies, within the
// ball and not only at its centre, in optical units (thin smoke's records stay large).
constexpr float kBallOpticalDifference = 0.25f;
// ... or within kDensityRelativeChange of its own level (plus kDensityFloor of the grid's maximum):
// deep in a dense cloud, where the optical bound alone pinned records to a few mean free paths.
constexpr float kDensityRelativeChange = 0.5f;
constexpr float kDensityFloor = 0.1f;
float density_ball_radius(const DensityGrid& g, const vec3& x, float radius, float sigma_scale);
void cap_radii_in_grids(const DeviceScene& scene, const std::vector<CacheQuery>& at, const RadiusLimits& limits,
                        std::vector<float>& radii);

}  // namespace vrc
