// Progressive rendering: a render as a sequence of independent passes of one integrator (pass k
// with seed + k), their sample-weighted mean the image, and the spread between passes an estimate
// of the image's noise. Renderer::render runs the passes when target_error or time_limit is set
// (docs/accuracy.md, "Target error and time limit").
#pragma once
#include <string>
#include <vector>

namespace vrc {

// The passes' running weighted mean and spread per pixel channel (West's weighted Welford update).
// A pass of weight w (its samples per pixel) is taken to have variance sigma^2 / w, so the mean's
// variance is sigma^2 / W, with sigma^2 estimated from the passes' spread about the mean.
class PassAccumulator {
 public:
  void add(const std::vector<float>& rgb, double weight);
  int passes() const { return passes_; }
  double weight() const { return weight_; }
  std::vector<float> mean() const;
  // The estimated relMSE of mean() against the converged image, defined as lib/reference/
  // image_metrics.h's rel_mse defines the true one (the mean over pixel channels of
  // (a - b)^2 / (b^2 + 1e-2)): var(mean) / (b^2 + 1e-2), with b^2 estimated without bias by
  // mean^2 - var(mean). It measures noise only: an error common to every pass (rc's interpolation,
  // pm's kernel radius) is not in it. -1 with fewer than 2 passes.
  double rel_mse_estimate() const;

 private:
  std::vector<double> mean_, spread_;  // spread_: sum over passes of w (x - mean)^2
  double weight_ = 0;
  int passes_ = 0;
};

// When to stop and how large the next pass is, from the caller's target and limit and the passes
// measured so far. `pass_size` is in samples per pixel; only pt's passes change size (rc's and pm's
// passes are whole renders at the options set, their cost mostly records or photons).
struct PassSchedule {
  double target_error = 0;  // relMSE; 0: none
  double time_limit = 0;    // seconds; 0: none
  int base_size = 1;        // the spp option: a pass's size (pt: the first passes' with no time limit)
  int max_size = 1;         // the spp option's upper bound
  bool resizable = false;   // pt: passes grow (and the last one shrinks to fit the limit)

  // Passes before the estimate may stop a render: pt's passes are cheap, 4 give each pixel's
  // variance 3 degrees of freedom; rc's and pm's are whole renders, and 2 already average the
  // image's estimate over every pixel channel.
  static constexpr int kMinPasses = 4;
  static constexpr int kMinWholePasses = 2;
  static constexpr int kMaxPasses = 1 << 16;  // a render stops here whatever is left
  int min_passes() const { return resizable ? kMinPasses : kMinWholePasses; }

  // The first pass's size: with a time limit a resizable pass starts at 1 spp to measure the rate.
  int first_size() const;
  // After a pass: the next pass's size, or 0 to stop (reason set). `elapsed`: seconds since the
  // render began; `last_time` and `last_size`: the last pass's seconds and size; `total_size`: the
  // sum of the sizes so far; `estimate`: rel_mse_estimate() (-1: none yet).
  // `overhead`: the shortest pass's seconds, a bound on a pass's cost that is not per sample.
  int next_size(int passes, double elapsed, double last_time, int last_size, double overhead, double total_size,
                double estimate, std::string& reason) const;
};

}  // namespace vrc
