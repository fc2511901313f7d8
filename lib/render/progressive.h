// Progressive rendering: a render as a sequence of passes of one integrator (pass k with seed + k),
// their weighted mean the image, and the spread between passes an estimate of the image's noise;
// an error every pass shares (rc's records, pm's kernel radius) is added as the integrator's
// `bias_estimate`. Renderer::render runs the passes when target_error or time_limit is set
// (docs/accuracy.md, "Target error and time limit").
#pragma once
#include <string>
#include <vector>

namespace vrc {

// The passes' running weighted mean and spread per pixel channel (West's weighted Welford update).
// A pass of weight w (its samples per pixel, pm: its photons) is taken to have variance
// sigma^2 / w, so the mean's variance is sigma^2 / W, with sigma^2 estimated from the passes'
// spread about the mean.
class PassAccumulator {
 public:
  void add(const std::vector<float>& rgb, double weight);
  int passes() const { return passes_; }
  double weight() const { return weight_; }
  std::vector<float> mean() const;
  // The estimated relMSE of mean() against the converged image, defined as lib/reference/
  // image_metrics.h's rel_mse defines the true one (the mean over pixel channels of
  // (a - b)^2 / (b^2 + 1e-2)): var(mean) / (b^2 + 1e-2), with b^2 estimated without bias by
  // mean^2 - var(mean). It measures noise only: an error common to every pass (rc's records,
  // pm's kernel radius) is not in it. -1 with fewer than 2 passes.
  double rel_mse_estimate() const;

 private:
  std::vector<double> mean_, spread_;  // spread_: sum over passes of w (x - mean)^2
  double weight_ = 0;
  int passes_ = 0;
};

// The error every pass shares, in the image-relMSE units of the spread (an integrator's
// RenderStats::extra["bias_estimate"]): the mean's bias is the passes' weighted mean bias, its
// square root averaged by weight and squared again.
class PassBias {
 public:
  // A pass of `weight` reporting `bias` (< 0: none) and its standard error (< 0: none).
  void add(double weight, double bias, double standard_error);
  // In place of that mean, a value the integrator's own rule pooled over the passes so far (pm:
  // render/pass_kernel_bias.h); bias < 0: none.
  void set_pooled(double bias, double standard_error);
  bool known() const { return weight_ > 0 || pooled_ >= 0; }
  double value() const {  // -1: none
    return pooled_ >= 0 ? pooled_ : weight_ > 0 ? (root_ / weight_) * (root_ / weight_) : -1.0;
  }
  bool has_stderr() const { return has_stderr_; }
  double standard_error() const { return stderr_; }  // the last pass's (rc's passes share one value) or the pooled one's

 private:
  double weight_ = 0, root_ = 0, stderr_ = 0, pooled_ = -1;
  bool has_stderr_ = false;
};

// One finished pass as the schedule sees it.
struct PassRecord {
  int size = 1;          // samples per pixel (pt, rc) or photons (pm)
  double time_s = 0;     // its wall time
  double fixed_s = -1;   // the part of time_s that does not scale with size when the integrator
                         // reports it (pm: all but its photons' time); -1: unknown
  double records_s = 0;  // rc: its records' waves (pass 0: what no later pass repeats; a refining
                         // pass: its fixed part's guess until two pass sizes give a fit)
};

// When to stop and how large the next pass is, from the caller's target and limit and the passes
// so far. A pass's cost is modelled as a + b * size: pt's and rc's refining passes by their spp
// (a: the per-pass launch, camera and lookup work), pm's by its photons (a: the surface term,
// camera pass and gather, which pm reports apart).
struct PassSchedule {
  double target_error = 0;  // relMSE; 0: none
  double time_limit = 0;    // seconds; 0: none
  int base_size = 1;        // the option a pass's size comes from (spp; pm: photons)
  int max_size = 1;         // that option's upper bound
  int min_size = 1;         // the smallest pass (pm: a quarter of the photons, see renderer.cpp)
  bool grows = false;       // pt, rc: the passes double; pm: they stay at base_size
  bool records_pass = false;  // rc: pass 0 makes the records every later pass reuses

  // Passes before the estimate may stop a render: growing passes are cheap, 4 give each pixel's
  // variance 3 degrees of freedom; pm's are whole renders, and 2 already average the image's
  // estimate over every pixel channel.
  static constexpr int kMinPasses = 4;
  static constexpr int kMinWholePasses = 2;
  static constexpr int kMaxPasses = 1 << 16;  // a render stops here whatever is left
  // The last pass is sized to end at this share of the limit, its predicted time taken
  // kTimeMargin longer (the spread of pass times on a loaded machine): the render ends in
  // [0.95, 1] x the limit when the prediction holds to a few percent, and the passes near the end
  // halve what is left until it is kTailShare of the limit, so that a pass time off by tens of
  // percent is taken up by the passes after it.
  static constexpr double kEndShare = 0.985;
  static constexpr double kTimeMargin = 0.03;
  static constexpr double kTailShare = 0.1;  // see next_size: the last passes halve what is left
  int min_passes() const { return grows ? kMinPasses : kMinWholePasses; }

  // The first pass's size: pt with a time limit starts at 1 spp to measure the rate; rc's first
  // pass (the records) and pm's are at the option.
  int first_size() const;
  // The first refining pass's size (rc's pass 1; pt's pass 0): 1 with a time limit, else the option.
  int refine_size() const;
  // The predicted seconds of a pass of `size` after `done`, from the last passes' cost model.
  double predict(const std::vector<PassRecord>& done, int size) const;
  // After a pass: the next pass's size, or 0 to stop (reason set: "target_error", "bias_floor",
  // "time_limit", "pass_limit"). `elapsed`: seconds since the render began; `weight`: the sum of
  // the passes' sizes; `noise`: rel_mse_estimate() (-1: none yet); `bias`: the integrator's
  // bias_estimate (-1: none); `bias_stderr`: its standard error where it is pooled over the passes
  // (pm: render/pass_kernel_bias.h; 0: none, or not to weigh).
  int next_size(const std::vector<PassRecord>& done, double elapsed, double weight, double noise, double bias,
                std::string& reason, double bias_stderr = 0) const;
  // A pooled bias estimate less sure than kBiasStderrShare of the error estimate (one standard
  // error) keeps the render going at its target, and one whose lower bound (kBiasFloorStderrs
  // below it) is under the target does not stop it at the bias floor, up to kBiasPasses passes:
  // more passes pool it (pm's on camera_in_fog at 32^2: 24-35 % from 2 passes, reading 1.9x the
  // true error at worst over 4 seeds). The standard error comes from bands of pixel rows, so it
  // also holds the bias's own spread over the image (a fringe in a few bands) and shrinks slowly:
  // the cap bounds what the rule costs (pm at a loose target: 4 passes where 2 would stop).
  static constexpr double kBiasStderrShare = 0.2;
  static constexpr double kBiasFloorStderrs = 2.0;
  static constexpr int kBiasPasses = 4;
  // noise + bias, or noise alone without a bias estimate; -1 without a noise estimate.
  static double error_estimate(double noise, double bias) { return noise < 0 ? -1.0 : noise + (bias > 0 ? bias : 0.0); }
};

}  // namespace vrc
