// Adaptive sampling for pt's progressive passes: which pixels a pass renders, so that its samples go
// where the estimated error is (docs/accuracy.md, "Adaptive sampling").
//
// The image's relMSE estimate is the mean over pixels of V_p / W_p, V_p = sum over p's channels of
// sigma^2 / (b^2 + 1e-2) (PassAccumulator::pixel_rel_variance), W_p the pixel's samples. For a
// given number of samples, sum V_p / W_p is least at W_p proportional to sqrt(V_p). A pass of `spp`
// sets each pixel's target c sqrt(V_p), c such that the targets sum to the samples after the pass
// were it to render every pixel, and renders the pixels whose target is at least spp / 2 above their
// samples: the pixels short of their share catch up over the passes, the others wait.
//
// A pixel's V_p in that rule is its 8 neighbours' mean of sqrt(V_q), not its own: a pixel whose own
// estimate were low by chance would be left out and keep that estimate, so the image's estimate
// would read low (32 px bench scenes: true / estimate up to 2.1 with the pixel's own V_p, ~1.0
// without adaptive sampling). With the neighbours' the choice is independent of the pixel's own
// samples, and its V_p / W_p stays an unbiased estimate.
#pragma once
#include <vector>
#include "render/progressive.h"

namespace vrc {

struct AdaptiveSampling {
  // Passes that render every pixel before any pass chooses: each pixel's V_p then has 3 degrees of
  // freedom (PassSchedule::kMinPasses).
  static constexpr int kFullPasses = 4;
  // A pixel's sqrt(V_p) is taken as at least this share of the image's mean: a pixel whose passes
  // saw no light (V_p = 0, firefly-prone scenes) keeps a share of the samples.
  static constexpr double kPriorShare = 0.1;
  // A pixel left out of this many passes in a row is rendered in the next whatever its estimate, so
  // that an estimate low by chance is tested again (the estimate of a pixel that is not rendered
  // does not change).
  static constexpr int kMostSkipped = 3;

  // The pixels (row-major indices, ascending) the next pass of `spp` renders, after the passes in
  // `passes` of an image `width` pixels a row; empty: every pixel (the first kFullPasses passes,
  // or when the rule picks them all).
  static std::vector<int> pixels(const PassAccumulator& passes, int width, int spp);
};

}  // namespace vrc
