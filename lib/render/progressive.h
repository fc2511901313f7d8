// Progressive rendering: a render as a sequence of passes of one integrator (pass k with seed + k),
// their weighted mean the image, and the spread between passes an estimate of the image's noise;
// an error every pass shares (rc's records, pm's kernel radius) is added as the integrator's
// `bias_estimate`. Renderer::render runs the passes when target_error or time_limit is set
// (docs/accuracy.md, "Target error and time limit").
#pragma once
#include <string>
#include <vector>

namespace vrc {

// A pixel channel's variance `var` about an estimate `mean` in relMSE units, as lib/reference/
// image_metrics.h weighs the true error: var / (b^2 + 1e-2), with b^2 estimated without bias by
// mean^2 - var (E[mean^2] = b^2 + var).
inline double relative_variance(double mean, double var) {
  const double b2 = mean * mean - var;
  return var / ((b2 > 0.0 ? b2 : 0.0) + 1e-2);
}

// The passes' running weighted mean and spread per pixel channel (West's weighted Welford update).
// A pass of weight w (its samples per pixel, pm: its photons) is taken to have variance
// sigma^2 / w, so the mean's variance is sigma^2 / W, with sigma^2 estimated from the passes'
// spread about the mean. With adaptive sampling (render/adaptive_sampling.h) a pass renders some
// pixels only: each pixel has its own weight W_p and count of passes, those of the passes that
// rendered it, and its mean, spread and variance sigma_p^2 / W_p are over those passes.
class PassAccumulator {
 public:
  // A pass of `weight` that rendered every pixel (active null or empty) or only the pixels
  // `active` lists (distinct row-major indices; rgb's other pixels are not read).
  void add(const std::vector<float>& rgb, double weight, const std::vector<int>* active = nullptr);
  int passes() const { return passes_; }
  // The samples over the image: the passes' weights times the share of the pixels each rendered
  // (without adaptive sampling, the sum of the passes' weights).
  double weight() const { return weight_; }
  size_t pixels() const { return weight_p_.size(); }
  double pixel_weight(size_t p) const { return weight_p_[p]; }
  int pixel_passes(size_t p) const { return passes_p_[p]; }
  int last_pass(size_t p) const { return last_p_[p]; }  // the index of the last pass that rendered p
  // sum over p's channels of sigma^2 / (b^2 + 1e-2): W_p times the pixel's share of the relMSE
  // estimate (times its 3 channels); -1 with fewer than 2 passes of the pixel.
  double pixel_rel_variance(size_t p) const;
  std::vector<float> mean() const;
  // The estimated relMSE of mean() against the converged image, defined as lib/reference/
  // image_metrics.h's rel_mse defines the true one (the mean over pixel channels of
  // (a - b)^2 / (b^2 + 1e-2)): var(mean) / (b^2 + 1e-2), with b^2 estimated without bias by
  // mean^2 - var(mean), each pixel's var(mean) = sigma_p^2 / W_p. It measures noise only: an
  // error common to every pass (rc's records, pm's kernel radius) is not in it. -1 with fewer
  // than 2 passes.
  double rel_mse_estimate() const;

 private:
  void add_pixel(const std::vector<float>& rgb, double weight, size_t p);
  std::vector<double> mean_, spread_;  // per channel; spread_: sum over its passes of w (x - mean)^2
  std::vector<double> weight_p_;       // per pixel: W_p
  std::vector<int> passes_p_, last_p_;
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

// The noise of the passes' mean from each pass's own estimate of its variance (pm: from its
// halves, render/pm_pass_noise.h): passes of weight w_k with per-pixel-channel variance V_k make a
// mean of variance sum w_k^2 V_k / W^2, read in relMSE units against the mean image (as the spread
// is: each pass's own image would put a noisier b^2 under it). Beside the passes' spread it is a
// second, independent reading of the same noise: at 2 passes the spread has one degree of freedom
// a pixel channel, and each pass's halves add about as many again.
class PassOwnNoise {
 public:
  // A pass's variance (null or the wrong size: the pass has none, and the mean none after it).
  void add(double weight, const std::vector<float>* variance);
  // The mean's relMSE noise, for the passes' mean image; -1 unless every pass had its variance.
  double of_mean(const std::vector<float>& mean) const;
  // The spread and of_mean() pooled by degrees of freedom, passes - 1 and passes; the spread alone
  // without of_mean() (< 0), of_mean() alone without a spread.
  static double pooled(double spread, double own, int passes);

