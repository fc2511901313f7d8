/* Single scattering from lights at a batch of points: in-scattered radiance Ls(x, omega) (RGB) and
 * its gradient with respect to x (3 x RGB), from the same samples (ARCHITECTURE.md section 1).
 *
 * Each of the n samples of a point picks one light with probability proportional to its estimated
 * unoccluded contribution at that point (stratified over the n samples), then a point on it (area
 * lights: stratified over the triangle's area, so the sample points do not move with x), and adds
 * f / pdf and grad f / pdf, with grad f from the product rule over the factors of shared/light_terms.h
 * and the optical-depth gradient of vrc_optical_depth. Visibility is held constant. Everything but
 * the ray queries is the same source as the FP64 host reference (lib/render/single_scatter_fp64.cpp). */
#include "shared/types.h"
#include "shared/rng.h"
#include "shared/stratify.h"
#include "shared/light_terms.h"
#include "device/math.h"
#include "device/sampling.h"
#include "device/bvh.h"
#include "device/medium.h"
#include "device/lights.h"

VRC_FN float vrc_ss_importance(const vrc_scene* s, __global const vrc_light* l, float3 x, float sigma) {
  float area = 0.0f;
  float3 position = vrc_f3(l->position), axis = vrc_f3(l->direction);
  float lum = vrc_luminance(vrc_f3(l->intensity));
  if (l->type == VRC_LIGHT_AREA) {
    __global const vrc_triangle* tri = &s->tris[l->triangle];
    float3 e1 = vrc_f3(tri->e1), e2 = vrc_f3(tri->e2);
    float3 n = cross(e1, e2);
    area = 0.5f * length(n);
    axis = n / (2.0f * area);
    position = vrc_f3(tri->v0) + (e1 + e2) * (1.0f / 3.0f);
  }
  return vrc_light_importance(l->type, lum, position, axis, l->cos_cutoff, l->cos_beam, l->cutoff, l->inv_transition,
                              area, x, sigma, s->info->ray_epsilon);
}

