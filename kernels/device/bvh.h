/* Ray queries against the flattened BVH built on the host with Embree's rtcBuildBVH. */
#ifndef VRC_DEVICE_BVH_H
#define VRC_DEVICE_BVH_H
#include "device/math.h"
#include "shared/types.h"

/* Traversal stack: at most 3 pending children per level, with room for the root's level. */
#define VRC_BVH_STACK (3 * VRC_BVH_MAX_DEPTH + 8)

typedef struct {
  __constant const vrc_scene_info* info;
  __global const vrc_triangle* tris;
  __global const vrc_bvh_node* nodes;
  __global const vrc_material* materials;
  __global const vrc_medium* media;
  __global const vrc_light* lights;
  __global const uchar* grids; /* density grids and their majorants (vrc_medium.grid, .majorants) */
  __global const vrc_light_node* light_nodes; /* the light hierarchy (device/light_choice.h) */
} vrc_scene;

/* The scene's arguments, first in every vrc kernel, in this order (lib/render/scene_kernel.h). */
#define VRC_SCENE_PARAMS                                                                                 \
  __constant const vrc_scene_info *info, __global const vrc_triangle *tris, __global const vrc_bvh_node *nodes, \
      __global const vrc_material *materials, __global const vrc_medium *media, __global const vrc_light *lights, \
      __global const uchar *grids, __global const vrc_light_node *light_nodes
#define VRC_SCENE_ARGS info, tris, nodes, materials, media, lights, grids, light_nodes

VRC_FN vrc_scene vrc_scene_make(VRC_SCENE_PARAMS) {
  vrc_scene s;
  s.info = info;
  s.tris = tris;
  s.nodes = nodes;
  s.materials = materials;
  s.media = media;
  s.lights = lights;
  s.grids = grids;
  s.light_nodes = light_nodes;
  return s;
}

typedef struct {
  float t;
  int tri; /* -1: no hit */
  float b1, b2;
} vrc_hit;

/* A point on a triangle (vrc_hit_point) lies within a few ulps (VRC_ULP, device/math.h) of the
 * triangle's coordinate magnitude (vrc_triangle_magnitude) from its plane, wherever the ray came
 * from; offsets and tmin windows are this bound, never a fraction of the scene's extent (a medium
 * point near a boundary or a light near a floor would otherwise be on the wrong side of it). */
#define VRC_HIT_ULPS 32.0f

/* Ray set-up of the watertight ray/triangle test (Woop, Benthin & Wald, "Watertight Ray/Triangle
 * Intersection", JCGT 2013): the axis kz along which d is largest becomes the depth axis, (kx, ky)
 * (swapped when d[kz] < 0, which keeps the winding) the image plane, and the shear (sx, sy, sz)
 * maps d to (0, 0, 1). */
typedef struct {
  float3 o;
  int kx, ky, kz;
  float sx, sy, sz;
} vrc_ray;

VRC_FN float vrc_comp(float3 v, int k) { return k == 0 ? v.x : (k == 1 ? v.y : v.z); }

VRC_FN vrc_ray vrc_ray_make(float3 o, float3 d) {
  vrc_ray r;
  float3 a = fabs(d);
  r.o = o;
  r.kz = a.x > a.y ? (a.x > a.z ? 0 : 2) : (a.y > a.z ? 1 : 2);
  r.kx = r.kz == 2 ? 0 : r.kz + 1;
  r.ky = r.kx == 2 ? 0 : r.kx + 1;
  float dz = vrc_comp(d, r.kz);
  if (dz < 0.0f) {
    int t = r.kx;
    r.kx = r.ky;
    r.ky = t;
  }
  r.sx = vrc_comp(d, r.kx) / dz;
  r.sy = vrc_comp(d, r.ky) / dz;
  r.sz = 1.0f / dz;
  return r;
}

/* Watertight ray/triangle test (both sides); returns t in (tmin, tmax) or -1, and the barycentrics
 * of v0 + b1 e1 + b2 e2. The edge functions U, V, W of an edge shared by two triangles are computed
 * from the same two transformed vertices in both, so they are exact negatives of each other (FP
 * contraction is off: an FMA would round the two products differently) and a ray through the edge
 * hits at least one of the triangles; a zero edge function counts as inside, so a ray exactly
 * through an edge or vertex may hit both (at the same t), never neither. Watertight between
 * triangles that reconstruct the shared vertex v0 + e identically (quads split along a diagonal
 * from a common v0, edges whose differences are exact in float: Sterbenz, as for box corners). */
