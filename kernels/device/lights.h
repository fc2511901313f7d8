/* Light selection, light sampling and emission for every light kind. */
#ifndef VRC_DEVICE_LIGHTS_H
#define VRC_DEVICE_LIGHTS_H
#include "device/sampling.h"
#include "device/bvh.h"
#include "device/path.h"
#include "shared/light_terms.h"

/* Light index with probability pmf, in proportion to power (binary search over the cumulative pmf);
 * the estimators choose through vrc_light_choose (device/light_choice.h). */
VRC_FN int vrc_pick_light(const vrc_scene* s, float u, float* pmf) {
  int lo = 0, hi = s->info->light_count - 1;
  while (lo < hi) {
    int mid = (lo + hi) / 2;
    if (s->lights[mid].cdf <= u) lo = mid + 1; else hi = mid;
  }
  *pmf = s->lights[lo].pmf;
  return lo;
}

VRC_FN bool vrc_light_is_point_like(int type) {
  return type == VRC_LIGHT_POINT || type == VRC_LIGHT_COSINE || type == VRC_LIGHT_SPOT;
}

/* Radiant intensity of a point-like light toward unit direction w (pointing away from the light). */
VRC_FN float3 vrc_point_light_intensity(__global const vrc_light* l, float3 w) {
  if (l->type == VRC_LIGHT_POINT) return vrc_f3(l->intensity);
  float3 axis = vrc_f3(l->direction);
  float c = dot(axis, w);
  float profile = l->type == VRC_LIGHT_COSINE
                      ? fmax(0.0f, c)
                      : vrc_spot_profile(c, length(cross(axis, w)), l->cutoff, l->beam, l->inv_transition);
  return vrc_f3(l->intensity) * profile;
}

/* |v|, the distance from x to a light point y = x + v, clamped below at the float32 resolution of
 * the two points (one ulp of their coordinates; nothing finer is resolved) and at 1e-18 (where r^2
 * would underflow), so that 1/r^2 stays finite. Not a scene-scale bound: a light 1e-6 m from a
 * surface point is 1e-6 m from it. */
VRC_FN float vrc_light_distance(float3 v, float3 x, float3 y) {
  return fmax(length(v), fmax(VRC_ULP * fmax(vrc_mag3(x), vrc_mag3(y)), 1e-18f));
}

/* How far short of a point-like light at y a shadow ray from x stops: VRC_POINT_LIGHT_CLEARANCE
 * ulps of the two points' coordinates (2.4e-4 m at 1 m from the origin), at most half the way. A
 * light on a surface (or within rounding of it) then lights both sides of that surface fully; were
 * the ray to end exactly at y, the rounding of each ray's hit on the surface through y would decide
 * whether it was blocked (an undefined 0.83 of Mitsuba's answer). The cost: an occluder closer to
 * the light than the clearance does not shadow it (docs/robustness.md). */
#define VRC_POINT_LIGHT_CLEARANCE 4096.0f
VRC_FN float vrc_point_light_clearance(float3 x, float3 y, float r) {
  return fmin(VRC_POINT_LIGHT_CLEARANCE * VRC_ULP * fmax(vrc_mag3(x), vrc_mag3(y)), 0.5f * r);
}

/* ---- The constant environment (VRC_LIGHT_CONSTANT): its sampling and its escapes. Besides these,
 * only its case in vrc_sample_light and vrc_shadow_length below, its photons (pm.cl) and its
 * differentiated connections (ss.cl, nee.h vrc_medium_nee_gradient) know it. ---- */

/* Sampled uniformly over the sphere of directions: one technique for surfaces and media alike
 * (cosine sampling would suit surfaces only; the MIS against BSDF and phase sampling recovers it). */
#define VRC_ENVIRONMENT_PDF VRC_INV_4PI

/* The radiance a ray that leaves the scene picks up from the scene's environment (info->environment
 * >= 0), MIS-weighted (balance heuristic) against NEE's choice of it, with probability pmf (by the
 * light sampler the NEE used), when the direction was sampled with solid-angle density prev_pdf
 * (0: the first ray, no NEE competed). */
