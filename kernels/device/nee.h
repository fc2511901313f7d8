/* Next-event estimation: a walk's vertex connected to a point sampled on one light, for the walker
 * (device/walk.h) and the surface-scattering kernel (ss_surfaces.cl). The value-only estimates are
 * added to the caller's sum *L times its weight (the walk's throughput), in one expression with the
 * weight multiplied in first: the float rounding (contractions into fused multiply-adds included)
 * is then the same wherever the estimate is used. */
#ifndef VRC_DEVICE_NEE_H
#define VRC_DEVICE_NEE_H
#include "shared/phase.h"
#include "shared/light_terms.h"
#include "device/math.h"
#include "device/sampling.h"
#include "device/medium.h"
#include "device/lights.h"
#include "device/path.h"

/* *L += weight * albedo / pi * cos_i * L_light * Tr / pmf at a diffuse surface point x of triangle tri, on the
 * side of the unit normal ns, toward light l (chosen with probability pmf; u1, u2: the point on an
 * area light). mis = 1: balance heuristic against cosine sampling of the same emitter (the walk
 * hits emitters too); 0: the single light-sampling estimate. The shadow ray leaves x itself past
 * the rounding of tri's plane (vrc_leave_tmin) and stops short of an area light's own plane. */
VRC_FN void vrc_diffuse_nee(const vrc_scene* s, __global const vrc_light* l, float pmf, float3 x,
                            __global const vrc_triangle* tri, float3 ns, float3 weight, float3 albedo, int medium,
                            float u1, float u2, int mis, float3* L, vrc_rng* rng) {
  vrc_light_sample ls = vrc_sample_light(s, l, x, u1, u2);
  float cos_i = dot(ns, ls.wi);
  if (!(cos_i > 0.0f) || !(vrc_max3(ls.L) > 0.0f)) return;
  float w = mis && ls.pdf > 0.0f ? vrc_balance(pmf * ls.pdf, cos_i * VRC_INV_PI) : 1.0f;
  float dist = vrc_shadow_length(s, l, &ls, x);
  float3 tr = vrc_transmittance_from(s, x, ls.wi, vrc_leave_tmin(tri, ls.wi), dist, medium, (int)(l - s->lights), rng);
  *L += weight * albedo * (VRC_INV_PI * cos_i) * ls.L * tr * (w / pmf);
}

/* *L += weight * p(d . wi) * L_light * Tr / pmf from a medium point x reached along d (phase asymmetry g)
 * toward an area or directional light l, MIS-weighted against phase sampling for area lights
 * (the walk hits them too). u1, u2: the point on the light. */
VRC_FN void vrc_medium_nee(const vrc_scene* s, __global const vrc_light* l, float pmf, float3 x, float3 d, float g,
                           float3 weight, int medium, float u1, float u2, float3* L, vrc_rng* rng) {
  vrc_light_sample ls = vrc_sample_light(s, l, x, u1, u2);
  if (!(vrc_max3(ls.L) > 0.0f)) return;
  float ph = vrc_hg_eval(dot(d, ls.wi), g);
  float w = ls.pdf > 0.0f ? vrc_balance(pmf * ls.pdf, ph) : 1.0f;
  float dist = vrc_shadow_length(s, l, &ls, x);
  float3 tr = vrc_transmittance(s, x, ls.wi, dist, medium, (int)(l - s->lights), rng);
  *L += weight * ph * ls.L * tr * (w / pmf);
}

/* NEE from a medium point p reached along d (phase asymmetry g) to light l chosen with probability
 * pmf, with its derivative with respect to p: returns the contribution (before any weight) and its
 * gradient per channel in grad[3]; 0 when the light does not reach p. u1, u2: the point on an area
 * light (uniform in area, so it stays put when p moves; the environment's direction). Area lights and
 * the environment are MIS-weighted against phase
 * sampling as in vrc_medium_nee; in terms of q = p(d . wi) cos' / r^2 and c = pmf / area, the
 * weighted contribution is Le Tr q / (c + q), differentiated by the chain rule. Tr = exp(-tau) with
 * vrc_optical_depth's gradient. Within the float32 resolution of the points the light distance is
 * clamped (vrc_light_distance): that connection's gradient is left out. */
