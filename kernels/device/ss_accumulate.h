/* Per-point accumulators of the single-scattering kernels (ss.cl: from lights; ss_surfaces.cl: from
 * surfaces) and their output layout. A sample is given as the factor product f (a vrc_dual: value,
 * gradient and Hessian with respect to x of everything but the transmittance), the optical depth tau
 * of its connection with the gradient dtau (vrc_optical_depth), the radiance it carries (RGB) and its
 * weight 1 / (pdf n); it adds
 *   value   f e^-tau L w,
 *   grad_c  (grad f - f dtau_c) e^-tau_c L_c w             (channel c),
 *   metric  |grad| and the Hessian, in luminance (kMetricFloats in lib/render/single_scatter.h).
 * Both kernels share this so their outputs mean the same and the radiance cache can add them.
 * Built with -DVRC_SS_NO_METRIC (the caller asked for no metric) the metric is not accumulated and
 * stored as 0, and the compiler drops the Hessians of the factor products with it. */
#ifndef VRC_DEVICE_SS_ACCUMULATE_H
#define VRC_DEVICE_SS_ACCUMULATE_H
#include "device/math.h"
#include "shared/light_terms.h"

typedef struct {
  float3 value;
  float3 grad[3];  /* grad[c]: d/dx, d/dy, d/dz of channel c */
  float grad_abs;  /* luminance: sum over samples of |grad f_k / pdf_k| / n */
  vrc_sym3 hess;   /* luminance Hessian estimate */
} vrc_ss_accum;

VRC_FN_INLINE vrc_ss_accum vrc_ss_accum_zero(void) {
  vrc_ss_accum a;
  a.value = (float3)(0.0f);
  a.grad[0] = a.grad[1] = a.grad[2] = (float3)(0.0f);
  a.grad_abs = 0.0f;
  a.hess = vrc_sym3_zero();
  return a;
}

/* Adds one sample (see the top of this file). `segment`: the connection ends at a point at distance r
 * along wi (a light point or a surface point), so tau's Hessian is approximated by that of one
 * homogeneous segment; 0 for directional connections (fixed direction, no such term). Returns false,
 * adding nothing, when the sample's value or gradient is not finite (the per-sample NaN guard). */
/* One sample's value v = f e^-tau L w and gradient g[c] (the top of this file); false when one of
 * them is not finite. */
VRC_FN_INLINE bool vrc_ss_sample(vrc_dual f, float3 tau, const float3* dtau, float3 radiance, float weight, float3* v,
                                 float3* g) {
  float3 tr_I = vrc_exp3(-tau) * radiance * weight;
  *v = f.v * tr_I;
  g[0] = (f.g - f.v * dtau[0]) * tr_I.x;
  g[1] = (f.g - f.v * dtau[1]) * tr_I.y;
  g[2] = (f.g - f.v * dtau[2]) * tr_I.z;
  return vrc_finite3(*v) && vrc_finite3(g[0]) && vrc_finite3(g[1]) && vrc_finite3(g[2]);
}

VRC_FN_INLINE bool vrc_ss_accumulate(vrc_ss_accum* a, vrc_dual f, float3 tau, const float3* dtau, float3 radiance,
                              float weight, float3 wi, float r, int segment) {
  const float3 lum = (float3)(0.2126f, 0.7152f, 0.0722f);
  float3 tr_I = vrc_exp3(-tau) * radiance * weight;
  float3 v, gs[3];
  if (!vrc_ss_sample(f, tau, dtau, radiance, weight, &v, gs)) return false;
  float3 g0 = gs[0], g1 = gs[1], g2 = gs[2];
  a->value += v;
  a->grad[0] += g0;
  a->grad[1] += g1;
  a->grad[2] += g2;
#ifndef VRC_SS_NO_METRIC
  a->grad_abs += length(lum.x * g0 + lum.y * g1 + lum.z * g2);
  /* H(f Tr) = Tr [H_f - (g_f dtau^T + dtau g_f^T) + f (dtau dtau^T - H_tau)], with H_tau of a
   * single homogeneous segment at the connection's mean extinction, (tau / r) P / r (crossing
   * terms' derivatives neglected: this feeds a radius metric, not an estimate). */
  for (int c = 0; c < 3; ++c) {
    float3 dt = c == 0 ? dtau[0] : (c == 1 ? dtau[1] : dtau[2]);
    float w = vrc_channel(tr_I, c) * vrc_channel(lum, c);
    vrc_sym3 Hc = vrc_sym3_axpy(f.H, 1.0f, vrc_sym3_outer2(f.g, dt, -1.0f), 1.0f);
    Hc = vrc_sym3_axpy(Hc, 1.0f, vrc_sym3_outer(dt, f.v), 1.0f);
    if (segment) Hc = vrc_sym3_axpy(Hc, 1.0f, vrc_sym3_projector(wi, -f.v * vrc_channel(tau, c) / (r * r)), 1.0f);
    a->hess = vrc_sym3_axpy(a->hess, 1.0f, Hc, w);
  }
#endif
  return true;
}

/* Writes point i's metric (2 float4: grad_abs, Hxx, Hyy, Hzz | Hxy, Hxz, Hyz, 0). */
VRC_FN_INLINE void vrc_ss_accum_store_metric(const vrc_ss_accum* a, int i, __global float4* out_metric) {
  out_metric[2 * i] = (float4)(a->grad_abs, a->hess.xx, a->hess.yy, a->hess.zz);
  out_metric[2 * i + 1] = (float4)(a->hess.xy, a->hess.xz, a->hess.yz, 0.0f);
}

/* Writes point i's results: value (float4 per point), gradient (3 float4: one per channel), metric. */
VRC_FN_INLINE void vrc_ss_accum_store(const vrc_ss_accum* a, int i, __global float4* out_value, __global float4* out_gradient,
                               __global float4* out_metric) {
  out_value[i] = (float4)(a->value, 0.0f);
  out_gradient[3 * i + 0] = (float4)(a->grad[0], 0.0f);
  out_gradient[3 * i + 1] = (float4)(a->grad[1], 0.0f);
  out_gradient[3 * i + 2] = (float4)(a->grad[2], 0.0f);
  vrc_ss_accum_store_metric(a, i, out_metric);
}

#endif
