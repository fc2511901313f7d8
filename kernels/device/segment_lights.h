/* Single scattering from one light over a whole medium segment [0, tmax] of a ray o + t d, by the
 * path tracer's estimators: for point-like lights the distance-sampled point and an equiangular point
 * (Kulla & Fajardo 2012) combined by the balance heuristic; for area lights a truncated-exponential
 * distance and an equiangular one about the triangle's centroid. The walker uses them on every
 * segment it crosses (device/walk.h), and on the segments whose in-scattering the radiance cache
 * does not hold (direct_lights). */
#ifndef VRC_DEVICE_SEGMENT_LIGHTS_H
#define VRC_DEVICE_SEGMENT_LIGHTS_H
#include "shared/phase.h"
#include "device/math.h"
#include "device/sampling.h"
#include "device/medium.h"
#include "device/lights.h"

/* Contribution to the segment integral at distance t from point-like light l (before 1/pdf):
 * Tr(o -> x) sigma_s(x) p(d, wi) I(-wi) / r^2 Tr(x -> light). */
VRC_FN float3 vrc_segment_light(const vrc_scene* s, float3 o, float3 d, float t, __global const vrc_light* l,
                                int medium, float3 tr_t, float g, vrc_rng* rng) {
  float3 x = o + t * d;
  float3 sigma_s = vrc_sigma_s_at(s, medium, x);
  float3 y = vrc_f3(l->position);
  float3 v = y - x;
  float r = vrc_light_distance(v, x, y);
  float3 wi = v / r;
  float3 I = vrc_point_light_intensity(l, -wi);
  if (vrc_max3(I) <= 0.0f) return (float3)(0.0f);
  float3 tr_light = vrc_transmittance(s, x, wi, r - vrc_point_light_clearance(x, y, r), medium, (int)(l - s->lights), rng);
  return tr_t * sigma_s * vrc_hg_eval(dot(d, wi), g) * I / (r * r) * tr_light;
}

/* Single scattering from point-like light l over the medium segment [0, tmax] of o + t d, before
 * 1/pmf: the distance-sampled point (at ta when `scatter`, with its transmittance tr_a and pdf_a)
 * and an equiangular point, combined by the balance heuristic. */
VRC_FN float3 vrc_point_light_segment(const vrc_scene* s, float3 o, float3 d, float tmax, __global const vrc_light* l,
                                      int medium, float g, int scatter, float ta, float3 tr_a, float pdf_a, float ul,
                                      vrc_rng* rng) {
  float3 y = vrc_f3(l->position);
  vrc_equiangular e = vrc_equiangular_setup(o, d, y, tmax);
  float3 sum = (float3)(0.0f);
  if (scatter) {
    float3 f = vrc_segment_light(s, o, d, ta, l, medium, tr_a, g, rng);
    sum += f / (pdf_a + vrc_equiangular_pdf(&e, ta));
  }
  float tb = vrc_equiangular_sample(&e, ul);
  if (tb >= 0.0f && tb <= tmax) {
    float3 tr_b = vrc_tr_segment(s, medium, o, d, 0.0f, tb, rng);
    float3 f = vrc_segment_light(s, o, d, tb, l, medium, tr_b, g, rng);
    sum += f / (vrc_flight_pdf(s, medium, o, d, tb, tr_b) + vrc_equiangular_pdf(&e, tb));
  }
  return sum;
}

/* Density on [0, tmax] of the distance sampled by vrc_sample_segment: one channel's exponential
 * truncated to the segment, averaged over the three channel choices. */
VRC_FN float vrc_segment_pdf(float3 sigma_t, float tmax, float t) {
  float sum = 0.0f;
  for (int c = 0; c < 3; ++c) {
    float sc = vrc_channel(sigma_t, c);
    float mass = -expm1(-sc * tmax); /* 1 - e^(-sigma tmax) */
    sum += mass > 1e-6f ? sc * exp(-sc * t) / mass : 1.0f / tmax;
  }
  return sum / 3.0f;
}

/* A distance in [0, tmax] with the density of vrc_segment_pdf. */
VRC_FN float vrc_sample_segment(float3 sigma_t, float tmax, float u_channel, float u) {
  float sc = vrc_channel(sigma_t, min((int)(u_channel * 3.0f), 2));
  float mass = -expm1(-sc * tmax);
  if (mass <= 1e-6f) return u * tmax;
  return fmin(-log1p(-u * mass) / sc, tmax);
}

/* Single scattering from an area or directional light l over the medium segment [0, tmax] of
 * o + t d, before 1/pmf: a distance from the truncated exponential of the segment and, for area
 * lights, one from equiangular sampling about the triangle's centroid (balance heuristic), each
 * connected to a point sampled on the light (u1, u2). */
VRC_FN float3 vrc_extended_light_segment(const vrc_scene* s, float3 o, float3 d, float tmax,
                                         __global const vrc_light* l, int medium, float3 sigma_t, float g,
                                         float u_channel, float ut, float ue, float u1, float u2, vrc_rng* rng) {
  const int area = l->type == VRC_LIGHT_AREA;
  vrc_equiangular e;
  if (area) {
    __global const vrc_triangle* tri = &s->tris[l->triangle];
    float3 centroid = vrc_f3(tri->v0) + (vrc_f3(tri->e1) + vrc_f3(tri->e2)) * (1.0f / 3.0f);
    e = vrc_equiangular_setup(o, d, centroid, tmax);
  }
  float3 sum = (float3)(0.0f);
  for (int technique = 0; technique < 1 + area; ++technique) {
    float t = technique == 0 ? vrc_sample_segment(sigma_t, tmax, u_channel, ut) : vrc_equiangular_sample(&e, ue);
    if (!(t >= 0.0f && t <= tmax)) continue;
    float pdf = vrc_segment_pdf(sigma_t, tmax, t) + (area ? vrc_equiangular_pdf(&e, t) : 0.0f);
    float3 x = o + t * d;
    vrc_light_sample ls = vrc_sample_light(s, l, x, u1, u2);
    if (vrc_max3(ls.L) <= 0.0f || !(pdf > 0.0f)) continue;
    /* The connection stops short of the light's own plane by its rounding (as pt's NEE does). */
    float dist = vrc_shadow_length(s, l, &ls, x);
    float3 tr_l = vrc_transmittance(s, x, ls.wi, dist, medium, (int)(l - s->lights), rng);
    sum += vrc_tr_segment(s, medium, o, d, 0.0f, t, rng) * vrc_sigma_s_at(s, medium, x) * vrc_hg_eval(dot(d, ls.wi), g) *
           ls.L * tr_l / pdf;
  }
  return sum;
}

#endif
