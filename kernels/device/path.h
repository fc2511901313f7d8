/* Pieces of the volumetric path tracer shared by the path-traced integrators: pt.cl (the reference)
 * and ms.cl (multiple scattering at cache points). */
#ifndef VRC_DEVICE_PATH_H
#define VRC_DEVICE_PATH_H
#include "shared/rng.h"
#include "device/math.h"

VRC_FN float vrc_balance(float a, float b) { return a / (a + b); }

/* From rr_depth interactions on, a path survives with probability min(max(beta), 0.95) and is
 * reweighted by its inverse; false: the path ends. */
VRC_FN bool vrc_russian_roulette(float3* beta, int depth, int rr_depth, vrc_rng* rng) {
  if (depth < rr_depth) return true;
  float q = fmin(vrc_max3(*beta), 0.95f);
  if (vrc_rng_float(rng) >= q) return false;
  *beta /= q;
  return true;
}

/* Density of free-flight sampling at distance t, averaged over the three channel choices. */
VRC_FN float vrc_distance_pdf(float3 sigma_t, float3 tr) { return vrc_mean3(sigma_t * tr); }

#endif
