// Adaptive sampling for pt's progressive passes: which pixels a pass renders, so that its samples go
// where the estimated error is (docs/accuracy.md, "Adaptive sampling (pt)").
//
// The image's relMSE estimate is the mean over pixels of V_p / W_p, V_p = sum over p's channels of
// sigma^2 / (b^2 + 1e-2) (PassAccumulator::pixel_rel_variance), W_p the pixel's samples. A sample
// of pixel p costs c_p (its random numbers drawn, kernels/pt.cl vrc_pt_draws, plus the camera
// ray's share): for a given time sum c_p W_p, sum V_p / W_p is least at W_p proportional to
// sqrt(V_p / c_p) (without costs, sqrt(V_p)). A pass of `spp` sets each pixel's target
// k sqrt(V_p / c_p), k such that the targets cost what the passes so far and this one would cost
// were it to render every pixel, and renders the pixels whose target is at least spp / 2 above
// their samples: the pixels short of their share catch up over the passes, the others wait.
//
// A pixel's V_p in that rule is its 8 neighbours' mean of sqrt(V_q), squared, not its own: a pixel
// whose own estimate were low by chance would be left out and keep that estimate, so the image's
// estimate would read low (32 px bench scenes: true / estimate up to 2.1 with the pixel's own V_p,
// ~1.0 without adaptive sampling). With the neighbours' the choice does not depend on the pixel's
// own samples, and its V_p / W_p stays an unbiased estimate.
#pragma once
#include <vector>
#include "render/progressive.h"

namespace vrc {

class AdaptiveSampling {
 public:
  // Passes that render every pixel before any pass chooses: each pixel's V_p then has 3 degrees of
  // freedom (PassSchedule::kMinPasses).
  static constexpr int kFullPasses = 4;
  // A pixel's sqrt(V_p / c_p) is taken as at least this share of the image's mean: a pixel whose
  // neighbourhood saw no light (V = 0, firefly-prone scenes) keeps a share of the samples.
  static constexpr double kPriorShare = 0.1;
  // A pixel left out of this many passes in a row is rendered in the next whatever its estimate.
  static constexpr int kMostSkipped = 3;
  // A sample's cost beyond its random numbers drawn, in draws: the camera ray and the work item.
  static constexpr double kSampleOverhead = 4;

  // A pass of `weight` spp that rendered `active` (empty: every pixel) of an image of `pixels` drew
  // `draws` random numbers per sample by pixel (Integrator::pixel_cost; empty: not measured, every
  // sample costs the same). Returns the pass's share of a full pass's cost (cost_share).
  double add_pass(const std::vector<float>& draws, double weight, const std::vector<int>& active, size_t pixels);
  // The pixels (row-major indices, ascending) the next pass of `spp` renders, after the passes in
  // `passes` of an image `width` pixels a row; empty: every pixel (the first kFullPasses passes,
  // or when the rule picks them all).
  std::vector<int> pixels(const PassAccumulator& passes, int width, int spp) const;
  // The share of a full pass's cost that a pass of `active` (empty: every pixel) of an image of
  // `pixels` takes: the schedule's size for it (PassRecord::share).
  double cost_share(const std::vector<int>& active, size_t pixels) const;

 private:
  void add_cost(const std::vector<float>& draws, double weight, const std::vector<int>& active);
  double cost(size_t p) const { return kSampleOverhead + (p < draws_.size() ? draws_[p] : 0.0); }
  std::vector<double> draws_, weight_;  // per pixel: mean draws per sample, its samples
};

}  // namespace vrc
