// Adaptive sampling of pt's progressive passes (render/adaptive_sampling.h): the accumulator's
// per-pixel weights against a direct computation, the allocation against the variance, pt's
// estimate against its true error with the option on, and the option off leaving the images as
// they were.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <string>
#include <vector>
#include "reference/image_metrics.h"
#include "render/adaptive_sampling.h"
#include "render/progressive.h"
#include "render_image.h"

namespace vrc {
namespace {

using test::Image;

// The pixels' relMSE estimate computed as its definition reads, from every pass's values kept:
// per pixel the weighted mean over the passes that rendered it, sigma^2 = sum w (x - mean)^2 /
// (n - 1), var(mean) = sigma^2 / W, b^2 = mean^2 - var(mean).
struct DirectPasses {
  std::vector<std::vector<std::pair<double, double>>> values;  // per channel: (weight, value)
  double estimate(std::vector<double>& mean) const {
    double sum = 0;
    mean.assign(values.size(), 0.0);
    for (size_t i = 0; i < values.size(); ++i) {
      double w = 0, wx = 0;
      for (const auto& [weight, x] : values[i]) w += weight, wx += weight * x;
      mean[i] = wx / w;
      double spread = 0;
      for (const auto& [weight, x] : values[i]) spread += weight * (x - mean[i]) * (x - mean[i]);
      const double var = spread / double(values[i].size() - 1) / w;
      sum += var / (std::max(mean[i] * mean[i] - var, 0.0) + 1e-2);
    }
    return sum / double(values.size());
  }
};

TEST(AdaptiveSampling, AccumulatorWithPixelWeightsMatchesADirectComputation) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uniform;
  const int pixels = 200;
  PassAccumulator acc;
  DirectPasses direct;
  direct.values.resize(3 * pixels);
  double weight = 0;
  const int weights[] = {1, 1, 2, 4, 8, 16, 32};
  for (int k = 0; k < 7; ++k) {
    std::vector<float> rgb(3 * pixels);
    for (float& v : rgb) v = float(0.5 + uniform(rng));
    std::vector<int> active;  // the first passes every pixel, then a random half of them
    if (k >= 2)
      for (int p = 0; p < pixels; ++p)
        if (uniform(rng) < 0.5) active.push_back(p);
    for (int p = 0; p < pixels; ++p) {
      if (k >= 2 && std::find(active.begin(), active.end(), p) == active.end()) continue;
      for (int c = 0; c < 3; ++c) direct.values[3 * p + c].push_back({double(weights[k]), double(rgb[3 * p + c])});
    }
    acc.add(rgb, weights[k], &active);
    weight += weights[k] * (active.empty() ? 1.0 : double(active.size()) / pixels);
  }
  std::vector<double> mean;
  const double expected = direct.estimate(mean);
  EXPECT_NEAR(acc.rel_mse_estimate() / expected, 1.0, 1e-9);
  EXPECT_NEAR(acc.weight(), weight, 1e-9);
  const std::vector<float> image = acc.mean();
  for (size_t i = 0; i < mean.size(); ++i) EXPECT_NEAR(image[i], mean[i], 1e-6) << i;
  for (int p = 0; p < pixels; ++p) {
    double w = 0;
    for (const auto& pass : direct.values[3 * p]) w += pass.first;
    EXPECT_DOUBLE_EQ(acc.pixel_weight(p), w);
    EXPECT_EQ(acc.pixel_passes(p), int(direct.values[3 * p].size()));
  }
  // Bad input changes nothing: an image of another size, a pixel outside it.
  std::vector<int> outside = {pixels};
  EXPECT_ANY_THROW(acc.add(std::vector<float>(3 * pixels + 3, 1.0f), 1));
  EXPECT_ANY_THROW(acc.add(std::vector<float>(3 * pixels, 1.0f), 1, &outside));
  EXPECT_EQ(acc.passes(), 7);
  EXPECT_NEAR(acc.rel_mse_estimate() / expected, 1.0, 1e-9);
}

TEST(AdaptiveSampling, AllocationPutsTheSamplesWhereTheVarianceIs) {
  // Pixels of one value with noise sigma_p / sqrt(w) per pass of weight w: the top half sigma 0.4,
  // the bottom half 0.1, and a 3 x 3 corner dark (no light in any pass: its centre's neighbours
  // have no variance either). The passes double as pt's do.
  std::mt19937 rng(5);
  std::normal_distribution<double> normal;
  const int width = 20, pixels = width * width, dark = width + 1;  // the corner's centre
  auto is_dark = [&](int p) { return p % width < 3 && p / width < 3; };
  auto sigma = [&](int p) { return is_dark(p) ? 0.0 : p < pixels / 2 ? 0.4 : 0.1; };
  PassAccumulator acc;
  AdaptiveSampling sampler;  // no costs: every sample costs the same
  std::vector<int> last_rendered(pixels, -1);
  int spp = 1;
  for (int k = 0; k < 14; ++k) {
    const std::vector<int> active = sampler.pixels(acc, width, spp);
    if (k < AdaptiveSampling::kFullPasses) {
      EXPECT_TRUE(active.empty());  // the first passes: every pixel
    }
    std::vector<float> rgb(3 * pixels);
    for (int p = 0; p < pixels; ++p)
      for (int c = 0; c < 3; ++c)
        rgb[3 * p + c] = float((is_dark(p) ? 0.0 : 0.5) + sigma(p) / std::sqrt(double(spp)) * normal(rng));
    for (int p = 0; p < pixels; ++p) {
      const bool rendered = active.empty() || std::binary_search(active.begin(), active.end(), p);
      if (rendered) {
        last_rendered[p] = k;
      } else {
        EXPECT_LT(k - last_rendered[p], AdaptiveSampling::kMostSkipped + 1) << "pixel " << p;
      }
    }
    acc.add(rgb, spp, &active);
    spp = std::max(1, int(acc.weight()));
  }
  double left = 0, right = 0;
  for (int p = 0; p < pixels; ++p)
    if (!is_dark(p)) (p < pixels / 2 ? left : right) += acc.pixel_weight(p);
  // The optimum is W_p proportional to sigma_p / sqrt(b^2 + 1e-2): 4 x; the passes' granularity
  // and the floors leave it short of that, but well above even.
  EXPECT_GT(left / right, 2.0);
  EXPECT_LT(left / right, 5.0);
  EXPECT_GT(acc.pixel_passes(dark), 14 / (AdaptiveSampling::kMostSkipped + 1));  // not starved
}

// The top half's samples have 4 x the noise of the bottom half's; returns the top's samples over
// the bottom's after 14 passes, with the top's samples 16 x as costly as the bottom's or not.
double top_over_bottom_samples(bool costly_top) {
  std::mt19937 rng(3);
  std::normal_distribution<double> normal;
  const int width = 20, pixels = width * width;
  std::vector<float> draws(pixels);  // random numbers drawn per sample: cost 4 + 252 against 4 + 12
  for (int p = 0; p < pixels; ++p) draws[p] = p < pixels / 2 && costly_top ? 252.0f : 12.0f;
  PassAccumulator acc;
  AdaptiveSampling sampler;
  int spp = 1;
  for (int k = 0; k < 14; ++k) {
    const std::vector<int> active = sampler.pixels(acc, width, spp);
    std::vector<float> rgb(3 * pixels);
    for (int p = 0; p < pixels; ++p)
      for (int c = 0; c < 3; ++c) rgb[3 * p + c] = float(0.5 + (p < pixels / 2 ? 0.4 : 0.1) / std::sqrt(double(spp)) * normal(rng));
    acc.add(rgb, spp, &active);
    const double share = sampler.add_pass(draws, spp, active, pixels);
    spp = std::max(1, int(acc.weight() / share));
  }
  double top = 0, bottom = 0;
  for (int p = 0; p < pixels; ++p) (p < pixels / 2 ? top : bottom) += acc.pixel_weight(p);
  return top / bottom;
}

TEST(AdaptiveSampling, AllocationWeighsTheSamplesByTheirCost) {
  // W_p ~ sqrt(V_p / c_p): 4 x the noise at the same cost takes about 4 x the samples (the passes'
  // granularity and floors leave it short); at 16 x the cost, sqrt(16 / 16) = about as many.
  const double same_cost = top_over_bottom_samples(false);
  EXPECT_GT(same_cost, 2.0);
  const double costly = top_over_bottom_samples(true);
  EXPECT_LT(costly, 0.5 * same_cost);
  EXPECT_GT(costly, 0.5);
  EXPECT_LT(costly, 2.0);
  // A pass's size for the schedule is its share of a full pass's cost, not of the pixels: the
  // costly half of 4 pixels (cost 4 + 252 against 4 + 12) is 16 / 17 of a full pass.
  AdaptiveSampling sampler;
  EXPECT_DOUBLE_EQ(sampler.add_pass({252, 252, 12, 12}, 1, {}, 4), 1.0);
  EXPECT_NEAR(sampler.cost_share({0, 1}, 4), 16.0 / 17.0, 1e-12);
  EXPECT_NEAR(AdaptiveSampling().cost_share({0, 1}, 4), 0.5, 1e-12);  // costs unmeasured: the pixels' share
}

TEST(AdaptiveSampling, ScheduleCostsAPassByItsSamplesOverTheImage) {
  // Passes costing 0.1 s + 1 s per spp over the whole image: a pass that rendered half the pixels
  // at 8 spp took as long as one of 4 spp, and the next pass is predicted as it.
  PassSchedule s;
  s.grows = true;
  std::vector<PassRecord> done(3);
  const int sizes[] = {1, 2, 8};
  const double shares[] = {1.0, 1.0, 0.5};
  for (int i = 0; i < 3; ++i) {
    done[i].size = sizes[i];
    done[i].share = shares[i];
    done[i].time_s = 0.1 + 1.0 * sizes[i] * shares[i];
  }
  EXPECT_NEAR(s.predict(done, 16), 0.1 + 8.0, 1e-9);
}

// fog_point at 16 px: pt's converged image (the noise of 8192 spp a small share of the errors).
std::shared_ptr<DeviceScene> fog_point() { return test::test_scene("fog_point", 16); }
const std::vector<float>& fog_point_reference() {
  static const std::vector<float> ref = test::render(fog_point(), "pt", {{"spp", 8192}, {"seed", 1000}}).rgb;
  return ref;
}

TEST(AdaptiveSampling, PtReachesTheTargetWithAnHonestEstimate) {
  const std::vector<float>& ref = fog_point_reference();
  for (double target : {1e-2, 2e-3}) {
    const Image im = test::render(fog_point(), "pt", {{"spp", 4}, {"target_error", target}, {"adaptive", 1}});
    const double estimate = im.stats["error_estimate"], truth = rel_mse(im.rgb, ref);
    EXPECT_EQ(im.stats["stop_reason"], "target_error");
    EXPECT_LE(estimate, target);
    EXPECT_GT(estimate / truth, 0.5) << "target " << target << " estimate " << estimate << " true " << truth;
    EXPECT_LT(estimate / truth, 2.0) << "target " << target << " estimate " << estimate << " true " << truth;
    // Some pass rendered only a part of the pixels, and the samples are the pixels' samples.
    double least_share = 1, samples = 0;
    const auto& shares = im.stats["pass_pixel_share"];
    ASSERT_EQ(shares.size(), im.stats["pass_spp"].size());
    for (size_t k = 0; k < shares.size(); ++k) {
      least_share = std::min(least_share, shares[k].get<double>());
      samples += shares[k].get<double>() * im.stats["pass_spp"][k].get<double>() * 256;
    }
    EXPECT_LT(least_share, 1.0);
    EXPECT_NEAR(im.stats["samples"].get<double>(), samples, 0.5);
  }
}

TEST(AdaptiveSampling, OffRendersEveryPixelEveryPassAsBefore) {
  // adaptive 0: the image is the weighted mean of one-pass renders at the passes' sizes and seeds
  // seed + k, bit for bit (as every progressive pt render was before adaptive sampling).
  const Image off = test::render(fog_point(), "pt", {{"spp", 4}, {"seed", 9}, {"target_error", 5e-3}, {"adaptive", 0}});
  EXPECT_FALSE(off.stats.contains("pass_pixel_share"));
  PassAccumulator passes;
  const auto& spp = off.stats["pass_spp"];
  for (size_t k = 0; k < spp.size(); ++k) {
    const Image pass = test::render(fog_point(), "pt", {{"spp", spp[k].get<double>()}, {"seed", 9.0 + double(k)}});
    passes.add(pass.rgb, spp[k].get<double>());
  }
  EXPECT_EQ(off.rgb, passes.mean());
  EXPECT_EQ(off.stats["error_estimate"].get<double>(), passes.rel_mse_estimate());
}

}  // namespace
}  // namespace vrc
