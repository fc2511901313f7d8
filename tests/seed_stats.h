// Mean and standard error (of the mean over seeds) of every output float of an estimator run with
// seeds 1..seeds: the kernel tests' statistics against references.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

namespace vrc::test {

struct SeedStats {
  std::vector<double> mean, se;
};

inline SeedStats over_seeds(int seeds, size_t floats, const std::function<void(uint32_t, float*)>& run) {
  std::vector<double> sum(floats, 0.0), sum2(floats, 0.0);
  std::vector<float> out(floats);
  for (int s = 1; s <= seeds; ++s) {
    run(uint32_t(s), out.data());
    for (size_t i = 0; i < floats; ++i) {
      sum[i] += out[i];
      sum2[i] += double(out[i]) * out[i];
    }
  }
  SeedStats st{std::vector<double>(floats), std::vector<double>(floats)};
  for (size_t i = 0; i < floats; ++i) {
    st.mean[i] = sum[i] / seeds;
    const double var = std::max(0.0, (sum2[i] - seeds * st.mean[i] * st.mean[i]) / (seeds - 1));
    st.se[i] = std::sqrt(var / seeds);
  }
  return st;
}

}  // namespace vrc::test