VRC_FN float3 vrc_environment_escape(const vrc_scene* s, float prev_pdf, float pmf) {
  __global const vrc_light* l = &s->lights[s->info->environment];
  float w = prev_pdf > 0.0f ? vrc_balance(prev_pdf, pmf * VRC_ENVIRONMENT_PDF) : 1.0f;
  return vrc_f3(l->intensity) * w;
}

typedef struct {
  float3 wi;    /* unit direction from the shading point toward the light */
  float dist;   /* distance to the light sample (INFINITY: directional, environment) */
  float3 L;     /* incident radiance divided by the solid-angle pdf (delta lights: intensity / r^2) */
  float pdf;    /* solid-angle pdf of the sample, 0 for delta lights (no MIS) */
} vrc_light_sample;

/* Samples light l as seen from x. L is 0 when the light does not face x. */
VRC_FN vrc_light_sample vrc_sample_light(const vrc_scene* s, __global const vrc_light* l, float3 x, float u1,
                                         float u2) {
  vrc_light_sample ls;
  ls.pdf = 0.0f;
  if (l->type == VRC_LIGHT_DIRECTIONAL) {
    ls.wi = -vrc_f3(l->direction);
    ls.dist = INFINITY;
    ls.L = vrc_f3(l->intensity);
    return ls;
  }
  if (l->type == VRC_LIGHT_CONSTANT) {
    ls.wi = vrc_sample_uniform_sphere(u1, u2);
    ls.dist = INFINITY;
    ls.pdf = VRC_ENVIRONMENT_PDF;
    ls.L = vrc_f3(l->intensity) * (1.0f / VRC_ENVIRONMENT_PDF);
    return ls;
  }
  if (l->type == VRC_LIGHT_AREA) {
    __global const vrc_triangle* tri = &s->tris[l->triangle];
    float3 e1 = vrc_f3(tri->e1), e2 = vrc_f3(tri->e2);
    float3 y = vrc_sample_triangle(u1, u2, vrc_f3(tri->v0), e1, e2);
    float3 n = cross(e1, e2);
    float area = 0.5f * length(n);
    n = normalize(n);
    float3 v = y - x;
    float r = vrc_light_distance(v, x, y);
    ls.wi = v / r;
    ls.dist = r;
    float cos_l = -dot(n, ls.wi);
    if (cos_l <= 0.0f) {
      ls.L = (float3)(0.0f);
      return ls;
    }
    ls.pdf = r * r / (area * cos_l);
    ls.L = vrc_f3(l->intensity) / ls.pdf;
    return ls;
  }
  float3 v = vrc_f3(l->position) - x;
  float r = vrc_light_distance(v, x, vrc_f3(l->position));
  ls.wi = v / r;
  ls.dist = r;
  ls.L = vrc_point_light_intensity(l, -ls.wi) / (r * r);
  return ls;
}

/* Solid-angle pdf with which NEE would have chosen the point hit on area-light triangle `tri`
 * at distance t along a ray with direction d, its light chosen with probability pmf (used for MIS
 * of BSDF/phase-sampled hits). */
VRC_FN float vrc_area_light_pdf(__global const vrc_triangle* tri, float pmf, float3 d, float t) {
  float3 n = cross(vrc_f3(tri->e1), vrc_f3(tri->e2));
  float area2 = length(n);
  float cos_l = fabs(dot(n, d)) / area2;
  return pmf * t * t / (0.5f * area2 * cos_l);
}

/* Length of the shadow ray of light sample ls taken at x: short of an area light's own plane by that
 * plane's rounding (vrc_leave_tmin), short of a point-like light by its clearance; infinite for a
 * directional light and the environment. */
VRC_FN float vrc_shadow_length(const vrc_scene* s, __global const vrc_light* l, const vrc_light_sample* ls, float3 x) {
  if (l->type == VRC_LIGHT_DIRECTIONAL || l->type == VRC_LIGHT_CONSTANT) return ls->dist;
  if (l->type == VRC_LIGHT_AREA) return ls->dist - vrc_leave_tmin(&s->tris[l->triangle], ls->wi);
  return ls->dist - vrc_point_light_clearance(x, vrc_f3(l->position), ls->dist);
}

#endif
