/* Stratified sample sequences over a fixed number n of samples per point (host and device):
 * dimension 0 is stratified by (k + xi) / n; 2D dimensions are Latin hypercubes whose two
 * coordinates are decorrelated by pseudo-random permutations of the strata. */
#ifndef VRC_SHARED_STRATIFY_H
#define VRC_SHARED_STRATIFY_H
#include "shared/rng.h"

/* A pseudo-random permutation of [0, n): i -> its image, bijective for every n (cycle-walking over
 * the next power of two with an invertible integer hash seeded by `key`). */
VRC_FN unsigned int vrc_permute(unsigned int i, unsigned int n, unsigned int key) {
  if (n <= 1) return 0;
  unsigned int mask = n - 1;
  mask |= mask >> 1;
  mask |= mask >> 2;
  mask |= mask >> 4;
  mask |= mask >> 8;
  mask |= mask >> 16;
  do {
    /* Each step is invertible modulo 2^k: xor with key, odd multiply, xorshift within the mask. */
    i ^= key & mask;
    i = (i * 0x9E3779B1u) & mask;
    i ^= (i & mask) >> 3;
    i = (i * 0x85EBCA6Bu + (key >> 7)) & mask;
    i ^= (i & mask) >> 5;
  } while (i >= n);
  return i;
}

/* Sample k of n in stratum order for dimension `dim`, jittered with rng. */
VRC_FN float vrc_stratified(unsigned int k, unsigned int n, unsigned int key, unsigned int dim, vrc_rng* rng) {
  unsigned int stratum = dim == 0 ? k : vrc_permute(k, n, key * 0x27D4EB2Du + dim * 0x165667B1u);
  float u = ((float)stratum + vrc_rng_float(rng)) / (float)n;
  return u < 1.0f ? u : 0.99999994f;
}

#endif
