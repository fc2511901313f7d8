#include "render/kernel_bias.h"

#include <algorithm>
#include <cmath>

namespace vrc {

KernelBias::KernelBias(size_t pixels, int spp) : split_rays_(spp >= 2) {
  // Even rays in half 0, odd in half 1: (spp + 1) / 2 and spp / 2 of them.
  scale_[0] = split_rays_ ? 2.0 * spp / double((spp + 1) / 2) : 2.0;
  scale_[1] = split_rays_ ? 2.0 * spp / double(spp / 2) : 2.0;
  for (auto& half : step_)
    for (auto& s : half) s.assign(3 * pixels, 0.0);
}

void KernelBias::add(size_t pixel, int sample, const vec3& w, const LadderSums& s, const double volume[kRungs]) {
  for (int h = 0; h < 2; ++h) {
    if (split_rays_ && (sample & 1) != h) continue;  // the other half's ray
    for (int c = 0; c < 3; ++c) {
      double p[kRungs];
      for (int j = 0; j < kRungs; ++j) p[j] = scale_[h] * double(w[c]) * double(s.sum[h][j][c]) / volume[j];
      step_[h][0][3 * pixel + c] += p[0] - p[1];
      step_[h][1][3 * pixel + c] += p[1] - p[2];
    }
  }
}

KernelBias::Estimate KernelBias::estimate(const std::vector<float>& rgb) const {
  Estimate e;
  const size_t n = std::min(rgb.size(), step_[0][0].size()), pixels = n / 3;
  if (pixels == 0) return e;
  const int bands = int(std::min<size_t>(kBands, pixels));
  std::vector<double> band_sum(size_t(bands), 0.0), band_n(size_t(bands), 0.0);
  double outer = 0, cross = 0;
  for (size_t i = 0; i < n; ++i) {
    const double w = 1.0 / (double(rgb[i]) * rgb[i] + 1e-2);  // lib/reference/image_metrics.h's weight
    const double d1 = step_[0][0][i] * step_[1][0][i] * w;
    // Both pairings of D1 with D2 across the halves: each has E[D1] E[D2] as its mean.
    const double d12 = 0.5 * (step_[0][0][i] * step_[1][1][i] + step_[1][0][i] * step_[0][1][i]) * w;
    outer += d1;
    cross += d12;
    const size_t band = (i / 3) * size_t(bands) / pixels;
    band_sum[band] += d1;
    band_n[band] += 1;
  }
  e.outer_step = outer / double(n);
  e.cross_step = cross / double(n);
  e.rho = e.outer_step > 0 ? e.cross_step / e.outer_step : 0.0;
  e.bias = std::max(0.0, kStepToBias * e.outer_step);
  if (bands > 1) {
    double var = 0;  // of the band means, each band weighed by its share of the pixel channels
    for (int b = 0; b < bands; ++b) {
      const double m = band_sum[size_t(b)] / band_n[size_t(b)] - e.outer_step;
      var += band_n[size_t(b)] / double(n) * m * m;
    }
    e.stderr_ = kStepToBias * std::sqrt(var / double(bands - 1));
  }
  return e;
}

}  // namespace vrc
