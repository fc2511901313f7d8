/* Ray queries against the flattened BVH built on the host with Embree's rtcBuildBVH. */
#ifndef VRC_DEVICE_BVH_H
#define VRC_DEVICE_BVH_H
#include "device/math.h"
#include "shared/types.h"

#define VRC_BVH_STACK 64

typedef struct {
  __constant const vrc_scene_info* info;
  __global const vrc_triangle* tris;
  __global const vrc_bvh_node* nodes;
  __global const vrc_material* materials;
  __global const vrc_medium* media;
  __global const vrc_light* lights;
} vrc_scene;

VRC_FN vrc_scene vrc_scene_make(__constant const vrc_scene_info* info, __global const vrc_triangle* tris,
                                __global const vrc_bvh_node* nodes, __global const vrc_material* materials,
                                __global const vrc_medium* media, __global const vrc_light* lights) {
  vrc_scene s;
  s.info = info;
  s.tris = tris;
  s.nodes = nodes;
  s.materials = materials;
  s.media = media;
  s.lights = lights;
  return s;
}

typedef struct {
  float t;
  int tri; /* -1: no hit */
  float b1, b2;
} vrc_hit;

/* Moller-Trumbore; returns t in (tmin, tmax) or -1. */
VRC_FN float vrc_intersect_triangle(float3 o, float3 d, __global const vrc_triangle* tri, float tmin,
                                    float tmax, float* b1, float* b2) {
  float3 e1 = vrc_f3(tri->e1), e2 = vrc_f3(tri->e2);
  float3 p = cross(d, e2);
  float det = dot(e1, p);
  if (fabs(det) < 1e-20f) return -1.0f;
  float inv = 1.0f / det;
  float3 s = o - vrc_f3(tri->v0);
  float u = dot(s, p) * inv;
  if (u < 0.0f || u > 1.0f) return -1.0f;
  float3 q = cross(s, e1);
  float v = dot(d, q) * inv;
  if (v < 0.0f || u + v > 1.0f) return -1.0f;
  float t = dot(e2, q) * inv;
  if (t <= tmin || t >= tmax) return -1.0f;
  *b1 = u;
  *b2 = v;
  return t;
}

/* Slab test; returns the entry distance or INFINITY when the box is missed within [0, tmax]. */
VRC_FN float vrc_intersect_box(float3 o, float3 inv_d, __global const vrc_bvh_node* n, float tmax) {
  float3 lo = ((float3)(n->lo[0], n->lo[1], n->lo[2]) - o) * inv_d;
  float3 hi = ((float3)(n->hi[0], n->hi[1], n->hi[2]) - o) * inv_d;
  float3 tn = fmin(lo, hi), tf = fmax(lo, hi);
  float t0 = fmax(fmax(tn.x, tn.y), fmax(tn.z, 0.0f));
  float t1 = fmin(fmin(tf.x, tf.y), fmin(tf.z, tmax));
  return t0 <= t1 ? t0 : INFINITY;
}

/* Closest triangle hit on o + t d with t in (tmin, tmax). */
VRC_FN vrc_hit vrc_intersect(const vrc_scene* s, float3 o, float3 d, float tmin, float tmax) {
  vrc_hit hit;
  hit.t = tmax;
  hit.tri = -1;
  hit.b1 = hit.b2 = 0.0f;
  if (s->info->node_count == 0) return hit;
  /* Axis-parallel rays: 1/0 = inf keeps the slab test correct. */
  float3 inv_d = (float3)(1.0f / d.x, 1.0f / d.y, 1.0f / d.z);
  float hit_key = tmax; /* hit.t, with the tie-break bias of boundaries */
  int stack[VRC_BVH_STACK];
  int sp = 0;
  int node = 0;
  if (vrc_intersect_box(o, inv_d, &s->nodes[0], tmax) == INFINITY) return hit;
  for (;;) {
    __global const vrc_bvh_node* n = &s->nodes[node];
    if (n->count > 0) {
      for (int i = n->first; i < n->first + n->count; ++i) {
        float b1, b2;
        /* A medium boundary coplanar with a surface (fog resting on a floor) must not win the tie:
         * boundaries compete as if they were ray_epsilon farther away. */
        float bias = s->tris[i].medium >= 0 ? s->info->ray_epsilon : 0.0f;
        float t = vrc_intersect_triangle(o, d, &s->tris[i], tmin, hit_key - bias, &b1, &b2);
        if (t > 0.0f) {
          hit_key = t + bias;
          hit.t = t;
          hit.tri = i;
          hit.b1 = b1;
          hit.b2 = b2;
        }
      }
    } else {
      int left = node + 1, right = n->first;
      float tl = vrc_intersect_box(o, inv_d, &s->nodes[left], hit_key);
      float tr = vrc_intersect_box(o, inv_d, &s->nodes[right], hit_key);
      if (tl != INFINITY && tr != INFINITY) {
        /* Visit the nearer child first; the farther one waits on the stack. */
        int near_child = tl <= tr ? left : right;
        int far_child = tl <= tr ? right : left;
        if (sp < VRC_BVH_STACK) stack[sp++] = far_child;
        node = near_child;
        continue;
      }
      if (tl != INFINITY) { node = left; continue; }
      if (tr != INFINITY) { node = right; continue; }
    }
    if (sp == 0) break;
    node = stack[--sp];
  }
  return hit;
}

VRC_FN float3 vrc_triangle_normal(__global const vrc_triangle* tri) {
  return normalize(cross(vrc_f3(tri->e1), vrc_f3(tri->e2)));
}

#endif
