/* Warping functions shared by every kernel integrator. Each returns a sample and its density. */
#ifndef VRC_DEVICE_SAMPLING_H
#define VRC_DEVICE_SAMPLING_H
#include "device/math.h"
#include "shared/phase.h"

/* Cosine-weighted hemisphere about n; pdf = cos / pi. */
VRC_FN float3 vrc_sample_cosine_hemisphere(float u1, float u2, float3 n) {
  float r = sqrt(u1);
  float phi = 2.0f * VRC_PI * u2;
  float3 h = (float3)(r * cos(phi), r * sin(phi), sqrt(fmax(0.0f, 1.0f - u1)));
  return vrc_from_local(h, n);
}

/* Uniform direction on the unit sphere; pdf = 1 / (4 pi). */
VRC_FN float3 vrc_sample_uniform_sphere(float u1, float u2) {
  float c = 1.0f - 2.0f * u1, sn = sqrt(fmax(0.0f, 1.0f - c * c)), phi = 2.0f * VRC_PI * u2;
  return (float3)(sn * cos(phi), sn * sin(phi), c);
}

/* Uniform point on a triangle (v0, v0+e1, v0+e2); pdf = 1 / area. */
VRC_FN float3 vrc_sample_triangle(float u1, float u2, float3 v0, float3 e1, float3 e2) {
  float su = sqrt(u1);
  float b1 = 1.0f - su, b2 = u2 * su;
  return v0 + b1 * e1 + b2 * e2;
}

/* Direction sampled from HG about the travel direction w (density vrc_hg_eval). */
VRC_FN float3 vrc_sample_hg(float u1, float u2, float3 w, float g) {
  float c = vrc_hg_sample_cos(u1, g);
  float s = sqrt(fmax(0.0f, 1.0f - c * c));
  float phi = 2.0f * VRC_PI * u2;
  return vrc_from_local((float3)(s * cos(phi), s * sin(phi), c), w);
}

/* Equiangular sampling (Kulla & Fajardo 2012) of t in [0, tmax] on the ray o + t d toward a point
 * light at p: density proportional to 1 / r(t)^2. h is clamped at the float32 resolution of the
 * points, so a ray through the light stays finite (any h_min > 0 keeps the pdf exact). */
typedef struct {
  float delta; /* t of the point closest to the light */
  float h;     /* its distance to the light */
  float theta_a, theta_b;
} vrc_equiangular;

VRC_FN vrc_equiangular vrc_equiangular_setup(float3 o, float3 d, float3 p, float tmax) {
  const float h_min = fmax(VRC_ULP * fmax(vrc_mag3(o), vrc_mag3(p)), 1e-18f);
  vrc_equiangular e;
  e.delta = dot(p - o, d);
  e.h = fmax(length(o + e.delta * d - p), h_min);
  e.theta_a = atan2(-e.delta, e.h);
  e.theta_b = atan2(tmax - e.delta, e.h);
  return e;
}

VRC_FN float vrc_equiangular_sample(const vrc_equiangular* e, float u) {
  float theta = e->theta_a + u * (e->theta_b - e->theta_a);
  return e->delta + e->h * tan(theta);
}

VRC_FN float vrc_equiangular_pdf(const vrc_equiangular* e, float t) {
  float x = t - e->delta;
  float dtheta = e->theta_b - e->theta_a;
  return dtheta > 0.0f ? e->h / (dtheta * (e->h * e->h + x * x)) : 0.0f;
}

#endif
