#include "render/adaptive_sampling.h"

#include <algorithm>
#include <cmath>

namespace vrc {

double AdaptiveSampling::add_pass(const std::vector<float>& draws, double weight, const std::vector<int>& active,
                                  size_t pixels) {
  add_cost(draws, weight, active);
  return cost_share(active, pixels);
}

void AdaptiveSampling::add_cost(const std::vector<float>& draws, double weight, const std::vector<int>& active) {
  if (draws.empty() || weight <= 0) return;
  if (draws_.empty()) {
    draws_.assign(draws.size(), 0.0);
    weight_.assign(draws.size(), 0.0);
  }
  if (draws.size() != draws_.size()) return;  // not the image the passes render
  auto add = [&](size_t p) {
    weight_[p] += weight;
    draws_[p] += weight / weight_[p] * (double(draws[p]) - draws_[p]);
  };
  if (active.empty())
    for (size_t p = 0; p < draws.size(); ++p) add(p);
  else
    for (int p : active) add(size_t(p));
}

double AdaptiveSampling::cost_share(const std::vector<int>& active, size_t pixels) const {
  if (active.empty() || pixels == 0) return 1.0;
  if (draws_.size() != pixels) return double(active.size()) / double(pixels);  // costs unmeasured: the same
  double all = 0, some = 0;
  for (size_t p = 0; p < draws_.size(); ++p) all += cost(p);
  for (int p : active) some += cost(size_t(p));
  return all > 0 ? some / all : 1.0;
}

std::vector<int> AdaptiveSampling::pixels(const PassAccumulator& passes, int width, int spp) const {
  const size_t n = passes.pixels();
  if (passes.passes() < kFullPasses || n == 0 || spp <= 0 || width <= 0 || n % size_t(width) != 0) return {};
  const int height = int(n / size_t(width));
  // sqrt(V_q) of every pixel; a pixel's is its neighbours' mean (leave-one-out, see the header).
  std::vector<double> root(n);
  for (size_t p = 0; p < n; ++p) root[p] = std::sqrt(std::max(passes.pixel_rel_variance(p), 0.0));
  std::vector<double> share(n, 0.0);
  double mean_share = 0, spent = 0, full_pass = 0;  // costs: the passes' so far, a full pass's per spp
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
      share[p] = (count > 0 ? sum / count : root[p]) / std::sqrt(cost(p));  // a 1-pixel image has no neighbours
      mean_share += share[p];
      spent += cost(p) * passes.pixel_weight(p);
      full_pass += cost(p);
    }
  mean_share /= double(n);
  if (!(mean_share > 0)) return {};  // no pixel has a variance: nothing to choose by
  double target_cost = 0;  // of the targets at k = 1
  for (size_t p = 0; p < n; ++p) target_cost += cost(p) * (share[p] = std::max(share[p], kPriorShare * mean_share));
  // k: the targets cost what the passes so far and a full pass of spp do.
  const double k = (spent + double(spp) * full_pass) / target_cost;
  std::vector<int> active;
  for (size_t p = 0; p < n; ++p) {
    const bool short_of_share = k * share[p] - passes.pixel_weight(p) >= 0.5 * double(spp);
    const bool skipped_long = passes.passes() - 1 - passes.last_pass(p) >= kMostSkipped;  // passes since it was rendered
    if (short_of_share || skipped_long) active.push_back(int(p));
  }
  if (active.size() == n) active.clear();
  return active;
}

}  // namespace vrc