VRC_FN float vrc_intersect_triangle(const vrc_ray* r, __global const vrc_triangle* tri, float tmin, float tmax,
                                    float* b1, float* b2) {
#pragma OPENCL FP_CONTRACT OFF
  float3 v0 = vrc_f3(tri->v0);
  float3 pa = v0 - r->o, pb = (v0 + vrc_f3(tri->e1)) - r->o, pc = (v0 + vrc_f3(tri->e2)) - r->o;
  float az = vrc_comp(pa, r->kz), bz = vrc_comp(pb, r->kz), cz = vrc_comp(pc, r->kz);
  float ax = vrc_comp(pa, r->kx) - r->sx * az, ay = vrc_comp(pa, r->ky) - r->sy * az;
  float bx = vrc_comp(pb, r->kx) - r->sx * bz, by = vrc_comp(pb, r->ky) - r->sy * bz;
  float cx = vrc_comp(pc, r->kx) - r->sx * cz, cy = vrc_comp(pc, r->ky) - r->sy * cz;
  float u = cx * by - cy * bx;
  float v = ax * cy - ay * cx;
  float w = bx * ay - by * ax;
  if ((u < 0.0f || v < 0.0f || w < 0.0f) && (u > 0.0f || v > 0.0f || w > 0.0f)) return -1.0f;
  float det = u + v + w;
  if (det == 0.0f) return -1.0f;
  float inv = 1.0f / det;
  float t = (u * (r->sz * az) + v * (r->sz * bz) + w * (r->sz * cz)) * inv;
  if (!(t > tmin && t < tmax)) return -1.0f;
  *b1 = v * inv;
  *b2 = w * inv;
  return t;
}

VRC_FN float3 vrc_triangle_normal(__global const vrc_triangle* tri) {
  return normalize(cross(vrc_f3(tri->e1), vrc_f3(tri->e2)));
}

/* The point where the ray o + t d hits triangle tri, projected onto the triangle's plane: o + t d
 * resolves the position along the plane as well as the ray's own coordinates allow (barycentrics,
 * v0 + b1 e1 + b2 e2, only to the rounding of the triangle's coordinates: ~2e-7 m on a 4 m floor),
 * the projection puts it on the plane up to the rounding of x - v0 (exactly, for axis-aligned
 * planes), whatever the rounding of o and t. A point light 1e-6 m above a floor is then 1e-6 m above
 * the point. */
VRC_FN float3 vrc_hit_point(__global const vrc_triangle* tri, float3 o, float3 d, vrc_hit hit) {
  float3 x = o + hit.t * d;
  float3 n = vrc_triangle_normal(tri);
  return x - n * dot(n, x - vrc_f3(tri->v0));
}

/* Bound on the distance from a point computed on triangle tri (vrc_hit_point, or a ray's hit) to
 * its plane: VRC_HIT_ULPS ulps of the coordinates involved. */
VRC_FN float vrc_triangle_tolerance(__global const vrc_triangle* tri) {
  return VRC_HIT_ULPS * VRC_ULP *
         (vrc_mag3(vrc_f3(tri->v0)) + vrc_mag3(vrc_f3(tri->e1)) + vrc_mag3(vrc_f3(tri->e2)));
}

/* tmin (or, at the far end, how far short to stop) of a ray along unit d from a point on triangle
 * tri: the ray cannot re-hit tri's plane beyond this. Grazing directions are bounded at cos = 1e-3. */
VRC_FN float vrc_leave_tmin(__global const vrc_triangle* tri, float3 d) {
  return vrc_triangle_tolerance(tri) / fmax(fabs(dot(vrc_triangle_normal(tri), d)), 1e-3f);
}

/* A ray's set-up for the four-wide slab test: its origin, 1/d (1/0 = inf keeps axis-parallel rays
 * correct), and for each axis whether the near planes of the boxes are their lo (d >= 0, decided by
 * the sign of 1/d so that d = -0 takes hi) or their hi faces. */
typedef struct {
  float3 o, inv_d;
  int near_lo_x, near_lo_y, near_lo_z;
} vrc_box_ray;

VRC_FN vrc_box_ray vrc_box_ray_make(float3 o, float3 d) {
  vrc_box_ray r;
  r.o = o;
  r.inv_d = (float3)(1.0f / d.x, 1.0f / d.y, 1.0f / d.z);
  r.near_lo_x = r.inv_d.x >= 0.0f;
  r.near_lo_y = r.inv_d.y >= 0.0f;
  r.near_lo_z = r.inv_d.z >= 0.0f;
  return r;
}

