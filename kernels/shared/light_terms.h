/* The factors of the single-scattering integrand, each with its gradient and Hessian with respect
 * to the shading point x (ARCHITECTURE.md section 1), shared by the kernels (FP32) and the FP64 host
 * reference. Conventions: y is the light point, r = |y - x|, wi = (y - x) / r points to the light,
 * w = -wi points from the light to x, P = I - wi wi^T, omega is the travel direction of the camera ray
 * (so the phase cosine is dot(omega, wi)). Moving x turns w: grad_x w = P / r. */
#ifndef VRC_SHARED_LIGHT_TERMS_H
#define VRC_SHARED_LIGHT_TERMS_H
#include "shared/phase.h"
#include "shared/real.h"

/* Symmetric 3x3 matrix. */
typedef struct {
  vrc_real xx, yy, zz, xy, xz, yz;
} vrc_sym3;

VRC_FN_INLINE vrc_sym3 vrc_sym3_zero(void) {
  vrc_sym3 m;
  m.xx = m.yy = m.zz = m.xy = m.xz = m.yz = 0;
  return m;
}

/* s * (a b^T + b a^T) / 2 ... written as the symmetric part of s a b^T, times 2: s (a b^T + b a^T). */
VRC_FN_INLINE vrc_sym3 vrc_sym3_outer2(vrc_real3 a, vrc_real3 b, vrc_real s) {
  vrc_sym3 m;
  m.xx = 2 * s * a.x * b.x;
  m.yy = 2 * s * a.y * b.y;
  m.zz = 2 * s * a.z * b.z;
  m.xy = s * (a.x * b.y + a.y * b.x);
  m.xz = s * (a.x * b.z + a.z * b.x);
  m.yz = s * (a.y * b.z + a.z * b.y);
  return m;
}

/* s a a^T */
VRC_FN_INLINE vrc_sym3 vrc_sym3_outer(vrc_real3 a, vrc_real s) { return vrc_sym3_outer2(a, a, s / 2); }

/* s (I - w w^T) */
VRC_FN_INLINE vrc_sym3 vrc_sym3_projector(vrc_real3 w, vrc_real s) {
  vrc_sym3 m = vrc_sym3_outer(w, -s);
  m.xx += s;
  m.yy += s;
  m.zz += s;
  return m;
}

/* a * sa + b * sb */
VRC_FN_INLINE vrc_sym3 vrc_sym3_axpy(vrc_sym3 a, vrc_real sa, vrc_sym3 b, vrc_real sb) {
  vrc_sym3 m;
  m.xx = a.xx * sa + b.xx * sb;
  m.yy = a.yy * sa + b.yy * sb;
  m.zz = a.zz * sa + b.zz * sb;
  m.xy = a.xy * sa + b.xy * sb;
  m.xz = a.xz * sa + b.xz * sb;
  m.yz = a.yz * sa + b.yz * sb;
  return m;
}

/* A scalar with its gradient and Hessian with respect to x. */
typedef struct {
  vrc_real v;
  vrc_real3 g;
  vrc_sym3 H;
} vrc_dual;

VRC_FN_INLINE vrc_dual vrc_dual_make(vrc_real v, vrc_real3 g, vrc_sym3 H) {
  vrc_dual d;
  d.v = v;
  d.g = g;
  d.H = H;
  return d;
}

VRC_FN_INLINE vrc_dual vrc_dual_const(vrc_real v) { return vrc_dual_make(v, VRC_REAL3(0, 0, 0), vrc_sym3_zero()); }

/* Product rule to second order: H(ab) = a H_b + b H_a + g_a g_b^T + g_b g_a^T. */
VRC_FN_INLINE vrc_dual vrc_dual_mul(vrc_dual a, vrc_dual b) {
  vrc_sym3 H = vrc_sym3_axpy(a.H, b.v, b.H, a.v);
  H = vrc_sym3_axpy(H, 1, vrc_sym3_outer2(a.g, b.g, 1), 1);
  return vrc_dual_make(a.v * b.v, a.g * b.v + b.g * a.v, H);
}

