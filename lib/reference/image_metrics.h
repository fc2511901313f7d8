// Image error metrics shared by tests and benchmarks.
#pragma once
#include <vector>

namespace vrc {

// Relative mean squared error of `image` against `reference` (same layout): the mean over every
// pixel and channel of (a - b)^2 / (b^2 + eps), eps keeping dark pixels from dominating.
inline double rel_mse(const std::vector<float>& image, const std::vector<float>& reference, double eps = 1e-2) {
  double sum = 0;
  for (size_t i = 0; i < image.size(); ++i) {
    double d = double(image[i]) - double(reference[i]);
    sum += d * d / (double(reference[i]) * reference[i] + eps);
  }
  return image.empty() ? 0.0 : sum / double(image.size());
}

}  // namespace vrc
