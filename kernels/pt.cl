/* Reference volumetric path tracer (integrator "pt"): unbiased, one work item per pixel, each
 * sample one walk (device/walk.h) from the camera. The same walk serves two point-batch kernels: the
 * in-scattering reference of the cached components' tests and the radiance cache's surface records.
 * Path filter: max_scatter >= 0 keeps only paths with at most that many medium scattering events;
 * once a path has used them all it crosses media with their transmittance only.
 */
#include "shared/types.h"
#include "shared/rng.h"
#include "shared/camera.h"
#include "shared/streams.h"
#include "shared/stratify.h"
#include "shared/phase.h"
#include "device/math.h"
#include "device/sampling.h"
#include "device/bvh.h"
#include "device/medium.h"
#include "device/lights.h"
#include "device/walk.h"

/* Primary ray through the point (u1, u2) of pixel (px, py) (shared/camera.h). */
VRC_FN float3 vrc_camera_dir(__constant const vrc_scene_info* info, int px, int py, float u1, float u2) {
  float sx, sy;
  vrc_camera_plane(px, py, info->width, info->height, u1, u2, &sx, &sy);
  return normalize(vrc_f3(info->cam_forward) + sx * vrc_f3(info->cam_right) + sy * vrc_f3(info->cam_up));
}

/* The random numbers drawn between PCG32 states `from` and `to` (shared/rng.h), modulo 2^16: the
 * LCG's distance (O'Neill's pcg-cpp, distance()), bit k from a jump of 2^k steps. A sample's draws
 * measure its work (a collision, a bounce, a light connection each draw some), so adaptive sampling
 * can weigh a pixel's samples by their cost; at most 16 iterations. */
VRC_FN uint vrc_pt_draws(vrc_ulong from, vrc_ulong to) {
  vrc_ulong mult = 6364136223846793005UL, plus = 1442695040888963407UL, bit = 1UL, distance = 0UL;
  while (((from ^ to) & 0xFFFFUL) != 0UL) {
    if ((from ^ to) & bit) {
      from = from * mult + plus;
      distance |= bit;
    }
    bit <<= 1;
    plus = (mult + 1UL) * plus;
    mult *= mult;
  }
  return (uint)distance;
}

/* Adds samples [sample_begin, sample_begin + sample_count) of every pixel to accum (xyz: radiance,
 * w: random numbers drawn, vrc_pt_draws), one sample at a time, so the sum is the same however the
 * samples are split into launches. active_count > 0: only
 * the pixels active_pixels[0 .. active_count) (distinct indices, adaptive sampling), one work item
 * each; 0: every pixel, work item i pixel i. */
VRC_KERNEL void vrc_pt(VRC_SCENE_PARAMS, __global float4* accum,
                     __global int* invalid_samples, __global int* counters, uint seed, int sample_begin,
                     int sample_count,
                     int max_scatter, int max_depth, int rr_depth, int split_mode,
                     int direct_lights, float split_max_g, __global const int* active_pixels, int active_count) {
  int pixel = get_global_id(0);
  if (active_count > 0) {
    if (pixel >= active_count) return;
    pixel = active_pixels[pixel];
  }
  if (pixel < 0 || pixel >= info->width * info->height) return;
  vrc_scene s = vrc_scene_make(VRC_SCENE_ARGS);
  vrc_path_limits lim = vrc_path_limits_make(max_depth, rr_depth);
  lim.max_scatter = max_scatter;
  lim.split = vrc_cache_split_make(split_mode, split_max_g);
  lim.direct_lights = direct_lights;
  int px = pixel % info->width, py = pixel / info->width;
  float4 sum = accum[pixel];
  for (int k = 0; k < sample_count; ++k) {
    vrc_rng rng = vrc_rng_seed((vrc_ulong)pixel, (vrc_ulong)(sample_begin + k), (vrc_ulong)seed ^ VRC_STREAM_PT_CAMERA);
    const vrc_ulong first_state = rng.state;
    float u1 = vrc_rng_float(&rng), u2 = vrc_rng_float(&rng);
    float3 d = vrc_camera_dir(info, px, py, u1, u2);
    float3 L = vrc_walk(&s, vrc_f3(info->cam_origin), d, info->camera_medium, &rng, lim, counters, 0);
    if (!vrc_finite3(L)) { /* never let one bad sample poison an image: drop it and count it */
      atomic_inc(invalid_samples);
      L = (float3)(0.0f);
    }
    sum += (float4)(L, (float)vrc_pt_draws(first_state, rng.state));
  }
  accum[pixel] = sum;
}

