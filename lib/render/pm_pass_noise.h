// pm's noise from one pass (issue 29): what a second pass's spread would tell, from the halves the
// pass already has, so that auto can predict pm's time to a target after its first pass
// (render/auto_choice.h) instead of racing a second.
//
// A pixel's photon estimate is a sum over (camera ray, photon) pairs. Split the rays into even and
// odd (R0, R1) and the photon paths into even and odd (P0, P1), and let X_ab be the estimate of the
// quarter (R_a, P_b), scaled to the whole (render/kernel_bias.h's quarters): the pixel is F = the
// mean of the four. By the Hoeffding decomposition X_ab = mu + r_a + p_b + i_ab with uncorrelated
// parts (a ray effect, a photon effect, what depends on both), so
//   Var F = var(r) / 2 + var(p) / 2 + var(i) / 4,
// and the three contrasts C_R = (X00 + X01 - X10 - X11) / 2, C_P = (X00 + X10 - X01 - X11) / 2,
// C_I = (X00 - X01 - X10 + X11) / 2 have E[C_R^2] = 2 var(r) + var(i), E[C_P^2] = 2 var(p) +
// var(i), E[C_I^2] = var(i): (C_R^2 + C_P^2 - C_I^2) / 4 is unbiased for Var F. With an odd number
// of rays per pixel the halves of the rays are unequal and only the photon halves are split:
// (X_0 - X_1)^2 / 4 then misses the rays' own part (one ray per pixel: the march points' noise).
// The path-traced surface term is independent of both: its variance from its first half of
// samples S1 against all of them S is (S - S1)^2.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>
#include "render/kernel_bias.h"

namespace vrc {

class PmPassNoise {
 public:
  PmPassNoise(size_t pixels, int spp);
  // A query of `pixel` from camera ray `sample`, with weight w (over the pixel's rays already),
  // whose own-radius sums are divided by `volume` (kernel_bias.h's add, at the own rung).
  void add(size_t pixel, int sample, const vec3& w, const LadderSums& s, double volume);
  // Per pixel channel, the pass's variance: the photon estimate's with the surface term's, from
  // the surface term `surface` and its first half of samples `surface_half` (empty: left out).
  std::vector<float> variance(const std::vector<float>& surface, const std::vector<float>& surface_half) const;
  // The relMSE noise of an image `rgb` whose per-pixel-channel variance is `variance`, as
  // PassAccumulator::rel_mse_estimate defines it (render/progressive.h, relative_variance). -1
  // without pixels.
  static double rel_mse(const std::vector<float>& rgb, const std::vector<double>& variance);
  // The same over the pixels `pixels` alone, their gather done: a random subset's is unbiased for
  // the image's (Integrator::early_noise).
  static double rel_mse_of(const std::vector<uint32_t>& pixels, const std::vector<float>& rgb,
                           const std::vector<float>& variance);
  // Per pixel channel, the photon estimate's variance (C_R^2 + C_P^2 - C_I^2) / 4 (may be < 0).
  std::vector<double> photon_variance() const;

 private:
  bool split_rays_;
  double scale_;  // a quarter to the whole: 2 for its photon half, 2 more for its ray half when split
  std::vector<double> quarter_[2][2];  // [ray half][photon half], 3 channels a pixel
};

}  // namespace vrc
