/* Henyey-Greenstein phase function, host and device. Directions are propagation directions:
 * cos_theta = dot(incoming travel direction, outgoing travel direction), so g > 0 scatters forward. */
#ifndef VRC_SHARED_PHASE_H
#define VRC_SHARED_PHASE_H
#include "shared/common.h"
#include "shared/real.h"

/* Below this |g| the medium is treated as isotropic (the HG sampling formula divides by g). */
#define VRC_HG_ISOTROPIC_EPS 1e-4f

VRC_FN vrc_real vrc_hg_eval(vrc_real cos_theta, vrc_real g) {
  vrc_real denom = 1 + g * g - 2 * g * cos_theta;
  return (vrc_real)VRC_INV_4PI * (1 - g * g) / (denom * sqrt(denom));
}

/* d p / d cos_theta, for the gradient of the phase term. */
VRC_FN vrc_real vrc_hg_dcos(vrc_real cos_theta, vrc_real g) {
  vrc_real denom = 1 + g * g - 2 * g * cos_theta;
  return (vrc_real)VRC_INV_4PI * 3 * g * (1 - g * g) / (denom * denom * sqrt(denom));
}

/* d^2 p / d cos_theta^2, for the Hessian of the phase term. */
VRC_FN vrc_real vrc_hg_d2cos(vrc_real cos_theta, vrc_real g) {
  vrc_real denom = 1 + g * g - 2 * g * cos_theta;
  return (vrc_real)VRC_INV_4PI * 15 * g * g * (1 - g * g) / (denom * denom * denom * sqrt(denom));
}

/* Whether HG with asymmetry g is treated as the isotropic phase function (a constant 1/4pi): the
 * one test for every kernel and host caller, so the radiance cache's gather (which reads only
 * isotropic media, lib/render/camera_pass.cpp) and the path tracer's matching cut agree. */
VRC_FN int vrc_hg_is_isotropic(vrc_real g) { return fabs(g) < VRC_HG_ISOTROPIC_EPS; }

/* cos_theta of a direction sampled with density vrc_hg_eval (inversion of the HG CDF). */
VRC_FN vrc_real vrc_hg_sample_cos(vrc_real u, vrc_real g) {
  if (vrc_hg_is_isotropic(g)) return 1 - 2 * u;
  vrc_real s = (1 - g * g) / (1 - g + 2 * g * u);
  vrc_real c = (1 + g * g - s * s) / (2 * g);
  return fmin((vrc_real)1, fmax((vrc_real)-1, c));
}

#endif
