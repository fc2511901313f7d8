/* Real spherical harmonics up to order VRC_SH_MAX_ORDER, host (FP64, lib/math/fp64.h) and device.
 *
 * Orthonormal over the unit sphere (integral of Y_k Y_k' = delta), no Condon-Shortley phase,
 * index k = l (l + 1) + m for -l <= m <= l:
 *   Y_l0  = N_l0 Q_l^0(z)
 *   Y_lm  = sqrt(2) N_lm Q_l^m(z) C_m(x, y),   Y_l-m = sqrt(2) N_lm Q_l^m(z) S_m(x, y)   (m > 0)
 * with N_lm = sqrt((2l + 1) / 4pi (l - m)! / (l + m)!), Q_l^m = d^m P_l / dz^m (a polynomial in z:
 * the associated Legendre function without its (1 - z^2)^(m/2) factor) and C_m + i S_m = (x + iy)^m,
 * which carries that factor times cos(m phi), sin(m phi). Written so, every Y_k is a polynomial in
 * (x, y, z), and its Cartesian derivatives are plain recurrences (dQ_l^m/dz = Q_l^{m+1},
 * dC_m/dx = m C_{m-1}, ...): the gradient of a coefficient whose direction moves with x needs them.
 *
 * The radiance cache projects the incident radiance L_in(w) (w: the direction the light comes from,
 * toward its source) onto these; band l's energy sum_m c_lm^2 does not change under rotation. */
#ifndef VRC_SHARED_SH_H
#define VRC_SHARED_SH_H
#include "shared/common.h"
#include "shared/real.h"

#define VRC_SH_MAX_ORDER 8
#define VRC_SH_MAX_COEFFS ((VRC_SH_MAX_ORDER + 1) * (VRC_SH_MAX_ORDER + 1))

VRC_FN int vrc_sh_count(int order) { return (order + 1) * (order + 1); }
VRC_FN int vrc_sh_index(int l, int m) { return l * (l + 1) + m; }

/* Y_k at the unit direction (x, y, z) for k < vrc_sh_count(order) into Y; with dY non-null also the
 * Cartesian partial derivatives of the polynomial form, dY[3 k + a] = dY_k / dx_a (its tangential
 * part is the derivative on the sphere: project with I - w w^T). */
VRC_FN void vrc_sh_eval_with_gradient(int order, vrc_real x, vrc_real y, vrc_real z, vrc_real* Y, vrc_real* dY) {
  /* C_m, S_m for m = 0..order. */
  vrc_real C[VRC_SH_MAX_ORDER + 1], S[VRC_SH_MAX_ORDER + 1];
  C[0] = 1;
  S[0] = 0;
  for (int m = 1; m <= order; ++m) {
    C[m] = x * C[m - 1] - y * S[m - 1];
    S[m] = x * S[m - 1] + y * C[m - 1];
  }
  /* Q_l^m for all l, m (m <= l), column by column in m. */
  vrc_real Q[VRC_SH_MAX_ORDER + 1][VRC_SH_MAX_ORDER + 1];
  for (int m = 0; m <= order; ++m) {
    /* Q_m^m = (2m - 1)!!, Q_{m+1}^m = (2m + 1) z Q_m^m, then the Legendre recurrence in l. */
    vrc_real qmm = 1;
    for (int j = 1; j <= m; ++j) qmm *= (vrc_real)(2 * j - 1);
    for (int l = 0; l < m; ++l) Q[l][m] = 0;
    Q[m][m] = qmm;
    if (m + 1 <= order) Q[m + 1][m] = (vrc_real)(2 * m + 1) * z * qmm;
    for (int l = m + 2; l <= order; ++l)
      Q[l][m] = ((vrc_real)(2 * l - 1) * z * Q[l - 1][m] - (vrc_real)(l + m - 1) * Q[l - 2][m]) / (vrc_real)(l - m);
  }
  for (int l = 0; l <= order; ++l) {
    /* N_lm from N_l,m-1: the factorial ratio gains 1 / ((l + m)(l - m + 1)). */
    vrc_real norm = sqrt((vrc_real)(2 * l + 1) * (vrc_real)VRC_INV_4PI);
    for (int m = 0; m <= l; ++m) {
      if (m > 0) norm /= sqrt((vrc_real)((l + m) * (l - m + 1)));
      vrc_real n = norm * (m > 0 ? (vrc_real)1.41421356237309504880 : (vrc_real)1);
      vrc_real q = Q[l][m], dq = m + 1 <= l ? Q[l][m + 1] : (vrc_real)0;
      int kp = vrc_sh_index(l, m), kn = vrc_sh_index(l, -m);
      Y[kp] = n * q * C[m];
      if (m > 0) Y[kn] = n * q * S[m];
      if (!dY) continue;
      /* d/dx, d/dy of C_m and S_m; d/dz acts on Q alone. */
      vrc_real dCx = m > 0 ? (vrc_real)m * C[m - 1] : (vrc_real)0, dCy = m > 0 ? -(vrc_real)m * S[m - 1] : (vrc_real)0;
      vrc_real dSx = m > 0 ? (vrc_real)m * S[m - 1] : (vrc_real)0, dSy = m > 0 ? (vrc_real)m * C[m - 1] : (vrc_real)0;
      dY[3 * kp + 0] = n * q * dCx;
      dY[3 * kp + 1] = n * q * dCy;
      dY[3 * kp + 2] = n * dq * C[m];
      if (m > 0) {
        dY[3 * kn + 0] = n * q * dSx;
        dY[3 * kn + 1] = n * q * dSy;
        dY[3 * kn + 2] = n * dq * S[m];
      }
    }
  }
}

VRC_FN void vrc_sh_eval(int order, vrc_real x, vrc_real y, vrc_real z, vrc_real* Y) {
  vrc_sh_eval_with_gradient(order, x, y, z, Y, 0);
}

/* Band l's energy sum_m c_lm^2 of one channel's coefficients c (rotation invariant). */
VRC_FN vrc_real vrc_sh_band_energy(const vrc_real* c, int l) {
  vrc_real e = 0;
  for (int m = -l; m <= l; ++m) e += c[vrc_sh_index(l, m)] * c[vrc_sh_index(l, m)];
  return e;
}

#endif
