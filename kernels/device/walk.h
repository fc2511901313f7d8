/* The volumetric random walk: one estimator of the radiance arriving along a ray, for the path
 * tracer (pt.cl: pixels, the in-scattering reference, surface irradiance) and for multiple
 * scattering at cache points (ms.cl, with derivatives).
 *
 * Per medium segment [0, tmax] of a ray:
 *  - free-flight distance sampling (vrc_sample_free_flight: one RGB channel chosen uniformly, pdf
 *    averaged over channels, delta tracking in grids);
 *  - one light chosen by vrc_light_choose (device/light_choice.h) for the segment, connected to
 *    it. Without derivatives, a point-like light (point, cosine, spot) by the distance-sampled point and an equiangular point combined by the
 *    balance heuristic (device/segment_lights.h), an area or directional light from the
 *    distance-sampled point (vrc_medium_nee, MIS against phase sampling for area lights). With
 *    derivatives (below), plain NEE from the distance-sampled point, or for the value with
 *    `equiangular` the same two-technique estimator.
 * Surfaces are diffuse: NEE (vrc_diffuse_nee, MIS for area lights) plus cosine-weighted
 * continuation; emitters hit by a sampled direction, and the constant environment reached by a ray
 * that leaves the scene, are MIS-weighted against NEE. Index-matched
 * medium boundaries are crossed (vrc_cross_boundary); Russian roulette on the throughput from
 * rr_depth interactions on.
 *
 * Derivatives (grad != 0, ms.cl): the change of the walk's contribution when the whole path is
 * translated with its origin, the random numbers held fixed. The medium vertices up to (not
 * including) the first surface vertex move with the origin; only their NEE connections are
 * differentiated (vrc_medium_nee_gradient), times the rest of the throughput, which is held
 * constant (docs/multiple-scattering.md lists the approximations). The gradient always uses the
 * distance-sampled vertex alone, whichever technique estimates the value, so it is the same bits
 * with or without `equiangular`. */
#ifndef VRC_DEVICE_WALK_H
#define VRC_DEVICE_WALK_H
#include "shared/phase.h"
#include "shared/cache_split.h"
#include "device/math.h"
#include "device/sampling.h"
#include "device/bvh.h"
#include "device/medium.h"
#include "device/lights.h"
#include "device/light_choice.h"
#include "device/path.h"
#include "device/nee.h"
#include "device/segment_lights.h"

/* Which paths a walk counts (lim.paths), by the light's last leg before the walk's origin x:
 * ALL every path; SCATTERED not emitters seen before the first interaction (single scattering from
 * lights, which the caller estimates by itself); MULTIPLE not those and not x <- surface v1 <- light
 * either (single scattering from surfaces: NEE at a first surface vertex and the emitters hit from
 * it), which leaves the multiple scattering Lm of ms.cl. */
#define VRC_PATHS_ALL 0
#define VRC_PATHS_SCATTERED 1
#define VRC_PATHS_MULTIPLE 2

typedef struct {
  int max_scatter;   /* < 0: unlimited */
  int max_depth;     /* interactions (surface bounces + medium scatterings) per path */
  int rr_depth;      /* Russian roulette from this many interactions on */
  /* The segments the caches own (shared/cache_split.h) only attenuate here: rc's and pm's surface
   * term leaves their in-scattering to the caches or photons. */
  vrc_cache_split split;
  int paths; /* VRC_PATHS_* */
  /* > 0: the segments the split leaves to the caches still collect single scattering from the
   * lights, with that many light connections per segment (the radiance cache evaluates that
   * component directly, here, instead of caching it: a light connection costs less than a cache
   * lookup, docs/rc.md). */
  int direct_lights;
  float start_tmin;  /* tmin of the first ray (a path that starts on a surface: its plane's rounding) */
  int equiangular;   /* with derivatives: point-like lights' value by the two-technique estimator */
} vrc_path_limits;

/* Every path, no filter, up to max_depth interactions with Russian roulette from rr_depth on. */
VRC_FN vrc_path_limits vrc_path_limits_make(int max_depth, int rr_depth) {
  vrc_path_limits lim;
  lim.max_scatter = -1;
  lim.max_depth = max_depth;
  lim.rr_depth = rr_depth;
  lim.split = vrc_cache_split_make(VRC_SPLIT_NONE, VRC_SPLIT_EVERY_MEDIUM);
  lim.paths = VRC_PATHS_ALL;
  lim.direct_lights = 0;
  lim.start_tmin = 0.0f;
  lim.equiangular = 1;
  return lim;
}

