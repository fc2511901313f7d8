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

/* An integer hash with good avalanche (xorshift-multiply rounds). */
VRC_FN unsigned int vrc_hash32(unsigned int x) {
  x ^= x >> 16;
  x *= 0x7FEB352Du;
  x ^= x >> 15;
  x *= 0x846CA68Bu;
  x ^= x >> 16;
  return x;
}

/* Sample k of n for dimension `dim`, jittered with rng. Dimension 0 is in stratum order; every other
 * dimension permutes the strata with its own hashed key and then shifts them by a random cyclic
 * offset. The offset is what makes each sample's stratum uniform over keys (a permutation family
 * alone is too small for that: a 2D Latin hypercube built from it was biased by ~3% at n = 16),
 * and independent keys per dimension keep the dimensions independent. */
VRC_FN unsigned int vrc_stratum(unsigned int k, unsigned int n, unsigned int key, unsigned int dim) {
  if (dim == 0) return k;
  unsigned int h = vrc_hash32(key ^ vrc_hash32(dim * 0x9E3779B9u));
  return (vrc_permute(k, n, h) + vrc_hash32(h ^ 0x5BD1E995u) % n) % n;
}

VRC_FN float vrc_stratified(unsigned int k, unsigned int n, unsigned int key, unsigned int dim, vrc_rng* rng) {
  float u = ((float)vrc_stratum(k, n, key, dim) + vrc_rng_float(rng)) / (float)n;
  return u < 1.0f ? u : 0.99999994f;
}

#endif
