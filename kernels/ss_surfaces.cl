/* Single scattering from surfaces at a batch of points: the in-scattered radiance Ls_surf(x, omega)
 * (RGB) of light that left a light, was reflected once by a diffuse surface point y and scatters at
 * x toward omega, with its gradient with respect to x (3 x RGB) and the radius metrics, from the same
 * samples; same arguments and output layout as vrc_single_scatter (ss.cl), so the two components
 * add up (docs/single-scattering.md, "Single scattering from surfaces").
 *
 *   Ls_surf(x, omega) = integral over surface points y visible from x of
 *                       p(omega . wi) L_r(y) Tr(x <-> y) cos_y / r^2 dA(y),
 *   L_r(y) = albedo / pi * (direct irradiance at y from every light, through media),
 *
 * with wi = (y - x) / r and cos_y measured on the side of the (two-sided) surface that faces x. Light
 * emitted by surfaces seen from x is not part of it (that is single scattering from lights); the
 * reflection by emitters of light from other lights is.
 *
 * Sample k of n (stratified over the n samples as in ss.cl: dimensions 0, 1 the direction, 2 the
 * light, 3, 4 the point on it): a direction wi from the phase function about omega (uniform over the
 * sphere when isotropic), the first surface y along it (medium boundaries are walked through), one
 * next-event estimate of L_r(y) (a light chosen by vrc_light_choose; a point on it,
 * vrc_sample_light; shadow ray through media; no MIS: a single light-sampling estimate is unbiased),
 * and f / pdf_area with f = p L_r Tr cos_y / r^2, pdf_area = pdf_omega(wi) cos_y / r^2 (so the value
 * is p L_r Tr / pdf_omega).
 *
 * Gradient: in the area domain, y held fixed (so visibility is held constant, like ss.cl) and L_r(y)
 * constant in x (diffuse: the radiance reflected toward x does not depend on x):
 *   grad f = L_r grad(p (1/r^2) cos_y Tr),
 * the factors of shared/light_terms.h and the optical-depth gradient of vrc_optical_depth, divided by
 * pdf_area (a constant: unbiased for the gradient of the expectation). What this leaves out are the
 * silhouette terms: where, seen from x, one surface occludes another (or a surface ends against the
 * empty background) with a different radiance behind its outline, moving x moves the outline.
 *
 * sh_order > 0 (anisotropic media, the radiance cache's spherical-harmonic records): the incident
 * radiance L_in(wi) = L_r Tr cos_y / r^2 / pdf_area (no phase function: the lookup applies it) is
 * projected onto the basis up to that order, directions from vrc_sh_sample_direction (uniform, and
 * with a direction also HG about it: the query's direction only guides the sampling), outputs as
 * device/sh_accumulate.h lays them out. In the area domain wi
 * turns with x, and so does each Y_k(wi): its gradient enters the coefficients' gradients. */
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
#include "device/light_choice.h"
#include "device/nee.h"
#include "device/ss_accumulate.h"
#include "device/ss_query.h"
#include "device/sh_accumulate.h"

/* The first surface (not a medium boundary) along x + t wi, t > 0: its triangle (-1: none), the
 * distance *t and the medium the ray is in when it gets there (boundaries crossed as in
 * vrc_optical_depth, so that the optical depth of the connection sees the same crossings). */
VRC_FN int vrc_first_surface(const vrc_scene* s, float3 x, float3 wi, int medium, float* t, int* medium_at) {
  float3 p = x;
  float travelled = 0.0f, tmin = 0.0f;
  for (int i = 0; i <= VRC_MAX_CROSSINGS; ++i) {
    vrc_hit hit = vrc_intersect(s, p, wi, tmin, INFINITY);
    if (hit.tri < 0) return -1;
    __global const vrc_triangle* tri = &s->tris[hit.tri];
    travelled += hit.t;
    if (tri->medium < 0) {
      *t = travelled;
      *medium_at = medium;
      return hit.tri;
    }
    medium = vrc_medium_after(s, tri, wi);
    p = vrc_hit_point(tri, p, wi, hit);
    tmin = vrc_leave_tmin(tri, wi);
  }
  return -1;
}

/* L_r(y) toward the side `ns` of surface triangle `tri` (ns: its unit normal on that side), from one
 * light sample: albedo / pi * cos_i * L_light * Tr / pmf, the walk's next-event estimate
 * (device/nee.h) without its MIS weight. `medium`: the medium on that side of y. */
VRC_FN float3 vrc_reflected_radiance(const vrc_scene* s, __global const vrc_triangle* tri, float3 y, float3 ns,
                                     int medium, float u_light, float u1, float u2, vrc_rng* rng) {
  float3 albedo = vrc_f3(s->materials[tri->material].albedo);
  if (vrc_max3(albedo) <= 0.0f) return (float3)(0.0f);
  float pmf;
  const vrc_light_query q = vrc_light_query_point(y, ns);
  const int chosen = vrc_light_choose(s, &q, u_light, &pmf);
  if (chosen < 0 || pmf <= 0.0f) return (float3)(0.0f);
  __global const vrc_light* l = &s->lights[chosen];
  float3 L = (float3)(0.0f);
  vrc_diffuse_nee(s, l, pmf, y, tri, ns, (float3)(1.0f), albedo, medium, u1, u2, 0, &L, rng);
  return L;
}

