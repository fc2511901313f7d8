#include "render/progressive.h"

#include <algorithm>
#include <cmath>
#include "core/error.h"

namespace vrc {

void PassAccumulator::add(const std::vector<float>& rgb, double weight, const std::vector<int>* active) {
  require(rgb.size() % 3 == 0 && (mean_.empty() || rgb.size() == mean_.size()),
          "a pass's image is 3 floats a pixel, the same pixels as the passes before");
  const size_t pixels = rgb.size() / 3;
  if (active)
    for (int p : *active) require(p >= 0 && size_t(p) < pixels, "an active pixel is outside the pass's image");
  if (mean_.empty()) {
    mean_.assign(rgb.size(), 0.0);
    spread_.assign(rgb.size(), 0.0);
    weight_p_.assign(pixels, 0.0);
    passes_p_.assign(pixels, 0);
    last_p_.assign(pixels, -1);
  }
  const bool some = active && !active->empty();
  if (some) {
    for (int p : *active) add_pixel(rgb, weight, size_t(p));
    weight_ += weight * double(active->size()) / double(pixels);
  } else {
    for (size_t p = 0; p < pixels; ++p) add_pixel(rgb, weight, p);
    weight_ += weight;
  }
  ++passes_;
}

void PassAccumulator::add_pixel(const std::vector<float>& rgb, double weight, size_t p) {
  weight_p_[p] += weight;
  const double share = weight / weight_p_[p];
  for (size_t i = 3 * p; i < 3 * p + 3; ++i) {
    const double delta = double(rgb[i]) - mean_[i];
    mean_[i] += share * delta;
    spread_[i] += weight * delta * (double(rgb[i]) - mean_[i]);
  }
  ++passes_p_[p];
  last_p_[p] = passes_;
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

void PassOwnNoise::add(double weight, const std::vector<float>* variance) {
  if (!variance || (!sum_.empty() && variance->size() != sum_.size()) || variance->empty()) {
    complete_ = false;
    return;
  }
  if (sum_.empty()) sum_.assign(variance->size(), 0.0);
  for (size_t i = 0; i < sum_.size(); ++i) sum_[i] += weight * weight * double((*variance)[i]);
  weight_ += weight;
}

double PassOwnNoise::of_mean(const std::vector<float>& mean) const {
  if (!complete_ || sum_.empty() || !(weight_ > 0) || mean.size() != sum_.size()) return -1.0;
  double sum = 0;
  for (size_t i = 0; i < sum_.size(); ++i) {
    sum += relative_variance(mean[i], sum_[i] / (weight_ * weight_));
  }
  return sum / double(sum_.size());
}

double PassOwnNoise::pooled(double spread, double own, int passes) {
  if (own < 0) return spread;
  if (spread < 0 || passes < 2) return own;
  return (double(passes - 1) * spread + double(passes) * own) / double(2 * passes - 1);
}

std::vector<float> PassAccumulator::mean() const { return std::vector<float>(mean_.begin(), mean_.end()); }

double PassAccumulator::pixel_rel_variance(size_t p) const {
  if (passes_p_[p] < 2) return -1.0;
  const double per_weight = 1.0 / double(passes_p_[p] - 1);  // sigma^2 = spread / (passes - 1)
  double sum = 0;
  for (size_t i = 3 * p; i < 3 * p + 3; ++i) {
    const double sigma2 = spread_[i] * per_weight;
    const double b2 = std::max(mean_[i] * mean_[i] - sigma2 / weight_p_[p], 0.0);
    sum += sigma2 / (b2 + 1e-2);
  }
  return sum;
}

double PassAccumulator::rel_mse_estimate() const {
  if (passes_ < 2 || mean_.empty()) return -1.0;
  // sigma^2 = spread / (passes - 1) per unit weight; the mean of weight W has sigma^2 / W.
  double sum = 0;
  for (size_t i = 0; i < mean_.size(); ++i) {
    const size_t p = i / 3;
    if (passes_p_[p] < 2) continue;  // not reached: adaptive passes follow full ones
    const double scale = 1.0 / (double(passes_p_[p] - 1) * weight_p_[p]);  // as before per-pixel weights: same bits
    sum += relative_variance(mean_[i], spread_[i] * scale);
  }
  return sum / double(mean_.size());
}

int PassSchedule::first_size() const { return grows && !records_pass ? refine_size() : base_size; }

int PassSchedule::refine_size() const { return grows && time_limit > 0 ? 1 : base_size; }

double PassSchedule::predict(const std::vector<PassRecord>& done, int size) const {
  if (done.empty()) return 0.0;
  const PassRecord& last = done.back();
  // The samples over the image: a pass's spp times the share of the pixels it rendered (1 but for
  // pt's adaptive passes); the next pass is taken to render the last one's share.
  auto samples = [](const PassRecord& r) { return double(std::max(r.size, 1)) * r.share; };
  const double s = double(size) * last.share, last_size = samples(last);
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
    if (samples(done[i]) == last_size) continue;
    const double b = (last.time_s - done[i].time_s) / (last_size - samples(done[i]));
    if (b > 0) a = std::clamp(last.time_s - b * last_size, 0.0, last.time_s);  // else the times' noise exceeds their difference
    break;
  }
  a = std::min(a, shortest);
  return a + (last.time_s - a) * s / last_size;
}

int PassSchedule::next_size(const std::vector<PassRecord>& done, double elapsed, double weight, double noise,
                            double bias, std::string& reason, double bias_stderr) const {
  const int passes = int(done.size());
  // rc's check adds its standard error to the estimate and takes it off the floor (bias_margin).
  const double margin = bias_margin && bias >= 0 ? bias_stderr : 0.0;
  const double margin_bias = bias >= 0 ? bias + margin : bias, estimate = error_estimate(noise, margin_bias);
  const bool pooling = bias_stderr > 0 && passes < kBiasPasses;  // the bias estimate still settling
  if (target_error > 0 && passes >= min_passes() && estimate >= 0 && estimate <= target_error &&
      !(pooling && bias_stderr > kBiasStderrShare * estimate)) {
    reason = "target_error";
    return 0;
  }
  // The shared error alone above the target: more passes only shrink the noise (once there is a
  // noise estimate to report beside it).
  if (target_error > 0 && noise >= 0 && bias - margin >= target_error &&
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
    // Two passes of the first refining size (rc: kMinPasses, below), then each as large as all
    // before it (the passes' count grows as the log of the samples), but no larger than the
    // estimate says the target needs. Sizes are in samples over the image: a pass of pt's
    // adaptive sampling renders the last one's share of the pixels (1 without), so its spp is the
    // samples over that share.
    //
    // rc's first kMinPasses refining passes are of one size: its noise at a few spp sits in a few
    // pixels' rare bright samples, and the spread of unequal passes reads one such sample by the
    // pass it fell in: in a pass of weight w out of W, as (W / w - 1) / (n - 1) of its true
    // square (unbiased over where it falls, but 1/3 in the half-weight pass of 1, 1, 2, 4, where it
    // falls half the time); in equal passes it reads exactly. dense_block_floor at 32 px, 10 spp:
    // 79 % of the noise in 10 pixels, the spread of passes of 1, 1, 2, 4 spp 0.58 x the noise.
    const int refining = passes - (records_pass ? 1 : 0), equal = records_pass ? kMinPasses : 2;
    const double share = passes > 0 ? done.back().share : 1.0;
    size = refining < equal ? refine_size() : std::min(weight / share, double(max_size));
    const double room = target_error - std::max(margin_bias, 0.0);  // what the noise may be
    if (target_error > 0 && noise > 0 && refining >= 2 && room > 0) {
      const double needed = weight * (noise / room) - weight;  // noise ~ 1 / samples
      const double enough = std::max(double(refine_size()), std::ceil(1.1 * needed / share));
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
    // The pass after a halved one must have room for a smallest pass taken kTailSlack longer
    // still: a pass of pm's, most of it a fixed part that does not shrink with its photons, came
    // in 18 % over its prediction (cornell_aniso at 32 px, 5 s: 0.33 s for 0.28), and the
    // quarter's pass after it no longer fit, ending the render at 0.939 x the limit.
    if (end > kTailShare * time_limit && !fits_within(size, 0.5) &&
        fits_within(min_size, 0.5 / (1.0 + kTailSlack)))
      size = largest_within(min_size, size, 0.5);
  }
  return int(size);
}

}  // namespace vrc