 private:
  std::vector<double> sum_;  // sum of w_k^2 V_k per pixel channel
  double weight_ = 0;
  bool complete_ = true;
};

// One finished pass as the schedule sees it.
struct PassRecord {
  int size = 1;          // samples per pixel (pt, rc) or photons (pm)
  double share = 1;      // the share of the pixels it rendered (pt with adaptive sampling)
  double time_s = 0;     // its wall time
  double fixed_s = -1;   // the part of time_s that does not scale with size when the integrator
                         // reports it (pm: all but its photons' time); -1: unknown
  double records_s = 0;  // rc: its records' waves (pass 0: what no later pass repeats; a refining
                         // pass: its fixed part's guess until two pass sizes give a fit)
};

// When to stop and how large the next pass is, from the caller's target and limit and the passes
// so far. A pass's cost is modelled as a + b * size: pt's and rc's refining passes by their spp
// (a: the per-pass launch, camera and lookup work; pt's adaptive passes by spp x the share of the
// pixels they render), pm's by its photons (a: the surface term,
// camera pass and gather, which pm reports apart).
struct PassSchedule {
  double target_error = 0;  // relMSE; 0: none
  double time_limit = 0;    // seconds; 0: none
  int base_size = 1;        // the option a pass's size comes from (spp; pm: photons)
  int max_size = 1;         // that option's upper bound
  int min_size = 1;         // the smallest pass (pm: a quarter of the photons, see renderer.cpp)
  bool grows = false;       // pt, rc: the passes double; pm: they stay at base_size
  bool records_pass = false;  // rc: pass 0 makes the records every later pass reuses
  bool bias_margin = false;   // rc: the bias's standard error is added to it at the stop (next_size)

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
  static constexpr double kTailSlack = 0.5;  // see next_size: the room a halving leaves
  // rc's records pass is not one of its image's passes (renderer.cpp): 4 refining passes.
  int min_passes() const { return grows ? kMinPasses + (records_pass ? 1 : 0) : kMinWholePasses; }

  // The first pass's size: pt with a time limit starts at 1 spp to measure the rate; rc's first
  // pass (the records) and pm's are at the option.
  int first_size() const;
  // The first refining pass's size (rc's pass 1; pt's pass 0): 1 with a time limit, else the option.
  int refine_size() const;
  // The predicted seconds of a pass of `size` after `done`, from the last passes' cost model. The
  // model's size is the samples over the image (size x share: a pass that renders half the pixels
  // costs as one of half the spp), the next pass's share taken as the last's.
  double predict(const std::vector<PassRecord>& done, int size) const;
  // After a pass: the next pass's size, or 0 to stop (reason set: "target_error", "bias_floor",
  // "time_limit", "pass_limit"). `elapsed`: seconds since the render began; `weight`: the sum of
  // the passes' samples over the image (PassAccumulator::weight); `noise`: rel_mse_estimate() (-1:
  // none yet); `bias`: the integrator's bias_estimate (-1: none); `bias_stderr`: its standard error
  // where it is measured over the passes (rc's cache check, pm: render/pass_kernel_bias.h; 0: none).
  // With bias_margin (rc) the target is met when noise + bias + bias_stderr reaches it, and the
  // bias is a floor when bias - bias_stderr is above it, so that a check that happens to read low
  // does not stop the render short of the target.
  int next_size(const std::vector<PassRecord>& done, double elapsed, double weight, double noise, double bias,
                std::string& reason, double bias_stderr = 0.0) const;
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