VRC_KERNEL void vrc_surface_scatter(VRC_SCENE_PARAMS,
                                  __global const float4* points, __global const float4* directions,
                                  int has_directions, int count, int samples, uint seed, __global float4* out_value,
                                  __global float4* out_gradient, __global float4* out_metric, int sh_order) {
  int i = get_global_id(0);
  if (i >= count) return;
  vrc_scene s = vrc_scene_make(VRC_SCENE_ARGS);

  vrc_ss_query q = vrc_ss_query_load(&s, points, directions, has_directions, i);
  /* Spherical harmonics hold the incident radiance of every direction: the phase function is left
   * to the lookup (here the constant 1/4pi, undone below), the direction only guides the sampling. */
  if (sh_order > 0) {
    q.isotropic = 1;
    q.eye_distance = 0.0f;
    vrc_sh_out_zero(sh_order, i, out_value, out_gradient);
  }
  const float3 x = q.x;
  const int medium = q.medium;
  vrc_ss_accum acc = vrc_ss_accum_zero();
  /* Outside every medium nothing scatters: Ls_surf is 0. Without lights no surface is lit. */
  if (medium >= 0 && info->light_count > 0) {
    const vrc_ulong stream = ((vrc_ulong)VRC_STREAM_SS_SURFACES << 32) | (vrc_ulong)seed;
    unsigned int key = (unsigned int)vrc_splitmix64((stream << 16) ^ vrc_splitmix64((vrc_ulong)i));
    for (int k = 0; k < samples; ++k) {
      vrc_rng rng = vrc_rng_seed((vrc_ulong)i, (vrc_ulong)k, stream);
      float u1 = vrc_stratified(k, samples, key, 0, &rng), u2 = vrc_stratified(k, samples, key, 1, &rng);
      float u_light = vrc_stratified(k, samples, key, 2, &rng);
      float v1 = vrc_stratified(k, samples, key, 3, &rng), v2 = vrc_stratified(k, samples, key, 4, &rng);

      /* The direction and its solid-angle density. */
      float3 wi;
      float pdf_omega;
      if (sh_order > 0) {
        wi = vrc_sh_sample_direction(k, samples, u1, u2, q.omega, q.g, has_directions && q.medium >= 0, &pdf_omega);
      } else if (q.isotropic) {
        float c = 1.0f - 2.0f * u1, sn = sqrt(fmax(0.0f, 1.0f - c * c)), phi = 2.0f * VRC_PI * u2;
        wi = (float3)(sn * cos(phi), sn * sin(phi), c);
        pdf_omega = VRC_INV_4PI;
      } else {
        wi = vrc_sample_hg(u1, u2, q.omega, q.g);
        pdf_omega = vrc_hg_eval(dot(q.omega, wi), q.g);
      }
      if (!(pdf_omega > 0.0f)) continue;

      float t;
      int medium_y;
      int hit = vrc_first_surface(&s, x, wi, medium, &t, &medium_y);
      if (hit < 0) continue;
      __global const vrc_triangle* tri = &tris[hit];
      float3 y = x + t * wi;
      float3 n = vrc_triangle_normal(tri);
      float3 ns = dot(n, wi) < 0.0f ? n : -n; /* the side facing x */
      float3 Lr = vrc_reflected_radiance(&s, tri, y, ns, medium_y, u_light, v1, v2, &rng);
      if (vrc_max3(Lr) <= 0.0f) continue;

      float r = fmax(t, VRC_ULP * fmax(vrc_mag3(x), vrc_mag3(y)));
      vrc_dual cos_y = vrc_area_cosine_term(ns, wi, r);
      if (cos_y.v <= 0.0f) continue;
      vrc_dual inv_r2 = vrc_inv_r2_term(wi, r);
      vrc_dual f = vrc_dual_mul(
          vrc_dual_mul(vrc_phase_term(q.omega, wi, r, q.g, q.isotropic, 0, q.eye_distance), inv_r2), cos_y);
      float pdf_area = pdf_omega * (inv_r2.v * cos_y.v);
      float3 tau, dtau[3];
      /* y is the first surface along wi: the connection stops just short of it (a block would be
       * rounding at a crossing; visibility is held, the sample is dropped). */
      if (!vrc_optical_depth(&s, x, wi, r, 0, vrc_leave_tmin(tri, wi), medium, &tau, dtau)) continue;
      const float weight = 1.0f / (pdf_area * (float)samples);
      if (!vrc_ss_accumulate(&acc, f, tau, dtau, Lr, weight, wi, r, 1) || sh_order <= 0) continue;
      /* f holds the isotropic phase 1/4pi: times 4pi, the sample is L_in(wi) over its pdf. */
      float3 v, gs[3];
      vrc_ss_sample(f, tau, dtau, Lr, 4.0f * VRC_PI * weight, &v, gs);
      vrc_sh_accumulate(sh_order, i, wi, v, gs, 1.0f / r, out_value, out_gradient);
    }
  }
  if (sh_order > 0)
    vrc_ss_accum_store_metric(&acc, i, out_metric);
  else
    vrc_ss_accum_store(&acc, i, out_value, out_gradient, out_metric);
}