/* Entry distances of node n's four child boxes along the ray, INFINITY where a box is missed
 * within [0, tmax]. Near and far planes are chosen per axis by the ray's direction, so an empty box
 * (lo = +inf, hi = -inf: unused lanes) gives near > far on every axis and is missed. The far
 * distance is widened by 2 gamma(3) (Ize, "Robust BVH Ray Traversal", JCGT 2013) so rounding never
 * culls a box the ray grazes: the watertight triangle test needs every box it could hit visited. */
VRC_FN float4 vrc_intersect_boxes(const vrc_box_ray* r, __global const vrc_bvh_node* n, float tmax) {
  float4 tnx = ((r->near_lo_x ? n->lo_x : n->hi_x) - r->o.x) * r->inv_d.x;
  float4 tfx = ((r->near_lo_x ? n->hi_x : n->lo_x) - r->o.x) * r->inv_d.x;
  float4 tny = ((r->near_lo_y ? n->lo_y : n->hi_y) - r->o.y) * r->inv_d.y;
  float4 tfy = ((r->near_lo_y ? n->hi_y : n->lo_y) - r->o.y) * r->inv_d.y;
  float4 tnz = ((r->near_lo_z ? n->lo_z : n->hi_z) - r->o.z) * r->inv_d.z;
  float4 tfz = ((r->near_lo_z ? n->hi_z : n->lo_z) - r->o.z) * r->inv_d.z;
  float4 t0 = fmax(fmax(tnx, tny), fmax(tnz, (float4)(0.0f)));
  float4 t1 = fmin(fmin(tfx, tfy), tfz) * 1.0000004f;
  t1 = fmin(t1, (float4)(tmax));
  return select((float4)(INFINITY), t0, t0 <= t1);
}

/* Closest triangle hit on o + t d with t in (tmin, tmax). A medium boundary coplanar with a surface
 * (fog resting on a floor) must not win the tie: boundaries compete as if they were farther away by
 * a bias. relative_tie = 0: ray_epsilon, 1e-4 of the scene's extent (the other kernels, whose tmin
 * after a crossing is ray_epsilon too: a surface closer than that behind a boundary must win the tie
 * or be skipped); 1: the float32 error of the two distances, vrc_leave_tmin of the boundary plus 32
 * ulps of |o| + t (the path tracer, whose tmin after a crossing is that boundary's vrc_leave_tmin):
 * with ray_epsilon a fog box 1 cm from a floor lost the ties once a far object grew the scene. */
VRC_FN vrc_hit vrc_intersect_tie(const vrc_scene* s, float3 o, float3 d, float tmin, float tmax, int relative_tie) {
  vrc_hit hit;
  hit.t = tmax;
  hit.tri = -1;
  hit.b1 = hit.b2 = 0.0f;
  if (s->info->node_count == 0) return hit;
  float hit_key = tmax; /* hit.t, with the tie-break bias of boundaries */
  vrc_ray ray = vrc_ray_make(o, d);
  vrc_box_ray box_ray = vrc_box_ray_make(o, d);
  const float o_mag = vrc_mag3(o);
  int stack[VRC_BVH_STACK];
  float stack_t[VRC_BVH_STACK];
  int sp = 0;
  int ref = 0;
  float ref_t = 0.0f;
  for (;;) {
    if (ref >= 0) {
      /* Inner node: its hit children go on the stack farthest first, so the nearest is visited next. */
      __global const vrc_bvh_node* n = &s->nodes[ref];
      float4 t4 = vrc_intersect_boxes(&box_ray, n, hit_key);
      float ts[4] = {t4.x, t4.y, t4.z, t4.w};
      int base = sp;
      for (int k = 0; k < 4; ++k) {
        if (ts[k] == INFINITY) continue;
        /* Insertion into the new entries, kept in decreasing distance. */
        int j = sp++;
        while (j > base && stack_t[j - 1] < ts[k]) {
          stack[j] = stack[j - 1];
          stack_t[j] = stack_t[j - 1];
          --j;
        }
        stack[j] = n->child[k];
        stack_t[j] = ts[k];
      }
    } else {
      int first = VRC_BVH_LEAF_FIRST(ref), end = first + VRC_BVH_LEAF_COUNT(ref);
      for (int i = first; i < end; ++i) {
        float b1, b2;
        __global const vrc_triangle* tri = &s->tris[i];
        float t = vrc_intersect_triangle(&ray, tri, tmin, hit_key, &b1, &b2);
        if (t > 0.0f) {
          float key = t;
          if (tri->medium >= 0) {
            key += relative_tie ? vrc_leave_tmin(tri, d) + VRC_HIT_ULPS * VRC_ULP * (o_mag + t) : s->info->ray_epsilon;
            if (!(key < hit_key)) continue;
          }
          hit_key = key;
          hit.t = t;
          hit.tri = i;
          hit.b1 = b1;
          hit.b2 = b2;
        }
      }
    }
    /* Next: the nearest pending child that can still hold a closer hit. */
    do {
      if (sp == 0) return hit;
      --sp;
      ref = stack[sp];
      ref_t = stack_t[sp];
    } while (ref_t > hit_key);
  }
}

