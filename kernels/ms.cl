/* Multiple scattering at a batch of points: the in-scattered radiance Lm(x, omega) (RGB) that is
 * neither single scattering from lights (ss.cl) nor single scattering from surfaces, and its
 * gradient with respect to x (3 x RGB), from the same random walks (ARCHITECTURE.md section 1,
 * docs/multiple-scattering.md).
 *
 * Path space. Li(x, omega) = Ls_lights + Ls_surf + Lm, where Ls_lights is light straight from an
 * emitter to x (emitters seen from x included), Ls_surf is light reflected once by a surface y after
 * arriving there straight from an emitter (x <- y <- light: NEE at y and BSDF-sampled emitter hits
 * from y), and Lm is every other path. A sample of Lm is a random walk from x:
 *  - the first direction wi is drawn from the phase function at x about omega (uniform on the sphere
 *    without directions), stratified over the samples of the point (Latin hypercube, shared/stratify.h);
 *  - free-flight distance sampling as in pt.cl (one RGB channel chosen uniformly, pdf averaged over
 *    the channels), diffuse surfaces with cosine-weighted continuation, Russian roulette from
 *    VRC_MS_RR_DEPTH interactions on, index-matched medium boundaries crossed;
 *  - counted: NEE at every medium vertex v1, v2, ...; NEE at every surface vertex except v1 when v1
 *    is a surface; emitters hit by a phase- or BSDF-sampled ray, MIS-weighted against NEE as in pt.cl,
 *    except on the first segment from x (Ls_lights) and on the segment leaving a surface v1 (Ls_surf).
 *  - depth counts the interactions after x, as in vrc_pt_inscatter (kernels/pt.cl): with max_depth
 *    interactions spent, media only attenuate and surfaces end the path.
 * Point-like lights (point, cosine, spot): the gradient always uses plain NEE from the
 * distance-sampled vertices (each vertex position depends on the random numbers and x alone, never
 * on the light, so the walk translates rigidly and the gradient is the exact derivative of that
 * estimator under common random numbers). The value uses, with `equiangular` = 0, the same plain NEE
 * (unbiased, but its variance diverges as the vertices come near the light: E[f^2] ~ integral of
 * dr / r^2, cut off only at ray_epsilon) or, with `equiangular` = 1, pt.cl's segment estimator: the
 * distance-sampled vertex and an equiangular point combined by the balance heuristic, on every
 * medium segment. Value and gradient are then unbiased estimates from different techniques on the
 * same walks; the random numbers drawn are the same, so the gradient is bit-identical either way.
 *
 * Gradient: the change of the walk's contribution when the whole path is translated with x (the
 * walk's random numbers, hence its directions and segment lengths, held fixed). The medium vertices
 * up to (not including) the first surface vertex move with x; in a homogeneous medium the throughput
 * between them is constant, so only the NEE connections change: each differentiates like single
 * scattering at its vertex (ss.cl), phase p(w_in . wi) with the walk's incoming direction w_in held
 * fixed, 1/r^2, emission profile or area cosine, the area-light MIS weight, and Tr = exp(-tau) with
 * vrc_optical_depth's gradient (medium-boundary crossings of the connection included), times the
 * rest of the path's throughput. Approximations (documented in docs/multiple-scattering.md):
 * terms from the first surface vertex on, and emitter hits, add value but no gradient; the walk's
 * own throughput is held constant (exact in a homogeneous medium away from boundaries; the change of
 * where the walk meets a surface or medium boundary, and heterogeneity, are not differentiated);
 * visibility is held constant; with eye distances (directions[i].w > 0) the turn of omega with x is
 * ignored; connections clamped at r = ray_epsilon from a point-like light add value but no gradient.
 * Variance: near a point-like light the translated connection's gradient grows like 1/r^3, which is
 * not absolutely integrable over the vertex density (the expectation exists as a principal value):
 * the gradient is heavy-tailed wherever walks pass near point-like lights, whatever the value
 * technique. The metric output holds the sum over samples of |luminance gradient of the sample| / n and
 * zeros for the Hessian: no second-order estimate is made for multiple scattering.
 *
 * sh_order > 0 (the radiance cache's spherical-harmonic records in anisotropic media): the first
 * direction comes from vrc_sh_sample_direction (uniform, and with a direction HG about it, the two
 * combined), so a walk's value over that pdf is L_in(wi) / pdf with no phase function at x (the
 * lookup applies it); it and its gradient are projected onto the basis up to that order
 * (device/sh_accumulate.h lays the outputs out). The translated path keeps wi fixed: Y_k(wi) is a
 * constant of the gradient. */
