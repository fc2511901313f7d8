/* Henyey-Greenstein phase function, host and device. Directions are propagation directions:
 * cos_theta = dot(incoming travel direction, outgoing travel direction), so g > 0 scatters forward. */
#ifndef VRC_SHARED_PHASE_H
#define VRC_SHARED_PHASE_H
#include "shared/common.h"

/* Below this |g| the medium is treated as isotropic (the HG sampling formula divides by g). */
#define VRC_HG_ISOTROPIC_EPS 1e-4f

VRC_FN float vrc_hg_eval(float cos_theta, float g) {
  float denom = 1.0f + g * g - 2.0f * g * cos_theta;
  return VRC_INV_4PI * (1.0f - g * g) / (denom * sqrt(denom));
}

/* d p / d cos_theta, for gradients of single scattering (issue: single scattering). */
VRC_FN float vrc_hg_dcos(float cos_theta, float g) {
  float denom = 1.0f + g * g - 2.0f * g * cos_theta;
  return VRC_INV_4PI * 3.0f * g * (1.0f - g * g) / (denom * denom * sqrt(denom));
}

/* cos_theta of a direction sampled with density vrc_hg_eval (inversion of the HG CDF). */
VRC_FN float vrc_hg_sample_cos(float u, float g) {
  if (fabs(g) < VRC_HG_ISOTROPIC_EPS) return 1.0f - 2.0f * u;
  float s = (1.0f - g * g) / (1.0f - g + 2.0f * g * u);
  float c = (1.0f + g * g - s * s) / (2.0f * g);
  return fmin(1.0f, fmax(-1.0f, c));
}

#endif
