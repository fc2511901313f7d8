/* Pieces of the volumetric walkers shared by the path-traced integrators: pt.cl (the reference),
 * ms.cl (multiple scattering at cache points) and pm.cl (photon paths). */
#ifndef VRC_DEVICE_PATH_H
#define VRC_DEVICE_PATH_H
#include "shared/rng.h"
#include "device/math.h"
#include "device/medium.h"

/* A walk at x on an index-matched medium boundary (tri->medium >= 0): only the medium changes. The
 * walk goes on from x in the medium behind the boundary, past the rounding of its plane only (a
 * surface or boundary right behind it is still hit; a scene-scale tmin let a walk skip the boundary
 * it had just crossed). false: more than 4 VRC_MAX_CROSSINGS boundaries crossed since the walk's
 * last interaction (*crossings; a bound on a ray stuck between boundaries, not on the walk: a
 * dense-medium walk may cross its boundary any number of times), and the walk ends. */
VRC_FN bool vrc_cross_boundary(const vrc_scene* s, __global const vrc_triangle* tri, float3 x, float3 d, float3* o,
                               int* medium, float* tmin, int* crossings) {
  *medium = vrc_medium_after(s, tri, d);
  *o = x;
  *tmin = vrc_leave_tmin(tri, d);
  return ++*crossings <= 4 * VRC_MAX_CROSSINGS;
}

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