#include "shared/types.h"
#include "shared/rng.h"
#include "shared/streams.h"
#include "shared/stratify.h"
#include "shared/light_terms.h"
#include "device/math.h"
#include "device/sampling.h"
#include "device/bvh.h"
#include "device/medium.h"
#include "device/lights.h"
#include "device/path.h"
#include "device/sh_accumulate.h"

#define VRC_MS_RR_DEPTH 5

/* NEE from a medium vertex p reached along travel direction d (phase asymmetry g) to light l chosen
 * with probability pmf: returns the contribution before the walk's throughput, and its gradient with
 * respect to p per channel in grad[3]; 0 when the light does not reach p. u1, u2: the point on an
 * area light (uniform in area, so it stays put when p moves). Area lights are MIS-weighted against
 * phase sampling exactly as in pt.cl; in terms of q = p(d . wi) cos' / r^2 and c = pmf / area, NEE's
 * weighted contribution is Le Tr q / (c + q), differentiated by the chain rule. */
VRC_FN float3 vrc_ms_nee_medium(const vrc_scene* s, __global const vrc_light* l, float pmf, float3 p, float3 d,
                                float g, int medium, float u1, float u2, float3* grad) {
  const int isotropic = vrc_hg_is_isotropic(g);
  grad[0] = grad[1] = grad[2] = (float3)(0.0f);
  float3 wi;
  float r;
  vrc_dual f;
  float scale = 1.0f / pmf;
  int clamped = 0;
  int infinite = l->type == VRC_LIGHT_DIRECTIONAL, area_light = l->type == VRC_LIGHT_AREA;
  if (infinite) {
    wi = -vrc_f3(l->direction);
    r = INFINITY;
    f = vrc_phase_term(d, wi, 1.0f, g, isotropic, 1, 0.0f);
  } else {
    float3 y = vrc_f3(l->position);
    __global const vrc_triangle* tri = area_light ? &s->tris[l->triangle] : 0;
    if (area_light) y = vrc_sample_triangle(u1, u2, vrc_f3(tri->v0), vrc_f3(tri->e1), vrc_f3(tri->e2));
    float3 v = y - p;
    float len = length(v);
    /* Within the float32 resolution of the points the distance is clamped (vrc_light_distance, a
     * finite value): the clamped connection's gradient is left out. */
    r = vrc_light_distance(v, p, y);
    clamped = len < r;
    wi = v / r;
    vrc_dual profile = area_light ? vrc_area_cosine_term(vrc_triangle_normal(tri), wi, r)
                                  : vrc_emission_profile_term(l->type, vrc_f3(l->direction), wi, r, l->cutoff,
                                                              l->beam, l->inv_transition);
    if (profile.v <= 0.0f) return (float3)(0.0f);
    f = vrc_dual_mul(vrc_dual_mul(vrc_phase_term(d, wi, r, g, isotropic, 0, 0.0f), vrc_inv_r2_term(wi, r)), profile);
    if (area_light) {
      float area = 0.5f * length(cross(vrc_f3(tri->e1), vrc_f3(tri->e2)));
      float c = pmf / area, den = c + f.v;
      f = vrc_dual_chain(f, f.v / den, c / (den * den), -2.0f * c / (den * den * den));
      scale = 1.0f;
    }
  }
  if (f.v <= 0.0f) return (float3)(0.0f);
  float3 tau, dtau[3];
  float short_by = area_light ? vrc_leave_tmin(&s->tris[l->triangle], wi)
                              : vrc_point_light_clearance(p, vrc_f3(l->position), r);
  if (!vrc_optical_depth(s, p, wi, r, infinite, short_by, medium, &tau, dtau)) return (float3)(0.0f);
  float3 tr_I = vrc_exp3(-tau) * vrc_f3(l->intensity) * scale;
  if (clamped) return f.v * tr_I;
  grad[0] = (f.g - f.v * dtau[0]) * tr_I.x;
  grad[1] = (f.g - f.v * dtau[1]) * tr_I.y;
  grad[2] = (f.g - f.v * dtau[2]) * tr_I.z;
  return f.v * tr_I;
}