/* Paths that did not finish, counted when `counters` is not null: [0] reached lim.max_depth
 * interactions (the light of their further interactions is not estimated), [1] were ended by the
 * crossing guard (4 VRC_MAX_CROSSINGS boundaries between two interactions). */
#define VRC_PT_COUNT_MAX_DEPTH 0
#define VRC_PT_COUNT_CROSSINGS 1
#define VRC_PT_COUNTERS 2

/* The filtered segments' single scattering from the lights (lim.direct_lights > 0): n connections
 * stratified in the light choice and the equiangular distance, each added to *L times beta. Nothing
 * scatters there: the sampled distances only place the connections. */
VRC_FN void vrc_direct_lights_segment(const vrc_scene* s, float3 o, float3 d, float tmax, int medium, float g, int n,
                                      float3 beta, float3* L, vrc_rng* rng) {
  float u_light = vrc_rng_float(rng), u_angle = vrc_rng_float(rng);
  const vrc_light_query q = vrc_light_query_segment(o, d, tmax);
  for (int j = 0; j < n; ++j) {
    float pmf;
    const int chosen = vrc_light_choose(s, &q, fmin(((float)j + u_light) / (float)n, 0.99999994f), &pmf);
    if (chosen < 0) continue;
    __global const vrc_light* l = &s->lights[chosen];
    /* The equiangular number: a rotated Weyl sequence, well spread for any n. */
    float ul = u_angle + 0.61803399f * (float)j;
    ul -= floor(ul);
    if (!vrc_light_is_point_like(l->type)) {
      float uc = vrc_rng_float(rng), ut = vrc_rng_float(rng), u1 = vrc_rng_float(rng), u2 = vrc_rng_float(rng);
      *L += beta *
            vrc_extended_light_segment(s, o, d, tmax, l, medium, vrc_segment_sigma_t(s, medium, o, d, tmax), g, uc, ut,
                                       ul, u1, u2, rng) /
            (pmf * (float)n);
      continue;
    }
    vrc_free_flight f = vrc_sample_free_flight(s, medium, o, d, tmax, rng);
    *L += beta * vrc_point_light_segment(s, o, d, tmax, l, medium, g, f.scatter, f.t, f.tr, f.pdf, ul, rng) /
          (pmf * (float)n);
  }
}

/* The derivative walk's light connections on one segment (see the file's comment): adds the value
 * (times beta) to *L and, while the vertices translate with the origin, the gradient to grad[3].
 * ul: the equiangular number and the area light's first coordinate, u2 its second. */
VRC_FN void vrc_segment_nee_gradient(const vrc_scene* s, __global const vrc_light* l, float pmf, float3 o, float3 d,
                                     float tmax, float g, int medium, const vrc_free_flight* f, float ul, float u2,
                                     int equiangular, float3 beta, int translating, float3* L, float3* grad,
                                     vrc_rng* rng) {
  /* Connections: distance along d, weight of the value (before the connection) and of the gradient. */
  float tt[2];
  float3 wv[2], wg[2];
  int m = 0;
  if (f->scatter) {
    tt[0] = f->t;
    wv[0] = wg[0] = f->tr * f->sigma_s / f->pdf;
    m = 1;
  }
  if (equiangular && vrc_light_is_point_like(l->type)) {
    vrc_equiangular e = vrc_equiangular_setup(o, d, vrc_f3(l->position), tmax);
    if (f->scatter) wv[0] = f->tr * f->sigma_s / (f->pdf + vrc_equiangular_pdf(&e, f->t));
    float tb = vrc_equiangular_sample(&e, ul);
    if (tb >= 0.0f && tb <= tmax) {
      float3 tr_b = vrc_tr_segment(s, medium, o, d, 0.0f, tb, rng);
      tt[m] = tb;
      wv[m] = tr_b * vrc_sigma_s_at(s, medium, o + tb * d) /
              (vrc_flight_pdf(s, medium, o, d, tb, tr_b) + vrc_equiangular_pdf(&e, tb));
      wg[m++] = (float3)(0.0f);
    }
  }
  for (int j = 0; j < m; ++j) {
    float3 gl[3];
    *L += beta * wv[j] * vrc_medium_nee_gradient(s, l, pmf, o + tt[j] * d, d, g, medium, ul, u2, gl);
    if (translating) {
      float3 k = beta * wg[j];
      grad[0] += gl[0] * k.x;
      grad[1] += gl[1] * k.y;
      grad[2] += gl[2] * k.z;
    }
  }
}

