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

/* Russian roulette on the throughput alone (the rule of pbrt-v4): from rr_depth interactions on, a
 * path whose largest throughput component q is below 1 survives with probability q and is
 * reweighted by 1 / q. A surviving path's largest component is then 1, so weights never grow: in a
 * medium of albedo a the walk goes on with probability a per scattering, as an analog walk would.
 * The capped rule above (q <= 0.95) multiplies a surviving path by a / 0.95 per event: for
 * a = 0.999 the hundreds of events a walk in a dense medium needs weigh ~1.05^n at probability
 * 0.95^n, which finite images almost never sample (light lost in practice, rare huge fireflies).
 * Walks end at the path's max_depth at the latest. */
VRC_FN bool vrc_russian_roulette_throughput(float3* beta, int depth, int rr_depth, vrc_rng* rng) {
  if (depth < rr_depth) return true;
  float q = vrc_max3(*beta);
  if (q >= 1.0f) return true;
  if (vrc_rng_float(rng) >= q) return false;
  *beta /= q;
  return true;
}

#endif