/* NEE at a diffuse surface point x of triangle tri (shading normal ns), as in pt.cl: value only. The
 * ray leaves x itself past the rounding of tri's plane (vrc_leave_tmin). */
VRC_FN float3 vrc_ms_nee_surface(const vrc_scene* s, __global const vrc_light* l, float pmf, float3 x,
                                 __global const vrc_triangle* tri, float3 ns, float3 albedo, int medium, float u1,
                                 float u2, vrc_rng* rng) {
  vrc_light_sample ls = vrc_sample_light(s, l, x, u1, u2);
  float cos_i = dot(ns, ls.wi);
  if (cos_i <= 0.0f || vrc_max3(ls.L) <= 0.0f) return (float3)(0.0f);
  float bsdf_pdf = cos_i * VRC_INV_PI;
  float w = ls.pdf > 0.0f ? vrc_balance(pmf * ls.pdf, bsdf_pdf) : 1.0f;
  float dist = vrc_shadow_length(s, l, &ls, x);
  float3 tr_l = vrc_transmittance_from(s, x, ls.wi, vrc_leave_tmin(tri, ls.wi), dist, medium, rng);
  return albedo * (VRC_INV_PI * cos_i) * ls.L * tr_l * (w / pmf);
}

/* One walk from x (in `medium`) along the first direction d: the Lm sample (RGB), and its
 * translation gradient per channel in grad[3]. */
