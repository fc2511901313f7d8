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

void PassBias::add(double weight, double bias, double standard_error) {
  if (bias < 0) return;
  weight_ += weight;
  root_ += weight * std::sqrt(bias);
  if (standard_error >= 0) {
    has_stderr_ = true;
    stderr_ = standard_error;
  }
}

void PassBias::set_pooled(double bias, double standard_error) {
  if (bias < 0) return;
  pooled_ = bias;
  if (standard_error >= 0) {
    has_stderr_ = true;
    stderr_ = standard_error;
  }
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

int PassSchedule::first_size() const { return grows && !records_pass ? refine_size() : base_size; }

int PassSchedule::refine_size() const { return grows && time_limit > 0 ? 1 : base_size; }

double PassSchedule::predict(const std::vector<PassRecord>& done, int size) const {
  if (done.empty()) return 0.0;
  const PassRecord& last = done.back();
  const double s = double(size), last_size = double(std::max(last.size, 1));
  if (last.fixed_s >= 0) {  // the integrator split its time (pm): a = the fixed part
    const double a = std::min(last.fixed_s, last.time_s);
    return a + (last.time_s - a) * s / last_size;
  }
  const size_t first_refining = records_pass ? 1 : 0;
  if (done.size() <= first_refining)  // only rc's records pass: what a refining pass does again
    return std::max(last.time_s - last.records_s, 0.0) * s / last_size;
  // a from the last two refining passes of different sizes (else rc's records' waves, else 0), but
  // at most the shortest refining pass (which holds a whole a): two close sizes' times on a loaded
  // machine can put a far too high. b is what is left of the last pass.
  double a = std::min(last.records_s, last.time_s), shortest = last.time_s;
  for (size_t i = first_refining; i < done.size(); ++i) shortest = std::min(shortest, done[i].time_s);
  for (size_t i = done.size() - 1; i-- > first_refining;) {
    if (done[i].size == last.size) continue;
    const double b = (last.time_s - done[i].time_s) / (last_size - double(done[i].size));
    if (b > 0) a = std::clamp(last.time_s - b * last_size, 0.0, last.time_s);  // else the times' noise exceeds their difference
    break;
  }
  a = std::min(a, shortest);
  return a + (last.time_s - a) * s / last_size;
}

int PassSchedule::next_size(const std::vector<PassRecord>& done, double elapsed, double weight, double noise,
                            double bias, std::string& reason, double bias_stderr) const {
  const int passes = int(done.size());
  const double estimate = error_estimate(noise, bias);
  const bool pooling = bias_stderr > 0 && passes < kBiasPasses;  // the bias estimate still settling
  if (target_error > 0 && passes >= min_passes() && estimate >= 0 && estimate <= target_error &&
      !(pooling && bias_stderr > kBiasStderrShare * estimate)) {
    reason = "target_error";
    return 0;
  }
  // The shared error alone above the target: more passes only shrink the noise (once there is a
  // noise estimate to report beside it).
  if (target_error > 0 && noise >= 0 && bias >= target_error &&
      !(pooling && bias - kBiasFloorStderrs * bias_stderr < target_error)) {
    reason = "bias_floor";
    return 0;
  }
  if (passes >= kMaxPasses) {
    reason = "pass_limit";
    return 0;
  }
  double size = base_size;
  bool capped = false;  // by what the target needs
  if (grows) {
    // Two passes of the first refining size, then each as large as all before it (the passes'
    // count grows as the log of the samples), but no larger than the estimate says the target needs.
    const int refining = passes - (records_pass ? 1 : 0);
    size = refining < 2 ? refine_size() : std::min(weight, double(max_size));
    const double room = target_error - std::max(bias, 0.0);  // what the noise may be
    if (target_error > 0 && noise > 0 && refining >= 2 && room > 0) {
      const double needed = weight * (noise / room) - weight;  // noise ~ 1 / samples
      const double enough = std::max(double(refine_size()), std::ceil(1.1 * needed));
      capped = enough < size;
      size = std::min(size, enough);
    }
  }
  size = std::clamp(size, double(min_size), double(max_size));
  if (time_limit > 0) {
    // The largest pass up to `size` that ends by kEndShare of the limit, its time taken
    // kTimeMargin longer than predicted; the cost is linear in the size, so bisect.
    const double end = kEndShare * time_limit - elapsed, margin = 1.0 + kTimeMargin;
    auto fits_within = [&](double s, double share) { return margin * predict(done, int(s)) <= share * end; };
    auto fits = [&](double s) { return fits_within(s, 1.0); };
    // The largest size in [lo, hi) within `share` of what is left, given that lo is and hi is not.
    auto largest_within = [&](double lo, double hi, double share) {
      while (hi - lo > 1) {
        const double mid = std::floor(0.5 * (lo + hi));
        (fits_within(mid, share) ? lo : hi) = mid;
      }
      return lo;
    };
    if (!fits(size)) {
      if (!fits(min_size)) {
        reason = "time_limit";
        return 0;
      }
      size = largest_within(min_size, size, 1.0);
    } else if (!capped && margin * (predict(done, int(size)) + predict(done, min_size)) > end) {
      // No pass would fit after this one: it is the last, and takes what is left (else the
      // render would stop up to a smallest pass's time short of the limit).
      double hi = size;
      while (hi < max_size && fits(hi)) hi = std::min(2 * hi, double(max_size));
      size = fits(hi) ? hi : largest_within(size, hi, 1.0);
    }
    // Near the end no pass takes more than half of what is left while that is over kTailShare of
    // the limit: the next pass then takes up the error of this one's prediction (a loaded
    // machine's pass times vary by tens of percent), and the last one, at most kTailShare of the
    // limit, moves the end by its prediction's error times kTailShare.
    if (end > kTailShare * time_limit && !fits_within(size, 0.5) && fits_within(min_size, 0.5) &&
        margin * (predict(done, min_size) + predict(done, min_size)) <= end)
      size = largest_within(min_size, size, 0.5);
  }
  return int(size);
}

}  // namespace vrc
