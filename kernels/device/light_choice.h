/* Choosing the light of a light connection: the one place every estimator asks (pt's NEE and
 * segment estimators, rc's direct part, the ss kernels, MIS at emitter hits). Either by power (the
 * cumulative pmf of vrc_pick_light) or by the light hierarchy (info->light_sampler): from the root,
 * each step goes to a child with probability proportional to its importance for the query
 * (shared/light_bounds.h), so a light's pmf is the product of those probabilities on its path, which
 * vrc_light_pmf recomputes from the leaf up -- exact, for MIS. Infinite lights (directional, the
 * constant environment) are not in the tree: each is chosen with its power pmf, the tree with the
 * rest (vrc_light_tree_share). */
#ifndef VRC_DEVICE_LIGHT_CHOICE_H
#define VRC_DEVICE_LIGHT_CHOICE_H
#include "shared/light_bounds.h"
#include "device/lights.h"

/* Where the light is for: a point p (tmax = 0; n its surface normal on the side lit, 0 in a medium),
 * or the medium segment p + t d, t in [0, tmax]. */
typedef struct {
  float3 p, d, n;
  float tmax;
} vrc_light_query;

VRC_FN vrc_light_query vrc_light_query_point(float3 p, float3 n) {
  vrc_light_query q;
  q.p = p;
  q.d = (float3)(0.0f);
  q.n = n;
  q.tmax = 0.0f;
  return q;
}

VRC_FN vrc_light_query vrc_light_query_segment(float3 o, float3 d, float tmax) {
  vrc_light_query q;
  q.p = o;
  q.d = d;
  q.n = (float3)(0.0f);
  q.tmax = tmax;
  return q;
}

VRC_FN float vrc_light_node_importance(const vrc_scene* s, int node, const vrc_light_query* q) {
  __global const vrc_light_node* k = &s->light_nodes[node];
  return vrc_light_bounds_importance(k->lo.xyz, k->hi.xyz, k->lo.w, k->axis.xyz, k->hi.w, k->axis.w, q->p, q->d,
                                     q->tmax, q->n);
}

/* Infinite lights (the first light_infinite_count nodes) are chosen by power, as vrc_pick_light
 * would (their pmf is the power pmf), and the tree gets what is left: the finite lights' share of the
 * power. (A fixed 1 / (infinite + 1), pbrt's rule, cost examples/scenes/fog.json, a point light and
 * a sun, half its efficiency against choice by power: docs/light-hierarchy.md.) */
VRC_FN float vrc_light_tree_share(const vrc_scene* s) {
  float p = 1.0f;
  for (int k = 0; k < s->info->light_infinite_count; ++k) p -= s->lights[s->light_nodes[k].light].pmf;
  return fmax(p, 0.0f);
}

/* The tree holds one flat emitter (shared/light_bounds.h VRC_LIGHT_TREE_BY_POWER). */
VRC_FN int vrc_light_tree_by_power(const vrc_scene* s) {
  const int n_inf = s->info->light_infinite_count;
  return s->info->light_count > n_inf && s->light_nodes[n_inf].parent == VRC_LIGHT_TREE_BY_POWER;
}

/* A light for query q with probability *pmf, u uniform in [0, 1), by `sampler` (VRC_LIGHT_SAMPLER_*);
 * -1 when no light can reach q (every importance 0: nothing is lost). */
VRC_FN int vrc_light_choose_by(const vrc_scene* s, int sampler, const vrc_light_query* q, float u, float* pmf) {
  /* One flat emitter (plus infinite lights, by power either way): the power choice, as cheaply. */
  if (sampler == VRC_LIGHT_SAMPLER_POWER || vrc_light_tree_by_power(s)) return vrc_pick_light(s, u, pmf);
  const int n_inf = s->info->light_infinite_count;
  const int tree = s->info->light_count > n_inf;
  float p = 1.0f;
  if (n_inf > 0) {
    float below = 0.0f;
    for (int k = 0; k < n_inf; ++k) {
      const int l = s->light_nodes[k].light;
      const float pk = s->lights[l].pmf;
      /* Without a tree the last infinite light takes the rounding's remainder. */
      if (u < below + pk || (!tree && k == n_inf - 1)) {
        *pmf = pk;
        return l;
      }
      below += pk;
    }
    p = 1.0f - below;
    if (!(p > 0.0f)) return -1;
    u = fmin((u - below) / p, 0.99999994f);
  }
  int node = n_inf;
  while (s->light_nodes[node].light < 0) {
    const int a = node + 1, b = s->light_nodes[node].second;
    const float ia = vrc_light_node_importance(s, a, q), ib = vrc_light_node_importance(s, b, q);
    if (!(ia + ib > 0.0f)) return -1;
    const float pa = ia / (ia + ib);
    if (u < pa) {
      u = fmin(u / pa, 0.99999994f);
      p *= pa;
      node = a;
    } else {
      u = fmin((u - pa) / (1.0f - pa), 0.99999994f);
      p *= ib / (ia + ib);
      node = b;
    }
  }
  *pmf = p;
  return s->light_nodes[node].light;
}

/* The probability with which vrc_light_choose_by(s, sampler, q, ...) returns light `light`. */
VRC_FN float vrc_light_pmf_by(const vrc_scene* s, int sampler, const vrc_light_query* q, int light) {
  const int n_inf = s->info->light_infinite_count;
  if (sampler == VRC_LIGHT_SAMPLER_POWER || vrc_light_tree_by_power(s)) return s->lights[light].pmf;
  int node = s->lights[light].leaf;
  if (node < n_inf) return s->lights[light].pmf;
  float p = vrc_light_tree_share(s);
  for (int parent = s->light_nodes[node].parent; parent >= 0; node = parent, parent = s->light_nodes[node].parent) {
    const int a = parent + 1, b = s->light_nodes[parent].second;
    const float ia = vrc_light_node_importance(s, a, q), ib = vrc_light_node_importance(s, b, q);
    if (!(ia + ib > 0.0f)) return 0.0f;
    p *= (node == a ? ia : ib) / (ia + ib);
  }
  return p;
}

/* The choice and its pmf by the launch's sampler (info->light_sampler). */
VRC_FN int vrc_light_choose(const vrc_scene* s, const vrc_light_query* q, float u, float* pmf) {
  return vrc_light_choose_by(s, s->info->light_sampler, q, u, pmf);
}
VRC_FN float vrc_light_pmf(const vrc_scene* s, const vrc_light_query* q, int light) {
  return vrc_light_pmf_by(s, s->info->light_sampler, q, light);
}

#endif
