/* The Henyey-Greenstein phase function applied to spherical-harmonic incident radiance (host and
 * device; the basis is shared/sh.h). By Funk-Hecke, convolving with a zonal kernel multiplies band l
 * by the kernel's Legendre coefficient; HG's is g^l in the orthonormal basis, so
 *   Li(x, w) = integral p(w . w') L_in(w') dw' = sum_lm g^l c_lm Y_lm(w)
 * (w: the camera ray's travel direction, w': toward the light's source; shared/phase.h's cosine).
 *
 * Truncated at order L this is the convolution of L_in with the truncated kernel
 * K_L(t) = sum_{l <= L} (2l + 1) / 4pi g^l P_l(t), which rings (negative lobes) when g^(L+1) is not
 * small. The window multiplies band l by a Hann taper, w_l = ((1 + cos(pi l / (L + 1))) / 2)^s, with
 * the smallest strength s (steps of 1/8 up to 8) for which K_L's most negative value is at most 1 %
 * of its peak (vrc_sh_window_strength); s = 0 (no window) wherever the truncation does not ring, so
 * weak anisotropy loses nothing. A kernel without negative lobes keeps the convolution of a
 * nonnegative L_in nonnegative; what noise in the coefficients leaves below 0 is clamped at lookup. */
#ifndef VRC_SHARED_SH_PHASE_H
#define VRC_SHARED_SH_PHASE_H
#include "shared/sh.h"

/* Band l's weight: HG's zonal coefficient g^l times the window of strength s for order L. */
VRC_FN vrc_real vrc_sh_hg_band(int l, int order, vrc_real g, vrc_real strength) {
  vrc_real gl = 1;
  for (int j = 0; j < l; ++j) gl *= g;
  if (strength <= 0) return gl;
  vrc_real hann = (vrc_real)0.5 * (1 + cos((vrc_real)VRC_PI * (vrc_real)l / (vrc_real)(order + 1)));
  return gl * pow(hann, strength);
}

/* The truncated, windowed kernel K_L(t) = sum_l (2l + 1) / 4pi band_l P_l(t). */
VRC_FN vrc_real vrc_sh_hg_kernel(vrc_real t, int order, vrc_real g, vrc_real strength) {
  vrc_real p_prev = 1, p = t, k = (vrc_real)VRC_INV_4PI;
  for (int l = 1; l <= order; ++l) {
    k += (vrc_real)(2 * l + 1) * (vrc_real)VRC_INV_4PI * vrc_sh_hg_band(l, order, g, strength) * p;
    vrc_real next = ((vrc_real)(2 * l + 1) * t * p - (vrc_real)l * p_prev) / (vrc_real)(l + 1);
    p_prev = p;
    p = next;
  }
  return k;
}

/* K_L's most negative value over [-1, 1] relative to its peak (0 where it has none), on 513 cosines. */
VRC_FN vrc_real vrc_sh_hg_ringing(int order, vrc_real g, vrc_real strength) {
  vrc_real lo = 0, hi = 0;
  for (int i = 0; i <= 512; ++i) {
    vrc_real k = vrc_sh_hg_kernel(-1 + (vrc_real)i / 256, order, g, strength);
    lo = fmin(lo, k);
    hi = fmax(hi, k);
  }
  return hi > 0 ? -lo / hi : 0;
}

/* The window strength for order L and asymmetry g (see the top of this file). */
VRC_FN vrc_real vrc_sh_window_strength(int order, vrc_real g) {
  vrc_real best = 0, best_ringing = vrc_sh_hg_ringing(order, g, 0);
  for (int i = 0; i <= 64 && best_ringing > (vrc_real)0.01; ++i) {
    vrc_real s = (vrc_real)i / 8, r = vrc_sh_hg_ringing(order, g, s);
    if (r < best_ringing) {
      best = s;
      best_ringing = r;
    }
    if (r <= (vrc_real)0.01) break;
  }
  return best;
}

#endif
