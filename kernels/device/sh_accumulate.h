/* Point outputs of the kernels that project the incident radiance onto spherical harmonics
 * (ms.cl, ss_surfaces.cl with sh_order > 0; the basis is shared/sh.h). Layout for point i and
 * coefficient k of K = vrc_sh_count(order): out_value[i K + k] = (c_k of R, G, B, 0),
 * out_gradient[3 (i K + k) + c] = (d/dx, d/dy, d/dz of c_k of channel c, 0): with K = 1 the layout
 * of the RGB kernels. Each work item owns its point's slice, so the sums accumulate in place.
 * Built with -DVRC_SH_NO_GRADIENT (the caller reads no gradient: the radiance cache fits its
 * records' gradients to their neighbours) the gradients are neither formed nor stored. */
#ifndef VRC_DEVICE_SH_ACCUMULATE_H
#define VRC_DEVICE_SH_ACCUMULATE_H
#include "device/math.h"
#include "device/sampling.h"
#include "shared/phase.h"
#include "shared/sh.h"

/* Direction k of n for a projection at a point whose record was asked for toward omega (travel
 * direction; has_omega 0: none) in a medium of asymmetry g: three in four samples from HG about
 * omega (k % 4 != 0), the rest uniform over the sphere, u1, u2 stratified over all n. *pdf is the
 * balance heuristic's combined density (n_uniform / 4pi + n_hg p(omega . wi)) / n, so sum f / pdf / n
 * is an unbiased projection for every direction (the records stay valid for any camera). Toward
 * omega, which the query that placed the record and its neighbours read, the convolution gets at
 * most 4/3 of the variance of phase sampling, where uniform directions alone give the 4pi integral
 * of p^2 (5.7x at g = 0.7); toward other directions at most 4x that of uniform directions. Measured
 * on cornell_box_g07 at 512^2 (relMSE at order 4): uniform 0.0115, half and half 0.0030, three in four 0.0021; records toward the camera 0.0019. */
VRC_FN float3 vrc_sh_sample_direction(int k, int n, float u1, float u2, float3 omega, float g, int has_omega,
                                      float* pdf) {
  const int n_hg = has_omega ? n - (n + 3) / 4 : 0;  /* k % 4 != 0 */
  const float f_hg = (float)n_hg / (float)n, f_uniform = 1.0f - f_hg;
  float3 wi;
  if (n_hg > 0 && (k & 3) != 0) {
    wi = vrc_sample_hg(u1, u2, omega, g);
  } else {
    float c = 1.0f - 2.0f * u1, sn = sqrt(fmax(0.0f, 1.0f - c * c)), phi = 2.0f * VRC_PI * u2;
    wi = (float3)(sn * cos(phi), sn * sin(phi), c);
  }
  *pdf = f_uniform * VRC_INV_4PI + (n_hg > 0 ? f_hg * vrc_hg_eval(dot(omega, wi), g) : 0.0f);
  return wi;
}

VRC_FN void vrc_sh_out_zero(int order, int i, __global float4* out_value, __global float4* out_gradient) {
  const int K = vrc_sh_count(order);
  for (int k = 0; k < K; ++k) {
    out_value[i * K + k] = (float4)(0.0f);
    for (int c = 0; c < 3; ++c) out_gradient[3 * (i * K + k) + c] = (float4)(0.0f);
  }
}

/* Adds one sample: radiance v (RGB, already over its pdf and the sample count) arriving from the
 * unit direction wi, with its gradient g[c] per channel. inv_r = 0: wi is held fixed as x moves
 * (translated paths, ms.cl); inv_r = 1 / r: wi points at a fixed point at distance r, so it turns
 * with x (grad wi = -(I - wi wi^T) / r) and each Y_k(wi) with it (ss_surfaces.cl). */
VRC_FN void vrc_sh_accumulate(int order, int i, float3 wi, float3 v, const float3* g, float inv_r,
                              __global float4* out_value, __global float4* out_gradient) {
  const int K = vrc_sh_count(order);
  float Y[VRC_SH_MAX_COEFFS], dY[3 * VRC_SH_MAX_COEFFS];
#ifdef VRC_SH_NO_GRADIENT
  vrc_sh_eval(order, wi.x, wi.y, wi.z, Y);
#else
  vrc_sh_eval_with_gradient(order, wi.x, wi.y, wi.z, Y, inv_r > 0.0f ? dY : 0);
#endif
  for (int k = 0; k < K; ++k) {
    out_value[i * K + k] += (float4)(v * Y[k], 0.0f);
#ifndef VRC_SH_NO_GRADIENT
    float3 dYx = (float3)(0.0f);
    if (inv_r > 0.0f) {
      float3 d = (float3)(dY[3 * k], dY[3 * k + 1], dY[3 * k + 2]);
      dYx = -(d - wi * dot(wi, d)) * inv_r;
    }
    out_gradient[3 * (i * K + k) + 0] += (float4)(g[0] * Y[k] + v.x * dYx, 0.0f);
    out_gradient[3 * (i * K + k) + 1] += (float4)(g[1] * Y[k] + v.y * dYx, 0.0f);
    out_gradient[3 * (i * K + k) + 2] += (float4)(g[2] * Y[k] + v.z * dYx, 0.0f);
#endif
  }
}

#endif
