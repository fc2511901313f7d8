/* The importance of a set of lights for one query: how much, at most (up to the distance terms
 * below), the lights of a light-hierarchy node (vrc_light_node) can send to a shading point or along
 * a camera segment. Shared by the kernels' traversal (device/light_choice.h, FP32) and the host's
 * FP64 twin (lib/scene/light_tree.cpp), so both compute the same pmf.
 *
 * A node holds lights in the box [lo, hi] (centre c, bounding-sphere radius R), of total power phi,
 * whose emission directions lie within theta_o of `axis` and spread theta_e beyond that. Seen from a
 * region of bounding-sphere radius Rq around its centre q, the directions from the node to the
 * region lie within theta_b = asin((R + Rq) / |q - c|) of the direction c -> q, so the smallest angle
 * between an emission direction and a direction to the region is
 *     theta' = max(0, theta_w - theta_o - theta_b),  theta_w = angle(axis, q - c),
 * and nothing reaches the region when theta' > theta_e (Conty Estevez & Kulla 2018). The importance
 * is phi cos(theta') times
 *   - a point p (tmax = 0): 1 / max(|p - c|^2, R^2), times, on a surface of normal n (n != 0),
 *     cos(max(0, theta_i - theta_b)) with theta_i the angle between n and p -> c (0 when the whole
 *     node lies below the surface's horizon);
 *   - a segment p + t d, t in [0, tmax]: the integral of 1 / r^2 along it from a point at c,
 *     (atan((tmax - t0) / h) + atan(t0 / h)) / h, with t0 the foot of c on the line and h its
 *     distance (kept >= R) -- the normalisation of equiangular sampling, so for one point light it is
 *     exactly the segment integral of its unoccluded, unattenuated 1 / r^2;
 * No attenuation by the media: the extinction around the query says nothing of the way to a light
 * beyond a medium's boundary (a factor exp(-sigma d) would rank a light just outside a dense box as
 * if the whole way were medium), and 1 / r^2 already ranks the far lights low.
 * The cone factors are bounds: a node whose lights can reach the query always has importance > 0, so
 * the choice stays unbiased; the distance factors are those of the node's centre, not bounds. */
#ifndef VRC_SHARED_LIGHT_BOUNDS_H
#define VRC_SHARED_LIGHT_BOUNDS_H
#include "shared/common.h"
#include "shared/real.h"

#define VRC_LIGHT_BOUNDS_PI 3.14159265358979323846

/* The tree root's `parent` when the finite lights are one flat emitter (an emissive rectangle's two
 * triangles, lib/scene/light_tree.cpp): the hierarchy then chooses by power, as cheaply. */
#define VRC_LIGHT_TREE_BY_POWER (-2)

VRC_FN_INLINE vrc_real vrc_sqrt_clamped(vrc_real x) { return sqrt(fmax((vrc_real)0, x)); }

/* cos(max(0, a - b)) for angles a, b in [0, pi] given by their cosines and sines. */
VRC_FN_INLINE vrc_real vrc_cos_minus_clamped(vrc_real cos_a, vrc_real sin_a, vrc_real cos_b, vrc_real sin_b) {
  return cos_a >= cos_b ? 1 : cos_a * cos_b + sin_a * sin_b;
}

/* cos_o, cos_e: the cosines of theta_o and theta_e (the node stores them, so the walk needs no
 * inverse trigonometry: every angle difference is formed from cosines and sines). */
VRC_FN_INLINE vrc_real vrc_light_bounds_importance(vrc_real3 lo, vrc_real3 hi, vrc_real phi, vrc_real3 axis,
                                                   vrc_real cos_o, vrc_real cos_e, vrc_real3 p, vrc_real3 d,
                                                   vrc_real tmax, vrc_real3 n) {
  if (!(phi > 0)) return 0;
  const vrc_real3 c = (lo + hi) * (vrc_real)0.5;
  const vrc_real R = (vrc_real)0.5 * length(hi - lo);
  const int segment = tmax > 0;
  /* The query region: the point, or the segment's bounding sphere. */
  const vrc_real Rq = segment ? (vrc_real)0.5 * tmax : 0;
  const vrc_real3 q = segment ? p + d * Rq : p;
  const vrc_real3 v = q - c;
  const vrc_real dist = length(v);
  const vrc_real reach = R + Rq;
  const int inside = dist <= reach;
  vrc_real cos_term = 1, cos_b = -1, sin_b = 0;
  if (!inside) {
    sin_b = reach / dist;
    cos_b = vrc_sqrt_clamped(1 - sin_b * sin_b);
    const vrc_real cos_w = dot(axis, v) / dist, sin_w = vrc_sqrt_clamped(1 - cos_w * cos_w);
    const vrc_real sin_o = vrc_sqrt_clamped(1 - cos_o * cos_o);
    /* theta_x = max(0, theta_w - theta_o), then theta' = max(0, theta_x - theta_b). */
    const vrc_real cos_x = vrc_cos_minus_clamped(cos_w, sin_w, cos_o, sin_o);
    const vrc_real sin_x = cos_w >= cos_o ? 0 : sin_w * cos_o - cos_w * sin_o;
    cos_term = vrc_cos_minus_clamped(cos_x, sin_x, cos_b, sin_b);
    /* Nothing reaches the region when theta' > theta_e; the margin keeps a light whose cone edge
     * the query touches within rounding. */
    if (cos_term + (vrc_real)1e-6 < cos_e) return 0;
    cos_term = fmax(cos_term, (vrc_real)0);
  }
  vrc_real geometric;
  if (segment) {
    const vrc_real t0 = dot(c - p, d);
    const vrc_real3 foot = p + d * t0;
    const vrc_real h = fmax(fmax(length(c - foot), R), (vrc_real)1e-6 * (tmax + fabs(t0)) + (vrc_real)1e-12);
    geometric = (atan((tmax - t0) / h) + atan(t0 / h)) / h;
  } else {
    const vrc_real d2 = dot(v, v);
    geometric = 1 / fmax(fmax(d2, R * R), (vrc_real)1e-24);
    if (dot(n, n) > 0 && !inside) {
      /* theta_i: between n and the direction to the node's centre; the node may reach up to
       * theta_b nearer the normal. */
      const vrc_real cos_i = -dot(n, v) / dist, sin_i = vrc_sqrt_clamped(1 - cos_i * cos_i);
      const vrc_real cos_t = vrc_cos_minus_clamped(cos_i, sin_i, cos_b, sin_b);
      if (cos_t <= 0) return 0;
      cos_term *= cos_t;
    }
  }
  /* Not underflowing to 0: every light that reaches keeps a chance. */
  return fmax(phi * cos_term * geometric, (vrc_real)1e-30);
}

#endif
