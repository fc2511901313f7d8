/* Single scattering from lights at a batch of points: in-scattered radiance Ls(x, omega) (RGB) and
 * its gradient with respect to x (3 x RGB), from the same samples (ARCHITECTURE.md section 1).
 *
 * Each of the n samples of a point picks one light with probability proportional to its estimated
 * unoccluded contribution at that point (stratified over the n samples), then a point on it (area
 * lights: stratified over the triangle's area, so the sample points do not move with x), and adds
 * f / pdf and grad f / pdf, with grad f from the product rule over the factors of shared/light_terms.h
 * and the optical-depth gradient of vrc_optical_depth. Visibility is held constant. Everything but
 * the ray queries is the same source as the FP64 host reference (lib/render/single_scatter_fp64.cpp). */
#include "shared/types.h"
#include "shared/rng.h"
#include "shared/streams.h"
#include "shared/stratify.h"
#include "shared/light_terms.h"
#include "device/math.h"
#include "device/sampling.h"
#include "device/bvh.h"
#include "device/medium.h"
#include "device/lights.h"
#include "device/light_choice.h"
#include "device/ss_accumulate.h"
#include "device/ss_query.h"

VRC_FN_INLINE float vrc_ss_importance(const vrc_scene* s, __global const vrc_light* l, float3 x, float sigma) {
  float area = 0.0f;
  float3 position = vrc_f3(l->position), axis = vrc_f3(l->direction);
  float lum = vrc_luminance(vrc_f3(l->intensity));
  if (l->type == VRC_LIGHT_AREA) {
    __global const vrc_triangle* tri = &s->tris[l->triangle];
    float3 e1 = vrc_f3(tri->e1), e2 = vrc_f3(tri->e2);
    float3 n = cross(e1, e2);
    area = 0.5f * length(n);
    axis = n / (2.0f * area);
    position = vrc_f3(tri->v0) + (e1 + e2) * (1.0f / 3.0f);
  }
  return vrc_light_importance(l->type, lum, position, axis, l->cutoff, l->beam, l->inv_transition,
                              area, x, sigma, s->info->ray_epsilon);
}

/* Per point, up to this many lights keep their importances in private memory, so choosing a light
 * for each sample costs O(lights) additions instead of O(lights) importance evaluations. */
#define VRC_SS_CACHED_LIGHTS 32

/* Beyond VRC_SS_CACHED_LIGHTS lights, with the hierarchy on, the samples choose through it
 * (device/light_choice.h) instead of by the exact per-light importances below, whose O(lights)
 * cost per sample would dominate; up to that, every light's importance at x is cheap and exact. */
VRC_FN_INLINE int vrc_ss_uses_tree(const vrc_scene* s) {
  return s->info->light_sampler == VRC_LIGHT_SAMPLER_TREE && s->info->light_count > VRC_SS_CACHED_LIGHTS;
}

/* The light connection of sample k of n at point i: a light chosen with probability proportional
 * to its importance at x (total: their sum; with `uniform`, every light weighs 1; `importance`, if not
 * null, holds them already, else they are recomputed), and a point on it. Returns 0 when the sample
 * contributes nothing (rounding at the top of the CDF). Shared by both kernels of this file, so the
 * visibility probes see exactly the connections the estimate used. */
typedef struct {
  __global const vrc_light* light;
  float3 y;  /* light point (unused for directional lights; the environment: the unit direction) */
  float pdf; /* of choosing the light and the point (area measure for area lights, solid angle for the environment) */
} vrc_ss_choice;

