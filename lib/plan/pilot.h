// The planner's pilot: a small estimate of each cached component's share of the image, made with
// the very estimators rc renders with, so the share is of exactly what the plan would skip.
//
// - the image: pt at a reduced resolution (longest side max_side pixels), pt_spp paths a pixel;
// - the components: the camera pass at 1 ray a pixel on every stride-th pixel row and column, its
//   march points (subsampled to a cap, weights scaled up) evaluated by the components' kernels with
//   few samples each (ss.cl, ss_surfaces.cl, ms.cl), and its first surface points by the surface
//   records' kernel (pt.cl, vrc_surface_irradiance); share = the mean over pixels of
//   sum_points w L (RGB summed) / the pt image's mean, with the standard error of the pixel sums.
#pragma once
#include <cmath>
#include <cstdint>
#include "cache/radius.h"

namespace vrc {

class DeviceScene;

struct PilotShare {
  bool measured = false;
  double share = 0.0;    // of the image (sums over pixels and channels)
  double stderr_ = 0.0;  // its standard error over the pilot's pixels
  double seconds = 0.0;  // kernel time
  double ns_per_sample = NAN;  // kernel time per point and sample (light sample, direction, walk or path)
  int points = 0, samples = 0;
  double predicted_records = NAN;  // records the cache would need (world-space radii, below)
};

struct PilotOptions {
  uint32_t seed = 0;
  int max_side = 32;  // pilot image and pilot pixel grid, longest side
  int pt_spp = 16;
  int points_per_ray = 8;
  float cache_max_g = 0.9f;
  bool ss_lights = true, ss_surfaces = true, ms = true, surface = true;  // which shares to measure
  int ss_points = 1024, ss_samples = 4;
  int ssurf_points = 512, ssurf_samples = 8;
  int ms_points = 512, ms_walks = 8;
  int surface_points = 512, surface_samples = 16;
  // For the record-count prediction: rc's world-space radius policies and limits.
  float radius_scale = 0.25f, surface_radius_scale = 0.1f;
  RadiusLimits limits, surface_limits;
};

struct Pilot {
  double image_mean = 0.0;  // mean over pixels of R + G + B, from the pt pilot
  double pt_seconds = 0.0, camera_seconds = 0.0;
  int stride = 1, pixels = 0;  // the pilot pixel grid
  double march_points_per_ray = 0.0, surface_points_per_ray = 0.0;  // camera-pass queries per camera ray
  PilotShare ss_lights, ss_surfaces, ms, surface;
};

Pilot run_pilot(const DeviceScene& scene, const PilotOptions& options);

// The number of records a cache needs over a set of query points, from a subsample of them with
// radii r: each record covers the points within its radius, so records ~ sum_i 1 / n_i with n_i the
// sample's points within r_i of point i (itself included); the sum over a uniform subsample needs
// no rescaling (n_i shrinks with the subsample by the same factor as the number of terms).
double predicted_record_count(const float* points, const float* radii, size_t count);

}  // namespace vrc
