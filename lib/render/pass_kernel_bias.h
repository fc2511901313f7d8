// pm's kernel-radius bias (render/kernel_bias.h) pooled over a progressive render's passes
// (issue 29). One pass's estimate rests on two products of its quarters' steps, a noisy number
// where the bias is small beside the noise (its standard deviation over 16 passes was 2.4x its
// mean on cloud and cornell_aniso at 32^2); clipped at 0 and averaged pass by pass it read high
// there. It also weighs the steps by the pass's own image, whose bright noise comes with large
// steps (cloud: 8.0e-4 so, 1.24e-3 weighted by the reference); pooled, the weights are the mean
// image's. Passes share no photons and no rays, so the product of two passes' steps has E[D]^2
// as its mean too, and with n passes there are n (n - 1) / 2 such pairs beside each pass's own.
//
// For passes j of weight w_j (photons) with steps D_j and own products Q_j (E[Q_j] = E[D_j]^2),
// the mean image's step is sum_j w_j D_j / W, and its square's mean without the noise is
//   (sum_j w_j D_j)^2 - sum_j w_j^2 (D_j^2 - Q_j), over W^2:
// every pair of different passes, and each pass's own independent quarters for its diagonal term.
// A pass with another radius (pm's last pass may be resized) enters with its own step: the mean's
// bias is the passes' weighted mean bias.
//
// The multiple of the squared step: KernelBias::kStepToBias (7.5) is the fringe's, a bias that
// lives where the ball or disc reaches past a boundary (rho = E[D1 D2] / E[D1^2] ~ 0.7); smooth
// radiance has bias ~ r^2, rho = 0.5 and a multiple near 1 (cloud at 32^2: rho 0.52 over 12
// passes, the multiple the true bias asks 1.4; the fringe scenes 0.68-0.79 and 6.3-9.8). rho is
// measured from the pairs of different passes only, from kRhoPasses passes on (two passes' rho
// spread over 0.25-1.07 on camera_in_fog, four passes' over 0.56-0.81), and taken at rho + half a
// standard error (from bands of pixel rows): the multiple falls below 7.5 only where the passes
// show the radiance smooth.
#pragma once
#include <vector>

namespace vrc {

class PassKernelBias {
 public:
  // A pass of `weight` with its images (KernelBias::outer_step, inner_step, outer_step_product);
  // nothing is added, and false returned, when one is missing (empty) or their sizes differ from
  // each other's or the passes' so far.
  bool add(double weight, const std::vector<float>& outer_step, const std::vector<float>& inner_step,
           const std::vector<float>& outer_step_product);
  bool known() const { return weight_ > 0; }
  int passes() const { return passes_; }

  struct Estimate {
    double bias = -1;      // relMSE units, >= 0; -1: none
    double stderr_ = 0;    // from the spread of bands of pixel rows (KernelBias::band_standard_error)
    double rho = -1;       // E[D1 D2] / E[D1^2] from pairs of passes; -1: not measured
    double rho_stderr = 0;
    double multiple = 0;   // the squared step's multiple taken (multiple_for)
  };
  // The estimate for the mean image `rgb` (the b of lib/reference/image_metrics.h's weights).
  Estimate estimate(const std::vector<float>& rgb) const;

  // The multiple for a rho bound: KernelBias::kStepToBias at rho >= 1/sqrt 2 (or unknown, < 0),
  // else scaled as a bias c r^p scales it, (rho / (1 - rho))^2, with rho held at 0.5 or above.
  static double multiple_for(double rho_bound);
  static constexpr double kRhoBoundStderrs = 0.5;
  static constexpr int kRhoPasses = 8;

 private:
  // Per pixel channel: sum_j w_j D1_j, sum_j w_j D2_j, sum_j w_j^2 D1_j^2, sum_j w_j^2 D1_j D2_j,
  // sum_j w_j^2 Q_j.
  std::vector<double> outer_, inner_, outer_square_, outer_inner_, own_product_;
  double weight_ = 0, weight_square_ = 0;
  int passes_ = 0;
};

}  // namespace vrc