VRC_FN_INLINE int vrc_ss_choose(const vrc_scene* s, float3 x, float sigma, float total, int i, int k, int samples, uint seed,
                         int uniform, const float* importance, vrc_ss_choice* out) {
  unsigned int key = (unsigned int)vrc_splitmix64(((vrc_ulong)seed << 32) ^ (vrc_ulong)i);
  vrc_rng rng = vrc_rng_seed((vrc_ulong)i, (vrc_ulong)k, (vrc_ulong)seed ^ VRC_STREAM_SS_LIGHTS);
  float u_light = vrc_stratified(k, samples, key, 0, &rng);
  float u1 = vrc_stratified(k, samples, key, 1, &rng), u2 = vrc_stratified(k, samples, key, 2, &rng);
  int j = 0;
  if (!uniform && vrc_ss_uses_tree(s)) {
    /* Many lights: the light hierarchy's choice, O(log lights) per sample. */
    const vrc_light_query lq = vrc_light_query_point(x, (float3)(0.0f));
    j = vrc_light_choose(s, &lq, u_light, &out->pdf);
    if (j < 0) return 0;
  } else {
    /* Light j with probability importance_j / total. */
    float target = u_light * total, acc = 0.0f, q = 0.0f;
    for (; j < s->info->light_count; ++j) {
      q = uniform ? 1.0f : (importance ? importance[j] : vrc_ss_importance(s, &s->lights[j], x, sigma));
      acc += q;
      if (target < acc && q > 0.0f) break;
    }
    if (j == s->info->light_count) return 0; /* an O(ulp) loss */
    out->pdf = q / total;
  }
  out->light = &s->lights[j];
  out->y = vrc_f3(out->light->position);
  if (out->light->type == VRC_LIGHT_AREA) {
    __global const vrc_triangle* tri = &s->tris[out->light->triangle];
    float3 e1 = vrc_f3(tri->e1), e2 = vrc_f3(tri->e2);
    out->y = vrc_sample_triangle(u1, u2, vrc_f3(tri->v0), e1, e2);
    out->pdf /= 0.5f * length(cross(e1, e2));
  } else if (out->light->type == VRC_LIGHT_CONSTANT) {
    out->y = vrc_sample_uniform_sphere(u1, u2); /* stratified directions that stay put when x moves */
    out->pdf *= VRC_ENVIRONMENT_PDF;
  }
  return 1;
}

/* Samples at x: `samples`, times the largest boost any area light asks for there
 * (vrc_area_light_sample_boost). Both kernels of this file and the FP64 reference use it. */
VRC_FN_INLINE int vrc_ss_sample_count(const vrc_scene* s, float3 x, int samples) {
  int boost = 1;
  for (int j = 0; j < s->info->light_count; ++j) {
    __global const vrc_light* l = &s->lights[j];
    if (l->type != VRC_LIGHT_AREA) continue;
    __global const vrc_triangle* tri = &s->tris[l->triangle];
    boost = max(boost, vrc_area_light_sample_boost(x, vrc_f3(tri->v0), vrc_f3(tri->e1), vrc_f3(tri->e2)));
  }
  return samples * boost;
}

/* Total light importance at x, in x's medium of mean extinction sigma; the importances themselves go
 * to `importance` when it is not null (light_count <= VRC_SS_CACHED_LIGHTS). */
VRC_FN_INLINE float vrc_ss_total_importance(const vrc_scene* s, float3 x, float sigma, float* importance) {
  float total = 0.0f;
  for (int j = 0; j < s->info->light_count; ++j) {
    float q = vrc_ss_importance(s, &s->lights[j], x, sigma);
    if (importance) importance[j] = q;
    total += q;
  }
  return total;
}

VRC_KERNEL void vrc_single_scatter(VRC_SCENE_PARAMS,
                                 __global const float4* points, __global const float4* directions,
                                 int has_directions, int count, int samples, uint seed, __global float4* out_value,
                                 __global float4* out_gradient, __global float4* out_metric) {
  int i = get_global_id(0);
  if (i >= count) return;
  vrc_scene s = vrc_scene_make(VRC_SCENE_ARGS);

  const vrc_ss_query q = vrc_ss_query_load(&s, points, directions, has_directions, i);
  const float3 x = q.x;
  const int medium = q.medium;
  /* Value, gradient and, for the valid-radius metrics, |grad| and the Hessian (device/ss_accumulate.h). */
  vrc_ss_accum acc = vrc_ss_accum_zero();
  /* Outside every medium nothing scatters: Ls is 0. */
  if (medium >= 0 && info->light_count > 0) {
    float sigma = vrc_mean3(vrc_sigma_t_at(&s, medium, x));
    float cached[VRC_SS_CACHED_LIGHTS];
    float* importance = info->light_count <= VRC_SS_CACHED_LIGHTS ? cached : 0;
    float total = vrc_ss_total_importance(&s, x, sigma, importance);
    const int n = vrc_ss_sample_count(&s, x, samples);
    for (int k = 0; k < n && total > 0.0f; ++k) {
      vrc_ss_choice ch;
      if (!vrc_ss_choose(&s, x, sigma, total, i, k, n, seed, 0, importance, &ch)) continue;
      __global const vrc_light* l = ch.light;
      float pdf = ch.pdf;

      float3 wi;
      float r;
      vrc_dual f;
      int infinite = l->type == VRC_LIGHT_DIRECTIONAL || l->type == VRC_LIGHT_CONSTANT, area_light = l->type == VRC_LIGHT_AREA;
      if (infinite) {
        wi = l->type == VRC_LIGHT_CONSTANT ? ch.y : -vrc_f3(l->direction);
        r = INFINITY;
        f = vrc_phase_term(q.omega, wi, 1.0f, q.g, q.isotropic, 1, q.eye_distance);
      } else {
        float3 y;
        vrc_dual profile;
        y = ch.y;
        float3 v = y - x;
        r = fmax(length(v), info->ray_epsilon);
        wi = v / r;
        if (area_light) {
          __global const vrc_triangle* tri = &tris[l->triangle];
          profile = vrc_area_cosine_term(vrc_triangle_normal(tri), wi, r);
        } else {
          profile = vrc_emission_profile_term(l->type, vrc_f3(l->direction), wi, r, l->cutoff, l->beam, l->inv_transition);
        }
        if (profile.v <= 0.0f) continue;
        f = vrc_dual_mul(vrc_dual_mul(vrc_phase_term(q.omega, wi, r, q.g, q.isotropic, 0, q.eye_distance), vrc_inv_r2_term(wi, r)),
                         profile);
      }
      float3 tau, dtau[3];
      float short_by = area_light ? vrc_leave_tmin(&tris[l->triangle], wi)
                                  : vrc_point_light_clearance(x, vrc_f3(l->position), r);
      if (!vrc_optical_depth(&s, x, wi, r, infinite, short_by, medium, &tau, dtau)) continue;
      vrc_ss_accumulate(&acc, f, tau, dtau, vrc_f3(l->intensity), 1.0f / (pdf * (float)n), wi, r, !infinite);
    }
  }
  vrc_ss_accum_store(&acc, i, out_value, out_gradient, out_metric);
}

