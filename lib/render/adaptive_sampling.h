// Adaptive sampling for pt's progressive passes: which pixels a pass renders, so that its samples go
// where the estimated error is (docs/accuracy.md, "Adaptive sampling").
//
// The image's relMSE estimate is the mean over pixels of V_p / W_p, V_p = sum over p's channels of
// sigma^2 / (b^2 + 1e-2) (PassAccumulator::pixel_rel_variance), W_p the pixel's samples. For a
// given number of samples, sum V_p / W_p is least at W_p proportional to sqrt(V_p). A pass of `spp`
// sets each pixel's target c sqrt(V_p), c such that the targets sum to the samples after the pass
// were it to render every pixel, and renders the pixels whose target is at least spp / 2 above their
// samples: the pixels short of their share catch up over the passes, the others wait.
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
  // `passes`; empty: every pixel (the first kFullPasses passes, or when the rule picks them all).
  static std::vector<int> pixels(const PassAccumulator& passes, int spp);
};

}  // namespace vrc