VRC_FN float3 vrc_medium_nee_gradient(const vrc_scene* s, __global const vrc_light* l, float pmf, float3 p, float3 d,
                                      float g, int medium, float u1, float u2, float3* grad) {
  const int isotropic = vrc_hg_is_isotropic(g);
  grad[0] = grad[1] = grad[2] = (float3)(0.0f);
  float3 wi;
  float r;
  vrc_dual f;
  float scale = 1.0f / pmf;
  int clamped = 0;
  int environment = l->type == VRC_LIGHT_CONSTANT;
  int infinite = l->type == VRC_LIGHT_DIRECTIONAL || environment, area_light = l->type == VRC_LIGHT_AREA;
  if (environment) {
    /* A uniform direction (it stays put when p moves), MIS-weighted against phase sampling as the
     * walk's escapes are: Le Tr q / (c + q) with q = p(d . wi), c = pmf / (4 pi); only Tr varies. */
    wi = vrc_sample_uniform_sphere(u1, u2);
    r = INFINITY;
    f = vrc_phase_term(d, wi, 1.0f, g, isotropic, 1, 0.0f);
    float c = pmf * VRC_ENVIRONMENT_PDF, den = c + f.v;
    f = vrc_dual_chain(f, f.v / den, c / (den * den), -2.0f * c / (den * den * den));
    scale = 1.0f;
  } else if (infinite) {
    wi = -vrc_f3(l->direction);
    r = INFINITY;
    f = vrc_phase_term(d, wi, 1.0f, g, isotropic, 1, 0.0f);
  } else {
    float3 y = vrc_f3(l->position);
    __global const vrc_triangle* tri = area_light ? &s->tris[l->triangle] : 0;
    if (area_light) y = vrc_sample_triangle(u1, u2, vrc_f3(tri->v0), vrc_f3(tri->e1), vrc_f3(tri->e2));
    float3 v = y - p;
    float len = length(v);
    r = vrc_light_distance(v, p, y);
    clamped = len < r;
    wi = v / r;
    vrc_dual profile = area_light ? vrc_area_cosine_term(vrc_triangle_normal(tri), wi, r)
                                  : vrc_emission_profile_term(l->type, vrc_f3(l->direction), wi, r, l->cutoff,
                                                              l->beam, l->inv_transition);
    if (profile.v <= 0.0f) return (float3)(0.0f);
    f = vrc_dual_mul(vrc_dual_mul(vrc_phase_term(d, wi, r, g, isotropic, 0, 0.0f), vrc_inv_r2_term(wi, r)), profile);
    if (area_light) {
      float area = 0.5f * length(cross(vrc_f3(tri->e1), vrc_f3(tri->e2)));
      float c = pmf / area, den = c + f.v;
      f = vrc_dual_chain(f, f.v / den, c / (den * den), -2.0f * c / (den * den * den));
      scale = 1.0f;
    }
  }
  if (f.v <= 0.0f) return (float3)(0.0f);
  float3 tau, dtau[3];
  float short_by = area_light ? vrc_leave_tmin(&s->tris[l->triangle], wi)
                              : vrc_point_light_clearance(p, vrc_f3(l->position), r);
  if (!vrc_optical_depth(s, p, wi, r, infinite, short_by, medium, &tau, dtau)) return (float3)(0.0f);
  float3 tr_I = vrc_exp3(-tau) * vrc_f3(l->intensity) * scale;
  if (clamped) return f.v * tr_I;
  grad[0] = (f.g - f.v * dtau[0]) * tr_I.x;
  grad[1] = (f.g - f.v * dtau[1]) * tr_I.y;
  grad[2] = (f.g - f.v * dtau[2]) * tr_I.z;
  return f.v * tr_I;
}

#endif
