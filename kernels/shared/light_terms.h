/* The factors of the single-scattering integrand, each with its gradient with respect to the
 * shading point x (ARCHITECTURE.md section 1), shared by the kernels (FP32) and the FP64 host
 * reference. Conventions: y is the light point, r = |y - x|, wi = (y - x) / r points to the light,
 * omega is the travel direction of the camera ray (so the phase cosine is dot(omega, wi)).
 * Moving x changes wi: grad_x wi = -(I - wi wi^T) / r. */
#ifndef VRC_SHARED_LIGHT_TERMS_H
#define VRC_SHARED_LIGHT_TERMS_H
#include "shared/phase.h"
#include "shared/real.h"

/* A scalar and its gradient with respect to x. */
typedef struct {
  vrc_real v;
  vrc_real3 g;
} vrc_dual;

VRC_FN vrc_dual vrc_dual_make(vrc_real v, vrc_real3 g) {
  vrc_dual d;
  d.v = v;
  d.g = g;
  return d;
}

VRC_FN vrc_dual vrc_dual_const(vrc_real v) { return vrc_dual_make(v, VRC_REAL3(0, 0, 0)); }

/* Product rule. */
VRC_FN vrc_dual vrc_dual_mul(vrc_dual a, vrc_dual b) { return vrc_dual_make(a.v * b.v, a.g * b.v + b.g * a.v); }

/* Geometry term of a point: 1 / r^2, gradient 2 wi / r^3. */
VRC_FN vrc_dual vrc_inv_r2_term(vrc_real3 wi, vrc_real r) {
  vrc_real inv_r2 = 1 / (r * r);
  return vrc_dual_make(inv_r2, wi * (2 * inv_r2 / r));
}

/* HG phase p(dot(omega, wi)); gradient -p'(c) (omega - c wi) / r. Direction-free (isotropic)
 * evaluation and fixed light directions (directional lights) have no gradient. */
VRC_FN vrc_dual vrc_phase_term(vrc_real3 omega, vrc_real3 wi, vrc_real r, vrc_real g, int isotropic,
                               int fixed_direction) {
  if (isotropic) return vrc_dual_const((vrc_real)VRC_INV_4PI);
  vrc_real c = dot(omega, wi);
  vrc_real p = vrc_hg_eval(c, g);
  if (fixed_direction) return vrc_dual_const(p);
  return vrc_dual_make(p, (omega - wi * c) * (-vrc_hg_dcos(c, g) / r));
}

/* Mitsuba 3 spot profile in terms of c = cos(angle to the axis): 1 inside the beam, linear in angle
 * down to 0 at the cutoff. */
VRC_FN vrc_real vrc_spot_profile(vrc_real c, vrc_real cos_cutoff, vrc_real cos_beam, vrc_real cutoff,
                                 vrc_real inv_transition) {
  if (c <= cos_cutoff) return 0;
  if (c >= cos_beam) return 1;
  return (cutoff - acos(c)) * inv_transition;
}

/* Angular emission profile of a point-like light toward x: 1 (point), max(0, a.w) (cosine),
 * spot profile (spot), with w = -wi the direction from the light to x; grad_x(a.w) = (a - w (a.w)) / r. */
VRC_FN vrc_dual vrc_emission_profile_term(int type, vrc_real3 axis, vrc_real3 wi, vrc_real r, vrc_real cos_cutoff,
                                          vrc_real cos_beam, vrc_real cutoff, vrc_real inv_transition) {
  if (type == VRC_LIGHT_POINT) return vrc_dual_const(1);
  vrc_real3 w = -wi;
  vrc_real c = dot(axis, w);
  vrc_real3 grad_c = (axis - w * c) * (1 / r);
  if (type == VRC_LIGHT_COSINE) return c > 0 ? vrc_dual_make(c, grad_c) : vrc_dual_const(0);
  vrc_real f = vrc_spot_profile(c, cos_cutoff, cos_beam, cutoff, inv_transition);
  if (c <= cos_cutoff || c >= cos_beam) return vrc_dual_const(f);
  /* d/dc (cutoff - acos c) = 1 / sqrt(1 - c^2) */
  return vrc_dual_make(f, grad_c * (inv_transition / sqrt(fmax(1 - c * c, (vrc_real)1e-12))));
}

/* Cosine at an area-light point with unit normal n: cos' = -n.wi (0 behind the one-sided emitter);
 * gradient (n - wi (wi.n)) / r. */
VRC_FN vrc_dual vrc_area_cosine_term(vrc_real3 n, vrc_real3 wi, vrc_real r) {
  vrc_real c = -dot(n, wi);
  if (c <= 0) return vrc_dual_const(0);
  return vrc_dual_make(c, (n - wi * dot(wi, n)) * (1 / r));
}

/* Unoccluded estimate of a light's contribution at x, for choosing lights in proportion to it:
 * power-like luminance times profile / r^2 times the attenuation through x's own medium
 * (sigma: its mean extinction), floored so that a light that can contribute is never impossible
 * to choose. Area lights use their centroid, with r^2 kept >= area so nearby ones are not overrated. */
VRC_FN vrc_real vrc_light_importance(int type, vrc_real luminance, vrc_real3 position, vrc_real3 axis,
                                     vrc_real cos_cutoff, vrc_real cos_beam, vrc_real cutoff, vrc_real inv_transition,
                                     vrc_real area, vrc_real3 x, vrc_real sigma, vrc_real r_min) {
  if (type == VRC_LIGHT_DIRECTIONAL) return luminance;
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
      vrc_emission_profile_term(type, axis, wi, r, cos_cutoff, cos_beam, cutoff, inv_transition).v;
  return luminance * profile / (r * r) * attenuation;
}

#endif