/* f(c) for c a dual, given f(c), f'(c), f''(c): chain rule to second order. */
VRC_FN_INLINE vrc_dual vrc_dual_chain(vrc_dual c, vrc_real f, vrc_real df, vrc_real d2f) {
  return vrc_dual_make(f, c.g * df, vrc_sym3_axpy(vrc_sym3_outer(c.g, d2f), 1, c.H, df));
}

/* Geometry term of a point: 1 / r^2; gradient 2 wi / r^3; Hessian 2 (4 wi wi^T - I) / r^4. */
VRC_FN_INLINE vrc_dual vrc_inv_r2_term(vrc_real3 wi, vrc_real r) {
  vrc_real inv_r2 = 1 / (r * r);
  vrc_sym3 H = vrc_sym3_projector(wi, -2 * inv_r2 * inv_r2);
  H = vrc_sym3_axpy(H, 1, vrc_sym3_outer(wi, 6 * inv_r2 * inv_r2), 1);
  return vrc_dual_make(inv_r2, wi * (2 * inv_r2 / r), H);
}

/* c = k . w for a fixed vector k: gradient P k / r = (k - c w) / r;
 * Hessian -(w g^T + g w^T) / r - c P / r^2. */
VRC_FN_INLINE vrc_dual vrc_cosine_to_x(vrc_real3 k, vrc_real3 w, vrc_real r) {
  vrc_real c = dot(k, w);
  vrc_real3 g = (k - w * c) * (1 / r);
  vrc_sym3 H = vrc_sym3_axpy(vrc_sym3_outer2(w, g, -1 / r), 1, vrc_sym3_projector(w, -c / (r * r)), 1);
  return vrc_dual_make(c, g, H);
}

/* HG phase p(dot(omega, wi)) = p(-omega . w). Direction-free (isotropic) evaluation does not depend
 * on x; nor does wi for directional lights (fixed_direction). eye_distance > 0: omega is not fixed
 * but the direction from an eye at that distance behind x (a camera ray), omega(x) = (x - eye) / d,
 * which adds (I - omega omega^T) wi / d to grad c (its second-order terms are neglected). */
VRC_FN_INLINE vrc_dual vrc_phase_term(vrc_real3 omega, vrc_real3 wi, vrc_real r, vrc_real g, int isotropic,
                               int fixed_direction, vrc_real eye_distance) {
  if (isotropic) return vrc_dual_const((vrc_real)VRC_INV_4PI);
  vrc_dual c = fixed_direction ? vrc_dual_const(dot(omega, wi)) : vrc_cosine_to_x(-omega, -wi, r);
  if (eye_distance > 0) c.g = c.g + (wi - omega * c.v) * (1 / eye_distance);
  return vrc_dual_chain(c, vrc_hg_eval(c.v, g), vrc_hg_dcos(c.v, g), vrc_hg_d2cos(c.v, g));
}

/* Mitsuba 3 spot profile of the angle to the axis, given as its cosine c and sine s (s = |axis x w|):
 * 1 inside the beam, linear in angle down to 0 at the cutoff. The angle is atan2(s, c), never a
 * comparison of cosines: in float32 cos(0.0125 deg) rounds to 1, so a cone that narrow (and the
 * transition of any cone under ~0.03 deg) would vanish, while s keeps full relative precision at
 * small angles. cutoff and beam in radians. */
VRC_FN_INLINE vrc_real vrc_spot_profile(vrc_real c, vrc_real s, vrc_real cutoff, vrc_real beam, vrc_real inv_transition) {
  vrc_real angle = atan2(s, c);
  if (angle >= cutoff) return 0;
  if (angle <= beam) return 1;
  return (cutoff - angle) * inv_transition;
}

/* Angular emission profile of a point-like light toward x: 1 (point), max(0, a.w) (cosine), the
 * spot profile of the angle between a and w (spot). */
