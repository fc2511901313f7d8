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
 * times exp(-sigma dmin) for a medium of extinction sigma around the query (0: none), dmin the
 * distance from the query to the node's sphere (capped so it never underflows to 0).
 * The cone factors are bounds: a node whose lights can reach the query always has importance > 0, so
 * the choice stays unbiased; the distance factors are those of the node's centre, not bounds. */
#ifndef VRC_SHARED_LIGHT_BOUNDS_H
#define VRC_SHARED_LIGHT_BOUNDS_H
#include "shared/common.h"
#include "shared/real.h"

#define VRC_LIGHT_BOUNDS_PI 3.14159265358979323846

/* The angle between unit vectors a and b, for |a.b| up to rounding beyond 1. */
VRC_FN_INLINE vrc_real vrc_unit_angle(vrc_real3 a, vrc_real3 b) {
  return acos(fmin((vrc_real)1, fmax((vrc_real)-1, dot(a, b))));
}

VRC_FN_INLINE vrc_real vrc_light_bounds_importance(vrc_real3 lo, vrc_real3 hi, vrc_real phi, vrc_real3 axis,
                                                   vrc_real theta_o, vrc_real theta_e, vrc_real3 p, vrc_real3 d,
                                                   vrc_real tmax, vrc_real3 n, vrc_real sigma) {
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
  const vrc_real theta_b = inside ? (vrc_real)VRC_LIGHT_BOUNDS_PI : asin(reach / dist);
  vrc_real cos_term = 1;
  if (!inside) {
    const vrc_real theta_w = vrc_unit_angle(axis, v * (1 / dist));
    const vrc_real theta = fmax((vrc_real)0, theta_w - theta_o - theta_b);
    if (theta > theta_e) return 0;
    cos_term = cos(fmin(theta, (vrc_real)(0.5 * VRC_LIGHT_BOUNDS_PI)));
  }
  vrc_real geometric, dmin;
  if (segment) {
    const vrc_real t0 = dot(c - p, d);
    const vrc_real3 foot = p + d * t0;
    const vrc_real h = fmax(fmax(length(c - foot), R), (vrc_real)1e-6 * (tmax + fabs(t0)) + (vrc_real)1e-12);
    geometric = (atan((tmax - t0) / h) + atan(t0 / h)) / h;
    const vrc_real tc = fmin(tmax, fmax((vrc_real)0, t0));
    dmin = fmax((vrc_real)0, length(c - (p + d * tc)) - R);
  } else {
    const vrc_real d2 = dot(v, v);
    geometric = 1 / fmax(fmax(d2, R * R), (vrc_real)1e-24);
    dmin = fmax((vrc_real)0, dist - R);
    if (dot(n, n) > 0 && !inside) {
      const vrc_real theta_i = vrc_unit_angle(n, v * (-1 / dist));
      const vrc_real t = fmax((vrc_real)0, theta_i - theta_b);
      if (t >= (vrc_real)(0.5 * VRC_LIGHT_BOUNDS_PI)) return 0;
      cos_term *= cos(t);
    }
  }
  return phi * cos_term * geometric * exp(-fmin(sigma * dmin, (vrc_real)40));
}

#endif