VRC_FN float3 vrc_ms_walk(const vrc_scene* s, float3 o, float3 d, int medium, vrc_rng* rng, int max_depth,
                          int equiangular, float3* grad) {
  const int light_count = s->info->light_count;
  float3 L = (float3)(0.0f), beta = (float3)(1.0f);
  grad[0] = grad[1] = grad[2] = (float3)(0.0f);
  int depth = 0, crossings = 0;
  int translating = 1;    /* no surface vertex yet: the vertices move with x */
  int surface_v1 = 0;     /* the first vertex after x is a surface */
  float tmin = 0.0f;
  float prev_pdf = 0.0f;  /* solid-angle pdf of the last sampled direction */
  float travelled = 0.0f; /* distance from the last vertex to the current ray origin */

  for (;;) {
    vrc_hit hit = vrc_intersect(s, o, d, tmin, INFINITY);
    if (hit.tri < 0) medium = -1; /* every medium is bounded: a miss means we have left them all */

    if (medium >= 0) {
      __global const vrc_medium* M = &s->media[medium];
      float g = M->g, tmax = hit.t;
      if (depth >= max_depth) {
        beta *= vrc_tr_segment(s, medium, o, d, 0.0f, tmax, rng);
      } else {
        vrc_free_flight f = vrc_sample_free_flight(s, medium, o, d, tmax, rng);
        const bool scatter = f.scatter;
        const float ta = f.t, pdf_a = f.pdf;
        const float3 tr_a = f.tr;
        const float3 sigma_s = f.sigma_s;
        if (light_count > 0) {
          float pmf;
          __global const vrc_light* l = &s->lights[vrc_pick_light(s, vrc_rng_float(rng), &pmf)];
          float u1 = vrc_rng_float(rng), u2 = vrc_rng_float(rng);
          /* Light connections on this segment: distance along d, weight of the value (before the
           * connection) and weight of the gradient. The gradient uses the distance-sampled vertex
           * alone (weight 1 / pdf_a), whichever technique estimates the value. */
          float tt[2];
          float3 wv[2], wg[2];
          int m = 0;
          if (scatter) {
            tt[0] = ta;
            wv[0] = wg[0] = tr_a * sigma_s / pdf_a;
            m = 1;
          }
          if (equiangular && vrc_light_is_point_like(l->type)) {
            float3 y = vrc_f3(l->position);
            vrc_equiangular e =
                vrc_equiangular_setup(o, d, y, tmax, fmax(VRC_ULP * fmax(vrc_mag3(o), vrc_mag3(y)), 1e-18f));
            if (scatter) wv[0] = tr_a * sigma_s / (pdf_a + vrc_equiangular_pdf(&e, ta));
            float tb = vrc_equiangular_sample(&e, u1);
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
            L += beta * wv[j] * vrc_ms_nee_medium(s, l, pmf, o + tt[j] * d, d, g, medium, u1, u2, gl);
            if (translating) {
              float3 k = beta * wg[j];
              grad[0] += gl[0] * k.x;
              grad[1] += gl[1] * k.y;
              grad[2] += gl[2] * k.z;
            }
          }
        }
        if (scatter) {
          beta *= tr_a * sigma_s / pdf_a;
          o += ta * d;
          ++depth;
          float3 nd = vrc_sample_hg(vrc_rng_float(rng), vrc_rng_float(rng), d, g);
          prev_pdf = vrc_hg_eval(dot(d, nd), g);
          d = nd;
          tmin = 0.0f;
          travelled = 0.0f;
          crossings = 0;
          if (!vrc_russian_roulette_throughput(&beta, depth, VRC_MS_RR_DEPTH, rng)) break;
          continue;
        }
        float p_pass = f.p_pass;
        if (p_pass <= 0.0f || vrc_max3(tr_a) <= 0.0f) break;
        beta *= tr_a / p_pass;
      }
    }

    if (hit.tri < 0) break;
    __global const vrc_triangle* tri = &s->tris[hit.tri];
    float3 x = vrc_hit_point(tri, o, d, hit);
    if (tri->medium >= 0) { /* index-matched boundary: only the medium changes */
      travelled += hit.t;
      if (!vrc_cross_boundary(s, tri, x, d, &o, &medium, &tmin, &crossings)) break;
      continue;
    }

    float3 n = vrc_triangle_normal(tri);
    bool front = dot(d, n) < 0.0f;
    __global const vrc_material* mat = &s->materials[tri->material];
    /* depth 0: seen straight from x (Ls_lights); depth 1 after a surface v1: x <- v1 <- emitter (Ls_surf). */
    if (tri->light >= 0 && front && depth > 0 && !(depth == 1 && surface_v1)) {
      float w = prev_pdf > 0.0f ? vrc_balance(prev_pdf, vrc_area_light_pdf(s, tri, d, travelled + hit.t)) : 1.0f;
      L += beta * vrc_f3(mat->emission) * w;
    }
    float3 albedo = vrc_f3(mat->albedo);
    if (vrc_max3(albedo) <= 0.0f) break;
    if (++depth > max_depth) break;
    translating = 0;
    if (depth == 1) surface_v1 = 1;
    float3 ns = front ? n : -n;

    if (light_count > 0) {
      float pmf;
      __global const vrc_light* l = &s->lights[vrc_pick_light(s, vrc_rng_float(rng), &pmf)];
      float u1 = vrc_rng_float(rng), u2 = vrc_rng_float(rng);
      if (depth > 1) L += beta * vrc_ms_nee_surface(s, l, pmf, x, tri, ns, albedo, medium, u1, u2, rng);
    }

    float3 nd = vrc_sample_cosine_hemisphere(vrc_rng_float(rng), vrc_rng_float(rng), ns);
    prev_pdf = fmax(dot(ns, nd), 1e-8f) * VRC_INV_PI;
    beta *= albedo;
    o = x;
    d = nd;
    tmin = vrc_leave_tmin(tri, nd);
    travelled = 0.0f;
    crossings = 0;
    if (!vrc_russian_roulette_throughput(&beta, depth, VRC_MS_RR_DEPTH, rng)) break;
  }
  return L;
}

/* Arguments as vrc_single_scatter (ss.cl), plus max_depth (interactions after x) and equiangular
 * (1: point-like lights' value by the equiangular + distance segment estimator; 0: plain NEE; the
 * gradient is the same). Outputs: value
 * float4 per point; gradient 3 float4 per point (d/dx d/dy d/dz of R, G, B); metric 2 float4 per
 * point: (sum_k |luminance grad_k| / n, 0, 0, 0), (0, 0, 0, 0). */