/* vrc_intersect_tie with the ray_epsilon tie-break. */
VRC_FN vrc_hit vrc_intersect(const vrc_scene* s, float3 o, float3 d, float tmin, float tmax) {
  return vrc_intersect_tie(s, o, d, tmin, tmax, 0);
}

/* Up to this many medium-boundary crossings are collected in one traversal of a connection; a
 * connection that crosses more is traced again boundary by boundary (vrc_transmittance_from). */
#define VRC_SEGMENT_CROSSINGS 8

typedef struct {
  int count; /* -1: more than VRC_SEGMENT_CROSSINGS */
  float t[VRC_SEGMENT_CROSSINGS];
  int tri[VRC_SEGMENT_CROSSINGS];
} vrc_crossings;

/* One traversal of o + t d, t in (tmin, tmax), ended by the first surface found (any hit: children
 * in any order, no tie to break): returns false when a surface lies on the segment. Otherwise, when
 * c is not null, c holds the medium boundaries the segment crosses, nearest first. With c null,
 * boundaries are passed over: plain occlusion by surfaces. */
VRC_FN bool vrc_segment_clear(const vrc_scene* s, float3 o, float3 d, float tmin, float tmax, vrc_crossings* c) {
  if (c) c->count = 0;
  if (s->info->node_count == 0) return true;
  vrc_ray ray = vrc_ray_make(o, d);
  vrc_box_ray box_ray = vrc_box_ray_make(o, d);
  int stack[VRC_BVH_STACK];
  int sp = 0;
  int ref = 0;
  for (;;) {
    if (ref >= 0) {
      __global const vrc_bvh_node* n = &s->nodes[ref];
      float4 t4 = vrc_intersect_boxes(&box_ray, n, tmax);
      if (t4.x != INFINITY) stack[sp++] = n->child[0];
      if (t4.y != INFINITY) stack[sp++] = n->child[1];
      if (t4.z != INFINITY) stack[sp++] = n->child[2];
      if (t4.w != INFINITY) stack[sp++] = n->child[3];
    } else {
      int first = VRC_BVH_LEAF_FIRST(ref), end = first + VRC_BVH_LEAF_COUNT(ref);
      for (int i = first; i < end; ++i) {
        __global const vrc_triangle* tri = &s->tris[i];
        if (tri->medium >= 0 && !c) continue;
        float b1, b2;
        float t = vrc_intersect_triangle(&ray, tri, tmin, tmax, &b1, &b2);
        if (!(t > 0.0f)) continue;
        if (tri->medium < 0) return false;
        if (c->count < 0) continue;
        if (c->count == VRC_SEGMENT_CROSSINGS) {
          c->count = -1;
          continue;
        }
        int j = c->count++;
        while (j > 0 && c->t[j - 1] > t) {
          c->t[j] = c->t[j - 1];
          c->tri[j] = c->tri[j - 1];
          --j;
        }
        c->t[j] = t;
        c->tri[j] = i;
      }
    }
    if (sp == 0) break;
    ref = stack[--sp];
  }
  /* A second hit within the rounding of the boundary just crossed (the other triangle of an edge the
   * ray passes through) is the same crossing: the boundary-by-boundary search, which resumes past
   * that rounding, never sees it. */
  if (c && c->count > 0) {
    int m = 1;
    for (int j = 1; j < c->count; ++j) {
      if (c->t[j] - c->t[m - 1] <= vrc_leave_tmin(&s->tris[c->tri[m - 1]], d)) continue;
      c->t[m] = c->t[j];
      c->tri[m] = c->tri[j];
      ++m;
    }
    c->count = m;
  }
  return true;
}

/* Whether a surface (not a medium boundary) lies on o + t d, t in (tmin, tmax). */
VRC_FN bool vrc_occluded(const vrc_scene* s, float3 o, float3 d, float tmin, float tmax) {
  return !vrc_segment_clear(s, o, d, tmin, tmax, 0);
}

#endif
