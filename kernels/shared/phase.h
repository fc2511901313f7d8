/* Henyey-Greenstein phase function, host and device. Directions are propagation directions:
 * cos_theta = dot(incoming travel direction, outgoing travel direction), so g > 0 scatters forward. */
#ifndef VRC_SHARED_PHASE_H
#define VRC_SHARED_PHASE_H
#include "shared/common.h"
#include "shared/real.h"

/* Below this |g| the medium is treated as isotropic (the HG sampling formula divides by g). */
#define VRC_HG_ISOTROPIC_EPS 1e-4f

/* 1 + g^2 - 2 g cos_theta, written as (1 - g)^2 + 2 g (1 - cos_theta): the same number, but without
 * the cancellation of 1 + g^2 against 2 g cos_theta, which in float32 leaves nothing (or a negative
 * rounding error: NaN) of the peak's denominator for |g| -> 1 (g = 0.999999: (1 - g)^2 = 1e-12). */
VRC_FN vrc_real vrc_hg_denominator(vrc_real cos_theta, vrc_real g) {
  vrc_real a = 1 - g;
  return fmax(a * a + 2 * g * (1 - cos_theta), (vrc_real)0);
}

VRC_FN vrc_real vrc_hg_eval(vrc_real cos_theta, vrc_real g) {
  vrc_real denom = vrc_hg_denominator(cos_theta, g);
  /* 1 - g^2 as (1 - g)(1 + g): exact where 1 - g is (Sterbenz), unlike 1 - g*g. */
  return (vrc_real)VRC_INV_4PI * ((1 - g) * (1 + g)) / (denom * sqrt(denom));
}

/* d p / d cos_theta, for the gradient of the phase term. */
VRC_FN vrc_real vrc_hg_dcos(vrc_real cos_theta, vrc_real g) {
  vrc_real denom = vrc_hg_denominator(cos_theta, g);
  return (vrc_real)VRC_INV_4PI * 3 * g * ((1 - g) * (1 + g)) / (denom * denom * sqrt(denom));
}

/* d^2 p / d cos_theta^2, for the Hessian of the phase term. */
VRC_FN vrc_real vrc_hg_d2cos(vrc_real cos_theta, vrc_real g) {
  vrc_real denom = vrc_hg_denominator(cos_theta, g);
  return (vrc_real)VRC_INV_4PI * 15 * g * g * ((1 - g) * (1 + g)) / (denom * denom * denom * sqrt(denom));
}

/* Whether HG with asymmetry g is treated as the isotropic phase function (a constant 1/4pi): the
 * one test for every kernel and host caller, so the radiance cache's gather (which reads only
 * isotropic media, lib/render/camera_pass.cpp) and the path tracer's matching cut agree. */
VRC_FN int vrc_hg_is_isotropic(vrc_real g) { return fabs(g) < VRC_HG_ISOTROPIC_EPS; }

/* cos_theta of a direction sampled with density vrc_hg_eval (inversion of the HG CDF). */
VRC_FN vrc_real vrc_hg_sample_cos(vrc_real u, vrc_real g) {
  if (vrc_hg_is_isotropic(g)) return 1 - 2 * u;
  vrc_real a = 1 - g;
  vrc_real s = (a * (1 + g)) / (a + 2 * g * u);
  /* (1 + g^2 - s^2) / (2 g) = 1 + (a^2 - s^2) / (2 g) = 1 + (a - s)(a + s) / (2 g): the small
   * difference is formed before the 1 is added. */
  vrc_real c = 1 + ((a - s) * (a + s)) / (2 * g);
  return fmin((vrc_real)1, fmax((vrc_real)-1, c));
}

#endif
