// What a query reads from spherical-harmonic records: for its medium's asymmetry g, the basis
// convolved with Henyey-Greenstein toward its direction (kernels/shared/sh_phase.h), so that a
// record's radiance toward w is sum_k basis[k] c_k (cache/record.h, extrapolate_sh).
#pragma once
#include <vector>
#include "math/vec3.h"

namespace vrc {

class ShConvolution {
 public:
  static constexpr int kMaxOrder = 8, kMaxCoefficients = 81;  // kernels/shared/sh.h
  // order 1..8; g per medium. Media with isotropic phase read band 0 alone.
  ShConvolution(int order, const std::vector<float>& medium_g);
  int order() const { return order_; }
  int coefficients() const { return (order_ + 1) * (order_ + 1); }
  // How many coefficients a query in `medium` reads (1 in an isotropic medium: the others weigh 0).
  int used(int medium) const;
  // basis[k] = band weight of k (g^l times the window) times Y_k(w), for k < used(medium); w is the
  // query's travel direction (unit).
  void basis(int medium, const vec3& w, float* basis) const;
  // The window strength chosen for a medium (sh_phase.h), for the stats.
  float window_strength(int medium) const { return strength_[medium]; }

 private:
  int order_;
  std::vector<float> strength_;
  std::vector<std::vector<float>> band_;  // per medium, per l
};

// The order the renderer picks when none is given: the smallest L with
// |g|^(L+1) <= tolerance^(2/3) for the most anisotropic cached medium, within [3, 8]. HG weighs
// the first band left out by |g|^(L+1); the cached components' incident radiance is smooth, so
// that band's own energy is already small, and the bound can be looser than the tolerance
// (|g|^(L+1) <= tolerance would give 8 at g = 0.7, where the error stops falling at order 4:
// cornell_box_g07 at 512^2). Measured at the default tolerance 0.05 (bound 0.136): g = 0.7 gets 5;
// g = 0.8 gets 8, which spot_forward_fog needs (rc/Mitsuba relMSE 0.0120 at order 6, 0.0071 at 8);
// a bound of sqrt(tolerance) gave it 6. Below 3 the truncation showed even at |g| = 0.5
// (backscatter_fog, g = -0.5, 64^2: relMSE 0.00054 at order 2, 0.00037 at 3, 0.00035 at 4), and
// order 3 costs little more than 1.
constexpr int kMinDefaultShOrder = 3;
int default_sh_order(float max_abs_g, float tolerance);

// The largest |g| among the media rc caches (|g| <= cache_max_g) that are not isotropic: what SH
// records must resolve (0: every cached medium is isotropic).
float max_cached_anisotropy(const std::vector<float>& g, float cache_max_g);
// rc's record order: 0 (RGB records) without an anisotropic cached medium or with sh_order = -1,
// else sh_order when given (> 0), else default_sh_order. The renderer and the planner's report
// both take it from here.
int rc_sh_order(float max_cached_anisotropy, int sh_option, float tolerance);
// The largest |g| rc caches: cache_max_g, lowered to what records resolve within the tolerance,
// |g|^(L+1) <= tolerance^(2/3) (default_sh_order's bound) for the order in use: sh_option when
// given, else the largest. Beyond it, records truncate the phase lobe visibly (g = 0.95 cached at
// order 8 read +4.6 % against pt, at orders 1 and 3 -9 %), so such media are path traced.
// sh_option = -1 (RGB records by request) keeps cache_max_g.
double cacheable_max_g(double cache_max_g, int sh_option, double tolerance);

}  // namespace vrc
