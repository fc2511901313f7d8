/* The one random number generator of vrc (host and device): PCG32 (O'Neill 2014, XSH-RR output)
 * seeded by hashing (pixel or point index, sample index, user seed) with SplitMix64, so every sample
 * has its own independent stream and results do not depend on how work is split into launches. */
#ifndef VRC_SHARED_RNG_H
#define VRC_SHARED_RNG_H
#include "shared/common.h"

typedef struct {
  vrc_ulong state;
} vrc_rng;

VRC_FN vrc_ulong vrc_splitmix64(vrc_ulong x) {
  x += 0x9E3779B97F4A7C15UL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9UL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBUL;
  return x ^ (x >> 31);
}

VRC_FN vrc_rng vrc_rng_seed(vrc_ulong index, vrc_ulong sample, vrc_ulong seed) {
  vrc_rng r;
  r.state = vrc_splitmix64(vrc_splitmix64(vrc_splitmix64(seed) ^ index) ^ (sample * 0xD1B54A32D192ED03UL));
  return r;
}

VRC_FN unsigned int vrc_rng_next(vrc_rng* r) {
  vrc_ulong old = r->state;
  r->state = old * 6364136223846793005UL + 1442695040888963407UL;
  unsigned int xorshifted = (unsigned int)(((old >> 18u) ^ old) >> 27u);
  unsigned int rot = (unsigned int)(old >> 59u);
  return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
}

/* Uniform in [0, 1): 24 random bits, exactly representable in float. */
VRC_FN float vrc_rng_float(vrc_rng* r) { return (float)(vrc_rng_next(r) >> 8) * (1.0f / 16777216.0f); }

#endif
