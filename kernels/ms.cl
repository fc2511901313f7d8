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
 *  - the path tracer's walk (device/walk.h, with derivatives): free-flight distance sampling,
 *    diffuse surfaces with cosine-weighted continuation, Russian roulette from VRC_MS_RR_DEPTH
 *    interactions on, index-matched medium boundaries crossed;
 *  - counted (VRC_PATHS_MULTIPLE): NEE at every medium vertex v1, v2, ...; NEE at every surface
 *    vertex except v1 when v1 is a surface; emitters hit by a phase- or BSDF-sampled ray,
 *    MIS-weighted against NEE, except on the first segment from x (Ls_lights) and on the segment
 *    leaving a surface v1 (Ls_surf).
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
#include "device/walk.h"
#include "device/sh_accumulate.h"

/* Russian roulette from this many interactions after x on. */
#define VRC_MS_RR_DEPTH 5

/* Arguments as vrc_single_scatter (ss.cl), plus max_depth (interactions after x) and equiangular
 * (1: point-like lights' value by the equiangular + distance segment estimator; 0: plain NEE; the
 * gradient is the same). Outputs: value
 * float4 per point; gradient 3 float4 per point (d/dx d/dy d/dz of R, G, B); metric 2 float4 per
 * point: (sum_k |luminance grad_k| / n, 0, 0, 0), (0, 0, 0, 0). */
VRC_KERNEL void vrc_multiple_scatter(VRC_SCENE_PARAMS,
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
    vrc_path_limits lim = vrc_path_limits_make(max_depth, VRC_MS_RR_DEPTH);
    lim.paths = VRC_PATHS_MULTIPLE;
    lim.equiangular = equiangular;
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
      float3 v = vrc_walk(&s, x, wi, medium, &rng, lim, 0, gk);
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
