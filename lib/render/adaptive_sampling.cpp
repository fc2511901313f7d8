#include "render/adaptive_sampling.h"

#include <algorithm>
#include <cmath>

namespace vrc {

std::vector<int> AdaptiveSampling::pixels(const PassAccumulator& passes, int spp) {
  const size_t n = passes.pixels();
  if (passes.passes() < kFullPasses || n == 0 || spp <= 0) return {};
  // sqrt(V_p): the samples a pixel should have, up to the common factor c.
  std::vector<double> share(n);
  double mean_share = 0, samples = 0;
  for (size_t p = 0; p < n; ++p) {
    share[p] = std::sqrt(std::max(passes.pixel_rel_variance(p), 0.0));
    mean_share += share[p];
    samples += passes.pixel_weight(p);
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