/* Whether light arrives at p over the connection of choice ch: the light's emission profile (spot
 * cone, cosine lobe, one-sided area light) is non-zero toward p and no surface is in the way. The
 * gradient sees neither of these switch off, so the probes compare them. */
VRC_FN int vrc_ss_lit(const vrc_scene* s, float3 p, const vrc_ss_choice* ch, int medium) {
  __global const vrc_light* l = ch->light;
  float3 tau, dtau[3];
  if (l->type == VRC_LIGHT_DIRECTIONAL || l->type == VRC_LIGHT_CONSTANT)
    return vrc_optical_depth(s, p, l->type == VRC_LIGHT_CONSTANT ? ch->y : -vrc_f3(l->direction), INFINITY, 1, 0.0f,
                             medium, &tau, dtau);
  float3 v = ch->y - p;
  float r = fmax(length(v), s->info->ray_epsilon);
  float3 wi = v / r;
  if (l->type == VRC_LIGHT_AREA) {
    if (dot(vrc_triangle_normal(&s->tris[l->triangle]), wi) >= 0.0f) return 0;
  } else if (vrc_max3(vrc_point_light_intensity(l, -wi)) <= 0.0f) {
    return 0;
  }
  float short_by = l->type == VRC_LIGHT_AREA ? vrc_leave_tmin(&s->tris[l->triangle], wi)
                                              : vrc_point_light_clearance(p, vrc_f3(l->position), r);
  return vrc_optical_depth(s, p, wi, r, 0, short_by, medium, &tau, dtau);
}

/* Distance from x to where light l's emission switches on or off or has a kink: the spot's cutoff and
 * beam cones, the cosine light's plane, an area light's plane (one-sided); infinite for point and
 * directional lights. Exact, where probes are not: a far, thin spot cone slips between probes. */
VRC_FN float vrc_emission_support_distance(const vrc_scene* s, __global const vrc_light* l, float3 x) {
  if (l->type == VRC_LIGHT_POINT || l->type == VRC_LIGHT_DIRECTIONAL || l->type == VRC_LIGHT_CONSTANT) return INFINITY;
  if (l->type == VRC_LIGHT_AREA) {
    __global const vrc_triangle* tri = &s->tris[l->triangle];
    return fabs(dot(x - vrc_f3(tri->v0), vrc_triangle_normal(tri)));
  }
  float3 v = x - vrc_f3(l->position);
  float3 axis = vrc_f3(l->direction);
  if (l->type == VRC_LIGHT_COSINE) return fabs(dot(v, axis));
  float r = length(v);
  if (r <= 0.0f) return 0.0f;
  float theta = atan2(length(cross(axis, v)), dot(v, axis)); /* exact at small angles, unlike acos */
  float beam = l->beam;
  /* Distance to a cone of half-angle a about the axis: r sin|theta - a| while |theta - a| < 90 deg. */
  float d_cut = fabs(theta - l->cutoff) < 1.5707963f ? r * sin(fabs(theta - l->cutoff)) : r;
  float d_beam = fabs(theta - beam) < 1.5707963f ? r * sin(fabs(theta - beam)) : r;
  return fmin(d_cut, d_beam);
}

