/* Homogeneous media: transmittance, medium changes at boundaries, shadow rays through media.
 * Written per medium segment so heterogeneous grids (ratio tracking, majorants) slot in here. */
#ifndef VRC_DEVICE_MEDIUM_H
#define VRC_DEVICE_MEDIUM_H
#include "device/bvh.h"

#define VRC_MAX_CROSSINGS 64

/* Transmittance over a length t inside medium m (m < 0: vacuum). */
VRC_FN float3 vrc_medium_tr(const vrc_scene* s, int m, float t) {
  if (m < 0) return (float3)(1.0f);
  float3 sigma_t = vrc_f3(s->media[m].sigma_t);
  /* exp underflows to exactly 0 for sigma_t t > ~88: the intended answer, no NaN (0 * inf avoided). */
  return (float3)(sigma_t.x > 0.0f ? exp(-sigma_t.x * t) : 1.0f, sigma_t.y > 0.0f ? exp(-sigma_t.y * t) : 1.0f,
                  sigma_t.z > 0.0f ? exp(-sigma_t.z * t) : 1.0f);
}

/* The medium a ray travelling along d is in after crossing boundary triangle `tri` of medium m. */
VRC_FN int vrc_medium_after(const vrc_scene* s, __global const vrc_triangle* tri, float3 d) {
  float3 n = cross(vrc_f3(tri->e1), vrc_f3(tri->e2));
  return dot(d, n) < 0.0f ? tri->medium : s->media[tri->medium].parent;
}

/* Transmittance from p along unit d over distance dist, starting in `medium`: 0 if a surface blocks
 * the way, else the product over the media crossed. */
VRC_FN float3 vrc_transmittance(const vrc_scene* s, float3 p, float3 d, float dist, int medium) {
  float eps = s->info->ray_epsilon;
  float3 tr = (float3)(1.0f);
  for (int i = 0; i < VRC_MAX_CROSSINGS; ++i) {
    vrc_hit hit = vrc_intersect(s, p, d, eps, dist);
    if (hit.tri < 0) return tr * vrc_medium_tr(s, medium, dist);
    __global const vrc_triangle* tri = &s->tris[hit.tri];
    if (tri->medium < 0) return (float3)(0.0f);
    tr *= vrc_medium_tr(s, medium, hit.t);
    medium = vrc_medium_after(s, tri, d);
    p += hit.t * d;
    dist -= hit.t;
  }
  return (float3)(0.0f);
}

#endif