__kernel void vrc_single_scatter(__constant const vrc_scene_info* info, __global const vrc_triangle* tris,
                                 __global const vrc_bvh_node* nodes, __global const vrc_material* materials,
                                 __global const vrc_medium* media, __global const vrc_light* lights,
                                 __global const float4* points, __global const float4* directions,
                                 int has_directions, int count, int samples, uint seed, __global float4* out_value,
                                 __global float4* out_gradient, __global float4* out_metric) {
  int i = get_global_id(0);
  if (i >= count) return;
  vrc_scene s;
  s.info = info;
  s.tris = tris;
  s.nodes = nodes;
  s.materials = materials;
  s.media = media;
  s.lights = lights;

  float3 x = points[i].xyz;
  float3 value = (float3)(0.0f);
  float3 grad[3] = {(float3)(0.0f), (float3)(0.0f), (float3)(0.0f)};
  /* For the valid-radius metrics, in luminance: the sum over samples of |grad f_k / pdf| and the
   * Hessian estimate. */
  float grad_abs = 0.0f;
  vrc_sym3 hess = vrc_sym3_zero();
  const float3 lum = (float3)(0.2126f, 0.7152f, 0.0722f);
  int medium = vrc_locate_medium(&s, x);
  /* Outside every medium nothing scatters: Ls is 0. */
  if (medium >= 0 && info->light_count > 0) {
    float g = media[medium].g;
    float3 omega = has_directions ? normalize(directions[i].xyz) : (float3)(0.0f, 0.0f, 1.0f);
    int isotropic = !has_directions || fabs(g) < VRC_HG_ISOTROPIC_EPS;
    float sigma = vrc_mean3(vrc_sigma_t(&s, medium));
    float total = 0.0f;
    for (int j = 0; j < info->light_count; ++j) total += vrc_ss_importance(&s, &lights[j], x, sigma);
    unsigned int key = (unsigned int)vrc_splitmix64(((vrc_ulong)seed << 32) ^ (vrc_ulong)i);
    for (int k = 0; k < samples && total > 0.0f; ++k) {
      vrc_rng rng = vrc_rng_seed((vrc_ulong)i, (vrc_ulong)k, (vrc_ulong)seed);
      float u_light = vrc_stratified(k, samples, key, 0, &rng);
      float u1 = vrc_stratified(k, samples, key, 1, &rng), u2 = vrc_stratified(k, samples, key, 2, &rng);
      /* Light j with probability importance_j / total. */
      float target = u_light * total, acc = 0.0f, q = 0.0f;
      int j = 0;
      for (; j < info->light_count; ++j) {
        q = vrc_ss_importance(&s, &lights[j], x, sigma);
        acc += q;
        if (target < acc && q > 0.0f) break;
      }
      if (j == info->light_count) continue; /* rounding at the top end: skip, an O(ulp) loss */
      __global const vrc_light* l = &lights[j];
      float pdf = q / total;

      float3 wi;
      float r;
      vrc_dual f;
      int infinite = l->type == VRC_LIGHT_DIRECTIONAL, area_light = l->type == VRC_LIGHT_AREA;
      if (infinite) {
        wi = -vrc_f3(l->direction);
        r = INFINITY;
        f = vrc_phase_term(omega, wi, 1.0f, g, isotropic, 1);
      } else {
        float3 y;
        vrc_dual profile;
        if (area_light) {
          __global const vrc_triangle* tri = &tris[l->triangle];
          float3 e1 = vrc_f3(tri->e1), e2 = vrc_f3(tri->e2);
          y = vrc_sample_triangle(u1, u2, vrc_f3(tri->v0), e1, e2);
          float3 n = cross(e1, e2);
          float area = 0.5f * length(n);
          pdf /= area;
          float3 v = y - x;
          r = fmax(length(v), info->ray_epsilon);
          wi = v / r;
          profile = vrc_area_cosine_term(n / (2.0f * area), wi, r);
        } else {
          y = vrc_f3(l->position);
          float3 v = y - x;
          r = fmax(length(v), info->ray_epsilon);
          wi = v / r;
          profile = vrc_emission_profile_term(l->type, vrc_f3(l->direction), wi, r, l->cos_cutoff, l->cos_beam,
                                              l->cutoff, l->inv_transition);
        }
        if (profile.v <= 0.0f) continue;
        f = vrc_dual_mul(vrc_dual_mul(vrc_phase_term(omega, wi, r, g, isotropic, 0), vrc_inv_r2_term(wi, r)), profile);
      }
      float3 tau, dtau[3];
      if (!vrc_optical_depth(&s, x, wi, r, infinite, area_light, medium, &tau, dtau)) continue;
      float3 tr_I = vrc_exp3(-tau) * vrc_f3(l->intensity) * (1.0f / (pdf * (float)samples));
      float3 v = f.v * tr_I;
      float3 g0 = (f.g - f.v * dtau[0]) * tr_I.x, g1 = (f.g - f.v * dtau[1]) * tr_I.y,
             g2 = (f.g - f.v * dtau[2]) * tr_I.z;
      if (!vrc_finite3(v) || !vrc_finite3(g0) || !vrc_finite3(g1) || !vrc_finite3(g2)) continue;
      value += v;
      grad[0] += g0;
      grad[1] += g1;
      grad[2] += g2;
      grad_abs += length(lum.x * g0 + lum.y * g1 + lum.z * g2);
      /* H(f Tr) = Tr [H_f - (g_f dtau^T + dtau g_f^T) + f (dtau dtau^T - H_tau)], with H_tau of a
       * single homogeneous segment at the connection's mean extinction, (tau / r) P / r (crossing
       * terms' derivatives neglected: this feeds a radius metric, not an estimate). */
      for (int c = 0; c < 3; ++c) {
        float3 dt = c == 0 ? dtau[0] : (c == 1 ? dtau[1] : dtau[2]);
        float w = vrc_channel(tr_I, c) * vrc_channel(lum, c);
        vrc_sym3 Hc = vrc_sym3_axpy(f.H, 1.0f, vrc_sym3_outer2(f.g, dt, -1.0f), 1.0f);
        Hc = vrc_sym3_axpy(Hc, 1.0f, vrc_sym3_outer(dt, f.v), 1.0f);
        if (!infinite) Hc = vrc_sym3_axpy(Hc, 1.0f, vrc_sym3_projector(wi, -f.v * vrc_channel(tau, c) / (r * r)), 1.0f);
        hess = vrc_sym3_axpy(hess, 1.0f, Hc, w);
      }
    }
  }
  out_value[i] = (float4)(value, 0.0f);
  out_gradient[3 * i + 0] = (float4)(grad[0], 0.0f);
  out_gradient[3 * i + 1] = (float4)(grad[1], 0.0f);
  out_gradient[3 * i + 2] = (float4)(grad[2], 0.0f);
  out_metric[2 * i] = (float4)(grad_abs, hess.xx, hess.yy, hess.zz);
  out_metric[2 * i + 1] = (float4)(hess.xy, hess.xz, hess.yz, 0.0f);
}
