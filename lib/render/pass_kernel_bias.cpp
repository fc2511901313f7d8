#include "render/pass_kernel_bias.h"

#include <algorithm>
#include <cmath>
#include "render/kernel_bias.h"

namespace vrc {

bool PassKernelBias::add(double weight, const std::vector<float>& outer_step, const std::vector<float>& inner_step,
                         const std::vector<float>& outer_step_product) {
  const size_t n = outer_step.size();
  if (!(weight > 0) || n == 0 || inner_step.size() != n || outer_step_product.size() != n) return false;
  if (passes_ > 0 && n != outer_.size()) return false;
  for (auto* v : {&outer_, &inner_, &outer_square_, &outer_inner_, &own_product_})
    if (passes_ == 0) v->assign(n, 0.0);
  const double w2 = weight * weight;
  for (size_t i = 0; i < n; ++i) {
    const double d1 = outer_step[i], d2 = inner_step[i];
    outer_[i] += weight * d1;
    inner_[i] += weight * d2;
    outer_square_[i] += w2 * d1 * d1;
    outer_inner_[i] += w2 * d1 * d2;
    own_product_[i] += w2 * double(outer_step_product[i]);
  }
  weight_ += weight;
  weight_square_ += w2;
  ++passes_;
  return true;
}

double PassKernelBias::multiple_for(double rho_bound) {
  constexpr double fringe = 0.70710678;  // 2^(-1/2): a bias ~ r, and about the fringe's
  if (rho_bound < 0 || rho_bound >= fringe) return KernelBias::kStepToBias;
  const double rho = std::max(rho_bound, 0.5);
  const double ratio = (rho / (1 - rho)) / (fringe / (1 - fringe));
  return KernelBias::kStepToBias * ratio * ratio;
}

PassKernelBias::Estimate PassKernelBias::estimate(const std::vector<float>& rgb) const {
  Estimate e;
  const size_t n = outer_.size();
  if (!known() || rgb.size() != n) return e;
  // Per pixel channel, weighted: the mean's squared step without the noise (all pairs), and the
  // pairs of different passes' D1 D1 and D1 D2 (the same pairs: rho's ratio).
  std::vector<double> squared(n), cross11(n), cross12(n);
  const double pairs = weight_ * weight_ - weight_square_;  // sum over j != k of w_j w_k
  double mean = 0, mean11 = 0, mean12 = 0;
  for (size_t i = 0; i < n; ++i) {
    const double w = 1.0 / (double(rgb[i]) * rgb[i] + 1e-2);  // lib/reference/image_metrics.h's weight
    const double off11 = outer_[i] * outer_[i] - outer_square_[i], off12 = outer_[i] * inner_[i] - outer_inner_[i];
    squared[i] = w * (off11 + own_product_[i]) / (weight_ * weight_);
    mean += squared[i];
    if (pairs > 0) {
      cross11[i] = w * off11 / pairs;
      cross12[i] = w * off12 / pairs;
      mean11 += cross11[i];
      mean12 += cross12[i];
    }
  }
  mean /= double(n);
  double bound = -1;  // rho's upper bound; -1: not measured
  if (passes_ >= kRhoPasses && mean11 > 0) {
    e.rho = mean12 / mean11;
    std::vector<double> residual(n);  // the ratio's delta-method residual per pixel channel
    for (size_t i = 0; i < n; ++i) residual[i] = (cross12[i] - e.rho * cross11[i]) / (mean11 / double(n));
    e.rho_stderr = KernelBias::band_standard_error(residual);
    if (e.rho_stderr > 0) bound = e.rho + kRhoBoundStderrs * e.rho_stderr;
  }
  e.multiple = multiple_for(bound);
  e.bias = std::max(0.0, e.multiple * mean);
  e.stderr_ = e.multiple * KernelBias::band_standard_error(squared);
  return e;
}

}  // namespace vrc
