#include "render/progressive.h"

#include <algorithm>
#include <cmath>

namespace vrc {

void PassAccumulator::add(const std::vector<float>& rgb, double weight) {
  if (mean_.empty()) {
    mean_.assign(rgb.size(), 0.0);
    spread_.assign(rgb.size(), 0.0);
  }
  weight_ += weight;
  const double share = weight / weight_;
  for (size_t i = 0; i < rgb.size(); ++i) {
    const double delta = double(rgb[i]) - mean_[i];
    mean_[i] += share * delta;
    spread_[i] += weight * delta * (double(rgb[i]) - mean_[i]);
  }
  ++passes_;
}

std::vector<float> PassAccumulator::mean() const { return std::vector<float>(mean_.begin(), mean_.end()); }

double PassAccumulator::rel_mse_estimate() const {
  if (passes_ < 2 || mean_.empty()) return -1.0;
  // sigma^2 = spread / (passes - 1) per unit weight; the mean of weight W has sigma^2 / W.
  const double scale = 1.0 / (double(passes_ - 1) * weight_);
  double sum = 0;
  for (size_t i = 0; i < mean_.size(); ++i) {
    const double var = spread_[i] * scale;
    const double b2 = std::max(mean_[i] * mean_[i] - var, 0.0);  // E[mean^2] = b^2 + var
    sum += var / (b2 + 1e-2);
  }
  return sum / double(mean_.size());
}

int PassSchedule::first_size() const { return resizable && time_limit > 0 ? 1 : base_size; }

int PassSchedule::next_size(int passes, double elapsed, double last_time, int last_size, double overhead,
                            double total_size, double estimate, std::string& reason) const {
  if (target_error > 0 && passes >= min_passes() && estimate >= 0 && estimate <= target_error) {
    reason = "target_error";
    return 0;
  }
  if (passes >= kMaxPasses) {
    reason = "pass_limit";
    return 0;
  }
  double size = base_size;
  if (resizable) {
    // Two passes of the first size, then each pass as large as all before it (the passes' count
    // grows as the log of the samples), but no larger than the estimate says the target needs.
    size = passes < 2 ? first_size() : std::min(total_size, double(max_size));
    if (target_error > 0 && estimate > 0 && passes >= 2) {
      const double needed = total_size * (estimate / target_error) - total_size;  // relMSE ~ 1 / samples
      size = std::min(size, std::max(double(first_size()), std::ceil(1.1 * needed)));
    }
  }
  if (time_limit > 0) {
    const double remaining = time_limit - elapsed;
    const double per_sample = last_time / std::max(last_size, 1);
    if (resizable) {
      // The pass that fits in what is left, with the per-pass cost counted on top (conservative) and
      // a margin for the rate's own spread between passes (a loaded machine's).
      size = std::min(size, std::floor((0.95 * remaining - overhead) / per_sample));
      if (size < 1) {
        reason = "time_limit";
        return 0;
      }
    } else if (1.05 * last_time > remaining) {  // the next whole pass, with the spread of pass times
      reason = "time_limit";
      return 0;
    }
  }
  return int(std::max(1.0, std::min(size, double(max_size))));
}

}  // namespace vrc