/* Reference for the in-scattered radiance at medium points (tests of the cached components):
 * Li_rest(x, omega) = E[L(x, wi)] with wi drawn from the phase function about omega (uniform on the
 * sphere without directions or for |g| < VRC_HG_ISOTROPIC_EPS), L path traced as by vrc_pt with
 * emitters hit before the first interaction excluded (that light is single scattering from lights,
 * which the kernels estimate separately). So with split_mode VRC_SPLIT_CAMERA (shared/cache_split.h,
 * every medium) and max_depth = 1 it is exactly single scattering from surfaces; with
 * VRC_SPLIT_NONE and a large max_depth it is single scattering from surfaces plus multiple
 * scattering. The signature is that of every point-batch kernel
 * (lib/render/scene_kernel.h); it estimates no gradient, so out_gradient and out_metric are not
 * written. */
VRC_KERNEL void vrc_pt_inscatter(VRC_SCENE_PARAMS,
                               __global const float4* points, __global const float4* directions, int has_directions,
                               int count, int samples, uint seed, __global float4* out_value,
                               __global float4* out_gradient, __global float4* out_metric, int max_depth,
                               int split_mode) {
  int i = get_global_id(0);
  if (i >= count) return;
  vrc_scene s = vrc_scene_make(VRC_SCENE_ARGS);
  float3 x = points[i].xyz;
  int medium = vrc_locate_medium(&s, x);
  float3 sum = (float3)(0.0f);
  if (medium >= 0) {
    float g = media[medium].g;
    float3 omega = has_directions ? normalize(directions[i].xyz) : (float3)(0.0f, 0.0f, 1.0f);
    if (!has_directions) g = 0.0f;
    vrc_path_limits lim = vrc_path_limits_make(max_depth, 5);
    lim.split = vrc_cache_split_make(split_mode, VRC_SPLIT_EVERY_MEDIUM);
    lim.paths = VRC_PATHS_SCATTERED;
    for (int k = 0; k < samples; ++k) {
      vrc_rng rng = vrc_rng_seed((vrc_ulong)i, (vrc_ulong)k, (vrc_ulong)seed ^ VRC_STREAM_PT_INSCATTER);
      float3 wi = vrc_sample_hg(vrc_rng_float(&rng), vrc_rng_float(&rng), omega, g);
      float3 L = vrc_walk(&s, x, wi, medium, &rng, lim, 0, 0);
      if (vrc_finite3(L)) sum += L;
    }
    sum /= (float)samples;
  }
  out_value[i] = (float4)(sum, 0.0f);
}

/* Indirect light at points on diffuse surfaces, for the radiance cache's surface records: the
 * cosine-weighted mean radiance arriving at surface point x (point i: xyz; triangle index in w) on
 * the side of normal n (normals[i].xyz, unit), counting only light that interacted at least once
 * (scattered in a medium or reflected) after leaving its emitter: emitters hit before the first
 * interaction are left out (VRC_PATHS_SCATTERED) — the surface term's next-event estimate at x has
 * them. Albedo / pi times the irradiance is albedo times this mean. Directions are cosine-distributed
 * and stratified over the samples; each is path traced as by vrc_pt from x, past the rounding of x's
 * plane (vrc_leave_tmin), in the medium on that side (normals[i].w, -1: vacuum). Gradient and metric
 * are not estimated (the cache fits gradients to neighbouring records). */
VRC_KERNEL void vrc_surface_irradiance(VRC_SCENE_PARAMS,
                                     __global const float4* points, __global const float4* normals, int count,
                                     int samples, uint seed, __global float4* out_value) {
  int i = get_global_id(0);
  if (i >= count) return;
  vrc_scene s = vrc_scene_make(VRC_SCENE_ARGS);
  float3 x = points[i].xyz, n = normalize(normals[i].xyz);
  __global const vrc_triangle* tri = &tris[(int)points[i].w];
  int medium = (int)normals[i].w;
  vrc_path_limits lim = vrc_path_limits_make(1024, 5);
  lim.paths = VRC_PATHS_SCATTERED;
  unsigned int key = (unsigned int)vrc_splitmix64(((vrc_ulong)seed << 32) ^ (vrc_ulong)i);
  float3 sum = (float3)(0.0f);
  for (int k = 0; k < samples; ++k) {
    vrc_rng rng = vrc_rng_seed((vrc_ulong)i, (vrc_ulong)k, (vrc_ulong)seed ^ VRC_STREAM_SURFACE_IRRADIANCE);
    float u1 = vrc_stratified(k, samples, key, 0, &rng), u2 = vrc_stratified(k, samples, key, 1, &rng);
    float3 wi = vrc_sample_cosine_hemisphere(u1, u2, n);
    lim.start_tmin = vrc_leave_tmin(tri, wi);
    float3 L = vrc_walk(&s, x, wi, medium, &rng, lim, 0, 0);
    if (vrc_finite3(L)) sum += L;
  }
  out_value[i] = (float4)(sum / (float)samples, 0.0f);
}