/* The gradient holds visibility constant, so a record must not reach across a shadow boundary (or
 * the edge of a spot cone).
 * For each record (point i, radius radii[i]) this probes points around x (below): where one sees
 * any of the record's first (up to 32) light connections lit differently from x (vrc_ss_lit:
 * shadows, spot cones, one-sided emitters), R shrinks below that distance, at most by 2^halvings. Uses the same connections (same seed, same point index) as vrc_single_scatter.
 * A probe stops just before the first surface or medium boundary on its way: beyond a boundary
 * the record serves no query (records serve their own medium only), and what lies behind a surface
 * is not the record's to serve — flags[i] = 1 then tells the cache to check that a query sees the
 * record's centre before using it. Before probing, R is cut to the distance to every light's
 * emission boundary (vrc_emission_support_distance). */
VRC_KERNEL void vrc_visibility_radius(VRC_SCENE_PARAMS,
                                    __global const float4* points, __global float* radii, __global int* flags,
                                    int count, int samples, uint seed, int halvings) {
  int i = get_global_id(0);
  if (i >= count) return;
  vrc_scene s = vrc_scene_make(VRC_SCENE_ARGS);
  float3 x = points[i].xyz;
  flags[i] = 0;
  int medium = vrc_locate_medium(&s, x);
  if (medium < 0 || info->light_count == 0) return;
  float sigma = vrc_mean3(vrc_sigma_t_at(&s, medium, x));
  /* Where no light reaches x (outside every spot cone, behind one-sided emitters) the estimate had
   * no connections; probe connections to every light alike there, or a cone edge would go unseen. */
  float cached[VRC_SS_CACHED_LIGHTS];
  float* importance = info->light_count <= VRC_SS_CACHED_LIGHTS ? cached : 0;
  float total = vrc_ss_total_importance(&s, x, sigma, importance);
  const int uniform = total <= 0.0f;
  if (uniform) total = (float)info->light_count;
  const float eps = info->ray_epsilon;
  const int samples_x = vrc_ss_sample_count(&s, x, samples), n = min(samples_x, 32);
  vrc_ss_choice ch[32];
  uint valid = 0, visible = 0;
  for (int k = 0; k < n; ++k) {
    if (!vrc_ss_choose(&s, x, sigma, total, i, k, samples_x, seed, uniform, importance, &ch[k])) continue;
    /* Connections to one point-like or directional light are all the same ray: probe it once. */
    int repeat = 0;
    for (int j = 0; j < k && ch[k].light->type != VRC_LIGHT_AREA && ch[k].light->type != VRC_LIGHT_CONSTANT; ++j)
      repeat |= ((valid >> j) & 1u) && ch[j].light == ch[k].light;
    if (repeat) continue;
    valid |= 1u << k;
    if (vrc_ss_lit(&s, x, &ch[k], medium)) visible |= 1u << k;
  }
  /* Probes at every scale R, R/2, ..., R/2^(halvings-1) along 14 directions (axes and diagonals):
   * the radius becomes half the smallest distance at which a probe disagrees with x, so a thin
   * shadow or cone crossing the ball is caught even when the outer probes agree. */
  float R0 = radii[i];
  for (int j = 0; j < info->light_count; ++j) R0 = fmin(R0, vrc_emission_support_distance(&s, &lights[j], x));
  float R = R0;
  for (int level = 0; level < halvings; ++level) {
    float d = R0 * pown(0.5f, level);
    int consistent = 1;
    for (int a = 0; a < 14 && consistent; ++a) {
      float3 e;
      if (a < 6) {
        e = (float3)(a == 0 ? 1.0f : (a == 1 ? -1.0f : 0.0f), a == 2 ? 1.0f : (a == 3 ? -1.0f : 0.0f),
                     a == 4 ? 1.0f : (a == 5 ? -1.0f : 0.0f));
      } else {
        int b = a - 6;
        e = (float3)((b & 1) ? 0.57735027f : -0.57735027f, (b & 2) ? 0.57735027f : -0.57735027f,
                     (b & 4) ? 0.57735027f : -0.57735027f);
      }
      int surface = 0;
      float reach = vrc_free_distance(&s, x, e, d, &surface);
      if (reach < d) {
        flags[i] |= surface;
        reach = fmax(reach - 2.0f * eps, 0.0f);
      }
      float3 p = x + reach * e;
      for (int k = 0; k < n; ++k) {
        if (!(valid & (1u << k))) continue;
        int vis = vrc_ss_lit(&s, p, &ch[k], medium);
        if (vis != ((visible >> k) & 1u)) {
          consistent = 0;
          break;
        }
      }
    }
    if (!consistent) R = 0.5f * d;
  }
  radii[i] = R;
}