VRC_FN_INLINE vrc_dual vrc_emission_profile_term(int type, vrc_real3 axis, vrc_real3 wi, vrc_real r, vrc_real cutoff,
                                          vrc_real beam, vrc_real inv_transition) {
  if (type == VRC_LIGHT_POINT) return vrc_dual_const(1);
  vrc_dual c = vrc_cosine_to_x(axis, -wi, r);
  if (type == VRC_LIGHT_COSINE) return c.v > 0 ? c : vrc_dual_const(0);
  vrc_real s = length(cross(axis, wi));
  vrc_real f = vrc_spot_profile(c.v, s, cutoff, beam, inv_transition);
  if (f <= 0 || f >= 1) return vrc_dual_const(f);
  /* d/dc (cutoff - acos c) = (1 - c^2)^(-1/2) = 1 / s; d2/dc2 = c (1 - c^2)^(-3/2) */
  s = fmax(s, (vrc_real)1e-6);
  return vrc_dual_chain(c, f, inv_transition / s, inv_transition * c.v / (s * s * s));
}

/* Cosine at an area-light point with unit normal n: cos' = -n.wi = n.w (0 behind the one-sided
 * emitter). */
VRC_FN_INLINE vrc_dual vrc_area_cosine_term(vrc_real3 n, vrc_real3 wi, vrc_real r) {
  vrc_dual c = vrc_cosine_to_x(n, -wi, r);
  return c.v > 0 ? c : vrc_dual_const(0);
}

/* Sample-count multiplier at x for the area-light triangle (v0, v0 + e1, v0 + e2) of area A, x
 * being h from its plane and c from its centroid: sampling the light by area, the variance of
 * single scattering grows like A / h^2 near the emitter (the 1/r^2 of the solid-angle conversion:
 * one sample close below the light can weigh 1000 times the mean), so points nearer than sqrt(A)/2
 * get up to 16 times the samples. It depends on x alone, so the estimate stays unbiased. */
VRC_FN_INLINE int vrc_area_light_sample_boost(vrc_real3 x, vrc_real3 v0, vrc_real3 e1, vrc_real3 e2) {
  vrc_real3 n = cross(e1, e2);
  vrc_real twice_area = length(n), area = (vrc_real)0.5 * twice_area;
  vrc_real h = fabs(dot(x - v0, n)) / twice_area, c = length(x - (v0 + (e1 + e2) * ((vrc_real)1 / 3)));
  if (c > 2 * sqrt(area)) return 1;
  vrc_real b = (vrc_real)0.25 * area / fmax(h * h, (vrc_real)1e-12 * area);
  return (int)fmin((vrc_real)16, fmax((vrc_real)1, b));
}

/* Unoccluded estimate of a light's contribution at x, for choosing lights in proportion to it:
 * power-like luminance times profile / r^2 times the attenuation through x's own medium
 * (sigma: its mean extinction, capped so no estimate underflows to an impossible choice). Area
 * lights use their centroid, with r^2 kept >= area so nearby ones are not overrated, and a cosine
 * floor so a light seen edge-on from its centroid stays possible. */
VRC_FN_INLINE vrc_real vrc_light_importance(int type, vrc_real luminance, vrc_real3 position, vrc_real3 axis,
                                     vrc_real cutoff, vrc_real beam, vrc_real inv_transition,
                                     vrc_real area, vrc_real3 x, vrc_real sigma, vrc_real r_min) {
  if (type == VRC_LIGHT_DIRECTIONAL) return luminance;
  /* The constant environment in-scatters its radiance from the whole sphere: 4 pi times it on the
   * point lights' scale (theirs leaves out the phase function's 1 / 4 pi), unattenuated. */
  if (type == VRC_LIGHT_CONSTANT) return 4 * VRC_PI * luminance;
  vrc_real3 v = position - x;
  vrc_real r = fmax(length(v), r_min);
  vrc_real3 wi = v * (1 / r);
  vrc_real attenuation = exp(-fmin(sigma * r, (vrc_real)40));
  if (type == VRC_LIGHT_AREA) {
    /* axis holds the emitter normal; one-sided: nothing reaches points behind its plane. */
    vrc_real c = -dot(axis, v);
    if (c <= -r_min) return 0;
    return luminance * area * fmax(c / r, (vrc_real)0.05) / fmax(r * r, area) * attenuation;
  }
  vrc_real profile =
      vrc_emission_profile_term(type, axis, wi, r, cutoff, beam, inv_transition).v;
  return luminance * profile / (r * r) * attenuation;
}

#endif