__kernel void vrc_multiple_scatter(VRC_SCENE_PARAMS,
                                   __global const float4* points, __global const float4* directions,
                                   int has_directions, int count, int samples, uint seed, __global float4* out_value,
                                   __global float4* out_gradient, __global float4* out_metric, int max_depth,
                                   int equiangular, int sh_order) {
  int i = get_global_id(0);
  if (i >= count) return;
  vrc_scene s = vrc_scene_make(VRC_SCENE_ARGS);
  float3 x = points[i].xyz;
  float3 value = (float3)(0.0f);
  float3 grad[3] = {(float3)(0.0f), (float3)(0.0f), (float3)(0.0f)};
  float grad_abs = 0.0f;
  const float3 lum = (float3)(0.2126f, 0.7152f, 0.0722f);
  int medium = vrc_locate_medium(&s, x);
  if (sh_order > 0) vrc_sh_out_zero(sh_order, i, out_value, out_gradient);
  /* Outside every medium nothing scatters, and without lights nothing shines: Lm is 0. */
  if (medium >= 0 && info->light_count > 0 && samples > 0) {
    /* Without directions the quantity is direction-free: the first direction is uniform. */
    float g0 = has_directions ? media[medium].g : 0.0f;
    float3 omega = has_directions ? normalize(directions[i].xyz) : (float3)(0.0f, 0.0f, 1.0f);
    const float inv_n = 1.0f / (float)samples;
    const uint salted = seed ^ VRC_STREAM_MS;  /* independent of the single-scattering samples */
    unsigned int key = (unsigned int)vrc_splitmix64(((vrc_ulong)salted << 32) ^ (vrc_ulong)i);
    for (int k = 0; k < samples; ++k) {
      vrc_rng rng = vrc_rng_seed((vrc_ulong)i, (vrc_ulong)k, (vrc_ulong)salted);
      float u1 = vrc_stratified(k, samples, key, 0, &rng), u2 = vrc_stratified(k, samples, key, 1, &rng);
      /* SH: the incident radiance of every direction, the query's direction favoured
       * (vrc_sh_sample_direction); otherwise phase sampling toward omega. */
      float pdf_sh = 0.0f;
      float3 wi = sh_order > 0 ? vrc_sh_sample_direction(k, samples, u1, u2, omega, g0, has_directions, &pdf_sh)
                               : vrc_sample_hg(u1, u2, omega, g0);
      float3 gk[3];
      float3 v = vrc_ms_walk(&s, x, wi, medium, &rng, max_depth, equiangular, gk);
      /* Never let one bad sample poison a record: drop it (value and gradient together). */
      if (!vrc_finite3(v) || !vrc_finite3(gk[0]) || !vrc_finite3(gk[1]) || !vrc_finite3(gk[2])) continue;
      if (sh_order > 0) {
        /* The walk leaves out the phase function at x: its value is L_in(wi), over the pdf. */
        if (!(pdf_sh > 0.0f)) continue;
        const float w = inv_n / pdf_sh;
        float3 gw[3] = {gk[0] * w, gk[1] * w, gk[2] * w};
        vrc_sh_accumulate(sh_order, i, wi, v * w, gw, 0.0f, out_value, out_gradient);
      }
      value += v * inv_n;
      grad[0] += gk[0] * inv_n;
      grad[1] += gk[1] * inv_n;
      grad[2] += gk[2] * inv_n;
      grad_abs += length(lum.x * gk[0] + lum.y * gk[1] + lum.z * gk[2]) * inv_n;
    }
  }
  if (sh_order <= 0) {
    out_value[i] = (float4)(value, 0.0f);
    out_gradient[3 * i + 0] = (float4)(grad[0], 0.0f);
    out_gradient[3 * i + 1] = (float4)(grad[1], 0.0f);
    out_gradient[3 * i + 2] = (float4)(grad[2], 0.0f);
  }
  out_metric[2 * i] = (float4)(grad_abs, 0.0f, 0.0f, 0.0f);
  out_metric[2 * i + 1] = (float4)(0.0f);
}
