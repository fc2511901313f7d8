#include "render/pm_pass_noise.h"

#include <algorithm>
#include "render/progressive.h"

namespace vrc {

PmPassNoise::PmPassNoise(size_t pixels, int spp) : split_rays_(spp >= 2 && spp % 2 == 0), scale_(split_rays_ ? 4.0 : 2.0) {
  for (auto& ray : quarter_)
    for (auto& q : ray) q.assign(3 * pixels, 0.0);
}

void PmPassNoise::add(size_t pixel, int sample, const vec3& w, const LadderSums& s, double volume) {
  const int ray = split_rays_ ? (sample & 1) : 0;
  for (int h = 0; h < 2; ++h)
    for (int c = 0; c < 3; ++c)
      quarter_[ray][h][3 * pixel + c] += scale_ * double(w[c]) * double(s.sum[h][kOwnRung][c]) / volume;
}

std::vector<double> PmPassNoise::photon_variance() const {
  const size_t n = quarter_[0][0].size();
  std::vector<double> v(n);
  for (size_t i = 0; i < n; ++i) {
    if (split_rays_) {
      const double x00 = quarter_[0][0][i], x01 = quarter_[0][1][i], x10 = quarter_[1][0][i], x11 = quarter_[1][1][i];
      const double rays = 0.5 * (x00 + x01 - x10 - x11), photons = 0.5 * (x00 + x10 - x01 - x11),
                   both = 0.5 * (x00 - x01 - x10 + x11);
      v[i] = 0.25 * (rays * rays + photons * photons - both * both);
    } else {
      const double d = quarter_[0][0][i] - quarter_[0][1][i];
      v[i] = 0.25 * d * d;
    }
  }
  return v;
}

std::vector<float> PmPassNoise::variance(const std::vector<float>& surface,
                                         const std::vector<float>& surface_half) const {
  const std::vector<double> v = photon_variance();
  const bool halves = surface_half.size() == v.size() && surface.size() == v.size();
  std::vector<float> out(v.size());
  for (size_t i = 0; i < v.size(); ++i) {
    double var = v[i];
    if (halves) {
      const double d = double(surface[i]) - double(surface_half[i]);
      var += d * d;
    }
    out[i] = float(var);
  }
  return out;
}

double PmPassNoise::rel_mse(const std::vector<float>& rgb, const std::vector<double>& variance) {
  const size_t n = std::min(rgb.size(), variance.size());
  if (n == 0) return -1.0;
  double sum = 0;
  for (size_t i = 0; i < n; ++i) sum += relative_variance(rgb[i], variance[i]);
  return sum / double(n);
}

double PmPassNoise::rel_mse_of(const std::vector<uint32_t>& pixels, const std::vector<float>& rgb,
                               const std::vector<float>& variance) {
  std::vector<float> values;
  std::vector<double> subset;
  for (uint32_t p : pixels)
    for (size_t i = 3 * size_t(p); i < 3 * size_t(p) + 3 && i < rgb.size() && i < variance.size(); ++i) {
      values.push_back(rgb[i]);
      subset.push_back(variance[i]);
    }
  return rel_mse(values, subset);
}

}  // namespace vrc
