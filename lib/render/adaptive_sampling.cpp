#include "render/adaptive_sampling.h"

#include <algorithm>
#include <cmath>

namespace vrc {

std::vector<int> AdaptiveSampling::pixels(const PassAccumulator& passes, int width, int spp) {
  const size_t n = passes.pixels();
  if (passes.passes() < kFullPasses || n == 0 || spp <= 0 || width <= 0 || n % size_t(width) != 0) return {};
  const int height = int(n / size_t(width));
  // sqrt(V_q) of every pixel; a pixel's share is its neighbours' mean (leave-one-out, see the header).
  std::vector<double> root(n);
  double samples = 0;
  for (size_t p = 0; p < n; ++p) {
    root[p] = std::sqrt(std::max(passes.pixel_rel_variance(p), 0.0));
    samples += passes.pixel_weight(p);
  }
  std::vector<double> share(n, 0.0);
  double mean_share = 0;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      double sum = 0;
      int count = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int qx = x + dx, qy = y + dy;
          if ((dx == 0 && dy == 0) || qx < 0 || qy < 0 || qx >= width || qy >= height) continue;
          sum += root[size_t(qy) * size_t(width) + size_t(qx)];
          ++count;
        }
      const size_t p = size_t(y) * size_t(width) + size_t(x);
      share[p] = count > 0 ? sum / count : root[p];  // a 1-pixel image has no neighbours
      mean_share += share[p];
    }
  mean_share /= double(n);
  if (!(mean_share > 0)) return {};  // no pixel has a variance: nothing to choose by
  double total_share = 0;
  for (double& s : share) total_share += (s = std::max(s, kPriorShare * mean_share));
  // c: the targets sum to the samples after a pass of spp over every pixel.
  const double c = (samples + double(spp) * double(n)) / total_share;
  std::vector<int> active;
  for (size_t p = 0; p < n; ++p) {
    const bool short_of_share = c * share[p] - passes.pixel_weight(p) >= 0.5 * double(spp);
    const bool skipped_long = passes.passes() - 1 - passes.last_pass(p) >= kMostSkipped;  // passes since it was rendered
    if (short_of_share || skipped_long) active.push_back(int(p));
  }
  if (active.size() == n) active.clear();
  return active;
}

}  // namespace vrc