/* The radiance arriving at o from direction -d (o in `medium`, -1: vacuum) by the paths lim
 * admits. grad: 0, or 3 float3 for the translation gradient per channel (see the file's comment). */
VRC_FN float3 vrc_walk(const vrc_scene* s, float3 o, float3 d, int medium, vrc_rng* rng, vrc_path_limits lim,
                       __global int* counters, float3* grad) {
  const int light_count = s->info->light_count;
  float3 L = (float3)(0.0f), beta = (float3)(1.0f);
  if (grad) grad[0] = grad[1] = grad[2] = (float3)(0.0f);
  /* crossings: boundaries crossed since the last interaction (a bound on a ray stuck between
   * boundaries, not on the walk: a dense-medium walk may cross its boundary any number of times). */
  int n_scatter = 0, depth = 0, crossings = 0;
  int translating = grad != 0; /* no surface vertex yet: the vertices move with the origin */
  int surface_v1 = 0;          /* the first interaction was at a surface */
  float tmin = lim.start_tmin;
  float prev_pdf = 0.0f;  /* solid-angle pdf of the last sampled direction; 0: first ray, no MIS */
  float travelled = 0.0f; /* distance from the last interaction to the current ray origin */
  /* The light query of the last vertex's NEE (MIS at an emitter hit needs the pmf that NEE gave the
   * light hit), and of the current medium segment's. */
  vrc_light_query nee_q = vrc_light_query_point(o, (float3)(0.0f)), segment_q = nee_q;
  /* Derivative walks (ms records) choose their lights as the others do: the gradient differentiates
   * f / pmf with the light and its pmf held, and E[grad f / pmf] is the gradient of the sum of f
   * over the lights whatever the pmf. */

  for (;;) {
    vrc_hit hit = vrc_intersect_tie(s, o, d, tmin, INFINITY, 1);
    if (hit.tri < 0) medium = -1; /* every medium is bounded: a miss means we have left them all */

    if (medium >= 0) {
      __global const vrc_medium* M = &s->media[medium];
      float g = M->g, tmax = hit.t;
      /* A scattering vertex here would be interaction depth + 1: with none left to spend (either
       * limit), the segment only attenuates. */
      bool limited = (lim.max_scatter >= 0 && n_scatter >= lim.max_scatter) || depth >= lim.max_depth;
      bool filtered = vrc_split_owns(lim.split, depth, g);
      if (limited || filtered) {
        if (lim.direct_lights > 0 && !limited && light_count > 0)
          vrc_direct_lights_segment(s, o, d, tmax, medium, g, lim.direct_lights, beta, &L, rng);
        beta *= vrc_tr_segment(s, medium, o, d, 0.0f, tmax, rng);
      } else {
        vrc_free_flight f = vrc_sample_free_flight(s, medium, o, d, tmax, rng);
        if (light_count > 0) {
          float pmf;
          segment_q = vrc_light_query_segment(o, d, tmax);
          const int chosen = vrc_light_choose(s, &segment_q, vrc_rng_float(rng), &pmf);
          __global const vrc_light* l = &s->lights[max(chosen, 0)];
          float ul = vrc_rng_float(rng), u2 = vrc_rng_float(rng);
          if (chosen < 0)
            ; /* no light reaches the segment */
          else if (grad)
            vrc_segment_nee_gradient(s, l, pmf, o, d, tmax, g, medium, &f, ul, u2, lim.equiangular, beta, translating,
                                     &L, grad, rng);
          else if (vrc_light_is_point_like(l->type))
            L += beta * vrc_point_light_segment(s, o, d, tmax, l, medium, g, f.scatter, f.t, f.tr, f.pdf, ul, rng) / pmf;
          else if (f.scatter)
            vrc_medium_nee(s, l, pmf, o + f.t * d, d, g, beta * (f.tr * f.sigma_s / f.pdf), medium, ul, u2, &L, rng);
        }

        if (f.scatter) {
          nee_q = segment_q; /* the scattering vertex's NEE chose its light for this segment */
          beta *= f.tr * f.sigma_s / f.pdf;
          o += f.t * d;
          ++n_scatter;
          if (++depth == lim.max_depth && counters) atomic_inc(&counters[VRC_PT_COUNT_MAX_DEPTH]);
          float3 nd = vrc_sample_hg(vrc_rng_float(rng), vrc_rng_float(rng), d, g);
          prev_pdf = vrc_hg_eval(dot(d, nd), g);
          d = nd;
          tmin = 0.0f;
          travelled = 0.0f;
          crossings = 0;
          if (!vrc_russian_roulette_throughput(&beta, depth, lim.rr_depth, rng)) break;
          continue;
        }
        if (f.p_pass <= 0.0f || vrc_max3(f.tr) <= 0.0f) break; /* the ray cannot get through */
        beta *= f.tr / f.p_pass;
      }
    }

    /* Emitters hit (and the environment reached) count by the filter's rule for the light's last leg. */
    const bool counted = lim.paths == VRC_PATHS_ALL ||
                         (depth > 0 && !(lim.paths == VRC_PATHS_MULTIPLE && depth == 1 && surface_v1));
    if (hit.tri < 0) {
      if (counted && s->info->environment >= 0)
        L += beta * vrc_environment_escape(s, prev_pdf, vrc_light_pmf(s, &nee_q, s->info->environment));
      break;
    }
    __global const vrc_triangle* tri = &s->tris[hit.tri];
    float3 x = vrc_hit_point(tri, o, d, hit);
    if (tri->medium >= 0) { /* index-matched boundary: only the medium changes */
      travelled += hit.t;
      if (!vrc_cross_boundary(s, tri, x, d, &o, &medium, &tmin, &crossings)) {
        if (counters) atomic_inc(&counters[VRC_PT_COUNT_CROSSINGS]);
        break;
      }
      continue;
    }

    float3 n = vrc_triangle_normal(tri);
    bool front = dot(d, n) < 0.0f;
    __global const vrc_material* mat = &s->materials[tri->material];
    if (tri->light >= 0 && front && counted) {
      float w = prev_pdf > 0.0f ? vrc_balance(prev_pdf, vrc_area_light_pdf(tri, vrc_light_pmf(s, &nee_q, tri->light), d,
                                                                         travelled + hit.t))
                                : 1.0f;
      L += beta * vrc_f3(mat->emission) * w;
    }
    float3 albedo = vrc_f3(mat->albedo);
    if (vrc_max3(albedo) <= 0.0f) break;
    if (++depth > lim.max_depth) break;
    if (depth == lim.max_depth && counters) atomic_inc(&counters[VRC_PT_COUNT_MAX_DEPTH]);
    translating = 0;
    if (depth == 1) surface_v1 = 1;
    float3 ns = front ? n : -n;
    /* Rays leave x itself (not a point offset along ns): the light's distance and cosine are those
     * of the surface point (a point light 1e-6 m above a floor is above it), and only hits within
     * the rounding of x's plane are skipped (vrc_leave_tmin). */

    if (light_count > 0) {
      float pmf;
      nee_q = vrc_light_query_point(x, ns);
      const int chosen = vrc_light_choose(s, &nee_q, vrc_rng_float(rng), &pmf);
      float u1 = vrc_rng_float(rng), u2 = vrc_rng_float(rng);
      if (chosen >= 0 && !(lim.paths == VRC_PATHS_MULTIPLE && depth == 1))
        vrc_diffuse_nee(s, &s->lights[chosen], pmf, x, tri, ns, beta, albedo, medium, u1, u2, 1, &L, rng);
    }

    float3 nd = vrc_sample_cosine_hemisphere(vrc_rng_float(rng), vrc_rng_float(rng), ns);
    prev_pdf = fmax(dot(ns, nd), 1e-8f) * VRC_INV_PI;
    beta *= albedo;
    o = x;
    d = nd;
    tmin = vrc_leave_tmin(tri, nd);
    travelled = 0.0f;
    crossings = 0;
    if (!vrc_russian_roulette_throughput(&beta, depth, lim.rr_depth, rng)) break;
  }
  return L;
}

#endif
