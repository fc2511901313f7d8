#include "render/kernel_bias.h"

#include <algorithm>
#include <cmath>

namespace vrc {

KernelBias::KernelBias(size_t pixels, int spp) : rays_(spp >= 2 ? 2 : 1) {
  // Even rays in share 0, odd in share 1: (spp + 1) / 2 and spp / 2 of them (all in share 0 with
  // one ray per pixel); a photon half holds half the photons.
  scale_[0] = 2.0 * spp / double(rays_ == 2 ? (spp + 1) / 2 : spp);
  scale_[1] = rays_ == 2 ? 2.0 * spp / double(spp / 2) : 0.0;
  for (auto& ray : step_)
    for (auto& photon : ray)
      for (auto& st : photon) st.assign(3 * pixels, 0.0f);
}

void KernelBias::add(size_t pixel, int sample, const vec3& w, const LadderSums& s, const double volume[kRungs]) {
  const int ray = rays_ == 2 ? (sample & 1) : 0;
  for (int h = 0; h < 2; ++h)
    for (int c = 0; c < 3; ++c) {
      double p[kRungs];
      for (int j = 0; j < kRungs; ++j) p[j] = scale_[ray] * double(w[c]) * double(s.sum[h][j][c]) / volume[j];
      step_[ray][h][0][3 * pixel + c] += float(p[0] - p[1]);
      step_[ray][h][1][3 * pixel + c] += float(p[1] - p[2]);
    }
}

KernelBias::Estimate KernelBias::estimate(const std::vector<float>& rgb) const {
  Estimate e;
  const size_t n = std::min(rgb.size(), step_[0][0][0].size()), pixels = n / 3;
  if (pixels == 0) return e;
  // The independent pairs of estimates: with the rays split, (even rays, even photons) with (odd
  // rays, odd photons) and (even, odd) with (odd, even); else the two photon halves on all rays.
  struct Pair {
    int ray_a, photon_a, ray_b, photon_b;
  };
  const Pair split[2] = {{0, 0, 1, 1}, {0, 1, 1, 0}}, shared[1] = {{0, 0, 0, 1}};
  const Pair* pairs = rays_ == 2 ? split : shared;
  const int pair_count = rays_ == 2 ? 2 : 1;
  const int bands = int(std::min<size_t>(kBands, pixels));
  std::vector<double> band_sum(size_t(bands), 0.0), band_n(size_t(bands), 0.0);
  double outer = 0, cross = 0;
  for (size_t i = 0; i < n; ++i) {
    const double w = 1.0 / (double(rgb[i]) * rgb[i] + 1e-2);  // lib/reference/image_metrics.h's weight
    double d1 = 0, d12 = 0;
    for (int k = 0; k < pair_count; ++k) {
      const auto& a = step_[pairs[k].ray_a][pairs[k].photon_a];
      const auto& b = step_[pairs[k].ray_b][pairs[k].photon_b];
      d1 += double(a[0][i]) * b[0][i];
      // Both pairings of D1 with D2: each has E[D1] E[D2] as its mean.
      d12 += 0.5 * (double(a[0][i]) * b[1][i] + double(b[0][i]) * a[1][i]);
    }
    d1 *= w / pair_count;
    d12 *= w / pair_count;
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
