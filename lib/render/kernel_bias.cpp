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
  const size_t n = std::min(rgb.size(), step_[0][0][0].size());
  if (n < 3) return e;
  const Pair* pair = pairs();
  const int count = pair_count();
  std::vector<double> outer(n);  // per pixel channel: D1_A D1_B / (b^2 + 1e-2)
  double cross = 0, inner = 0;
  for (size_t i = 0; i < n; ++i) {
    const double w = 1.0 / (double(rgb[i]) * rgb[i] + 1e-2);  // lib/reference/image_metrics.h's weight
    double d1 = 0, d12 = 0, d2 = 0;
    for (int k = 0; k < count; ++k) {
      const auto& a = step_[pair[k].ray_a][pair[k].photon_a];
      const auto& b = step_[pair[k].ray_b][pair[k].photon_b];
      d1 += double(a[0][i]) * b[0][i];
      d2 += double(a[1][i]) * b[1][i];
      // Both pairings of D1 with D2: each has E[D1] E[D2] as its mean.
      d12 += 0.5 * (double(a[0][i]) * b[1][i] + double(b[0][i]) * a[1][i]);
    }
    outer[i] = d1 * w / count;
    cross += d12 * w / count;
    inner += d2 * w / count;
  }
  for (double v : outer) e.outer_step += v;
  e.outer_step /= double(n);
  e.cross_step = cross / double(n);
  e.inner_step = inner / double(n);
  e.rho = e.outer_step > 0 ? e.cross_step / e.outer_step : 0.0;
  e.bias = std::max(0.0, kStepToBias * e.outer_step);
  e.stderr_ = kStepToBias * band_standard_error(outer);
  return e;
}

std::vector<float> KernelBias::step(int s) const {
  // A quarter's P is scale_[ray] times its share's sums; the pass's P is the sum of those sums.
  const size_t n = step_[0][0][0].size();
  std::vector<float> d(n, 0.0f);
  for (int ray = 0; ray < rays_; ++ray)
    for (int h = 0; h < 2; ++h)
      for (size_t i = 0; i < n; ++i) d[i] += float(double(step_[ray][h][s][i]) / scale_[ray]);
  return d;
}

std::vector<float> KernelBias::outer_step_product() const {
  const size_t n = step_[0][0][0].size();
  const Pair* pair = pairs();
  const int count = pair_count();
  std::vector<float> q(n, 0.0f);
  for (size_t i = 0; i < n; ++i) {
    double d1 = 0;
    for (int k = 0; k < count; ++k)
      d1 += double(step_[pair[k].ray_a][pair[k].photon_a][0][i]) * step_[pair[k].ray_b][pair[k].photon_b][0][i];
    q[i] = float(d1 / count);
  }
  return q;
}

double KernelBias::band_standard_error(const std::vector<double>& values) {
  const size_t n = values.size(), pixels = n / 3;
  const int bands = int(std::min<size_t>(kBands, pixels));
  if (bands < 2) return 0.0;
  std::vector<double> band_sum(size_t(bands), 0.0), band_n(size_t(bands), 0.0);
  double mean = 0;
  for (size_t i = 0; i < n; ++i) {
    const size_t band = std::min((i / 3) * size_t(bands) / pixels, size_t(bands - 1));
    band_sum[band] += values[i];
    band_n[band] += 1;
    mean += values[i];
  }
  mean /= double(n);
  double var = 0;  // of the band means, each band weighed by its share of the pixel channels
  for (int b = 0; b < bands; ++b) {
    if (band_n[size_t(b)] == 0) continue;
    const double m = band_sum[size_t(b)] / band_n[size_t(b)] - mean;
    var += band_n[size_t(b)] / double(n) * m * m;
  }
  return std::sqrt(var / double(bands - 1));
}

}  // namespace vrc
