// Progressive rendering (render/progressive.h): the passes' error estimate against the true relMSE,
// the target and the time limit as stop rules, and the options off leaving the one-pass render.
#include <gtest/gtest.h>

#include <vrc.h>

#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <vector>
#include <nlohmann/json.hpp>
#include "core/error.h"
#include "reference/image_metrics.h"
#include "render/progressive.h"
#include "render/renderer.h"
#include "render_image.h"
#include "scene/device_scene.h"
#include "scene/scene.h"

namespace vrc {
namespace {

using test::Image;

std::shared_ptr<DeviceScene> fog_point(int size) { return test::test_scene("fog_point", size); }

// pt's converged image of the scene: many samples (its own noise a small share of the errors
// measured against it).
const std::vector<float>& fog_point_reference() {
  static const std::vector<float> ref = test::render(fog_point(16), "pt", {{"spp", 8192}, {"seed", 1000}}).rgb;
  return ref;
}

TEST(Progressive, AccumulatorEstimatesTheVarianceOfItsMean) {
  // Passes of weight w with noise sigma / sqrt(w) about known values: the estimate is relMSE of the
  // mean, sigma^2 / W / (b^2 + 1e-2), averaged over the pixels.
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  const int n = 3000;
  std::vector<double> truth(n);
  for (int i = 0; i < n; ++i) truth[i] = 0.2 + 0.8 * double(i) / n;
  PassAccumulator acc;
  // relMSE ~3e-3, the range of the targets (at relMSE ~0.03 the estimate runs ~25 % high: 1/b^2 is
  // convex, and b^2 itself is noisy there).
  const double sigma = 0.1;
  const int weights[] = {1, 1, 2, 4, 8};
  for (int w : weights) {
    std::vector<float> pass(n);
    for (int i = 0; i < n; ++i) pass[i] = float(truth[i] + sigma / std::sqrt(double(w)) * normal(rng));
    acc.add(pass, w);
  }
  EXPECT_EQ(acc.passes(), 5);
  EXPECT_DOUBLE_EQ(acc.weight(), 16.0);
  double expected = 0;
  for (int i = 0; i < n; ++i) expected += sigma * sigma / 16.0 / (truth[i] * truth[i] + 1e-2);
  expected /= n;
  EXPECT_NEAR(acc.rel_mse_estimate() / expected, 1.0, 0.1);
  PassAccumulator one;
  one.add(std::vector<float>(n, 1.0f), 1);
  EXPECT_EQ(one.rel_mse_estimate(), -1.0);  // one pass: no spread to estimate from
}

// Passes of `size` samples and the given seconds each (fixed_s unknown): the schedule's view.
std::vector<PassRecord> passes_of(std::initializer_list<std::pair<int, double>> sizes_and_times) {
  std::vector<PassRecord> done;
  for (const auto& [size, time] : sizes_and_times) {
    PassRecord r;
    r.size = size;
    r.time_s = time;
    done.push_back(r);
  }
  return done;
}

TEST(Progressive, ScheduleStopsAtTheTargetAndBeforeTheLimit) {
  PassSchedule s;
  s.target_error = 1e-3;
  s.base_size = 4;
  s.max_size = 1 << 24;
  s.grows = true;
  std::string reason;
  EXPECT_EQ(s.first_size(), 4);
  const auto three = passes_of({{4, 0.1}, {4, 0.1}, {8, 0.2}});
  const auto four = passes_of({{4, 0.1}, {4, 0.1}, {8, 0.2}, {16, 0.4}});
  EXPECT_GT(s.next_size(three, 1.0, 16, 1e-4, -1, reason), 0);  // fewer than 4 passes: go on
  EXPECT_EQ(s.next_size(four, 1.0, 32, 1e-3, -1, reason), 0);
  EXPECT_EQ(reason, "target_error");
  // Each pass at most doubles the samples, no more than the estimate says the target needs.
  EXPECT_EQ(s.next_size(four, 1.0, 32, 1e-1, -1, reason), 32);
  EXPECT_EQ(s.next_size(four, 1.0, 32, 1.5e-3, -1, reason), int(std::ceil(1.1 * 16)));
  PassSchedule t;
  t.time_limit = 10;
  t.base_size = 16;
  t.max_size = 1 << 24;
  t.grows = true;
  EXPECT_EQ(t.first_size(), 1);  // a time limit measures the rate on a small pass first
  // 0.1 + 0.1 s a sample (from the passes of 10 and 20 samples), 9.2 s gone: the pass that ends
  // by kEndShare of the limit with kTimeMargin on its time.
  const auto rate = passes_of({{1, 0.2}, {1, 0.2}, {10, 1.1}, {20, 2.1}});
  auto budget = [](double elapsed) { return (PassSchedule::kEndShare * 10 - elapsed) / (1 + PassSchedule::kTimeMargin); };
  EXPECT_NEAR(t.predict(rate, 5), 0.1 + 0.5, 1e-9);
  EXPECT_EQ(t.next_size(rate, 9.2, 32, -1, -1, reason), int(std::floor((budget(9.2) - 0.1) / 0.1)));
  // 8 s gone: more than kTailShare of the limit is left, so the pass takes half of it.
  EXPECT_EQ(t.next_size(rate, 8.0, 32, -1, -1, reason), int(std::floor((0.5 * budget(8.0) - 0.1) / 0.1)));
  EXPECT_EQ(t.next_size(rate, 9.8, 32, -1, -1, reason), 0);
  EXPECT_EQ(reason, "time_limit");
}

TEST(Progressive, ScheduleAddsTheBiasAndStopsAtItsFloor) {
  PassSchedule s;
  s.target_error = 1e-3;
  s.base_size = 2;
  s.max_size = 1 << 16;
  s.grows = true;
  s.records_pass = true;
  std::string reason;
  // rc: the records pass and four refining passes (the records pass is not one of the image's).
  const auto four = passes_of({{2, 3.0}, {1, 0.2}, {1, 0.2}, {2, 0.2}, {4, 0.4}});
  EXPECT_DOUBLE_EQ(PassSchedule::error_estimate(4e-4, 5e-4), 9e-4);
  EXPECT_EQ(PassSchedule::error_estimate(4e-4, -1), 4e-4);  // no bias estimate: the noise alone
  EXPECT_EQ(PassSchedule::error_estimate(-1, 5e-4), -1);    // no noise estimate yet: none
  EXPECT_EQ(s.next_size(four, 1.0, 10, 4e-4, 5e-4, reason), 0);
  EXPECT_EQ(reason, "target_error");
  // Noise 6e-4 and bias 5e-4: the noise must reach 5e-4, so 1.2 x the samples (10 -> 12).
  EXPECT_EQ(s.next_size(four, 1.0, 10, 6e-4, 5e-4, reason), int(std::ceil(1.1 * 2)));
  // The bias alone above the target: no pass can reach it.
  EXPECT_EQ(s.next_size(passes_of({{2, 3.0}, {2, 0.2}}), 1.0, 4, 1e-4, 2e-3, reason), 0);
  EXPECT_EQ(reason, "bias_floor");
  // A measured bias's standard error: the target must hold with it added (4e-4 + 5e-4 + 2e-4 is
  // above 1e-3), and the floor only when the bias less it is above the target.
  // (rc: bias_margin; past kBiasPasses, where the pooling rule no longer holds the floor back).
  s.bias_margin = true;
  EXPECT_GT(s.next_size(four, 1.0, 10, 4e-4, 5e-4, reason, 2e-4), 0);
  EXPECT_GT(s.next_size(four, 1.0, 10, 1e-4, 1.1e-3, reason, 2e-4), 0);
  EXPECT_EQ(s.next_size(four, 1.0, 10, 1e-4, 1.3e-3, reason, 2e-4), 0);
  EXPECT_EQ(reason, "bias_floor");
}

// A bias estimate pooled over the passes (pm) with its standard error: an unsure one keeps the
// render going at its target and past its floor, up to kBiasPasses passes.
TEST(Progressive, ScheduleWaitsForAPooledBiasToSettle) {
  PassSchedule s;
  s.target_error = 1e-2;
  s.base_size = 1000;
  s.max_size = 1 << 20;
  s.min_size = 250;
  std::string reason;
  const auto two = passes_of({{1000, 0.5}, {1000, 0.5}});
  std::vector<PassRecord> capped(PassSchedule::kBiasPasses, two[0]);
  // Noise 5e-4, bias 1.1e-3 +- 4e-4: the estimate 1.6e-3 meets the target, its bias is 25 % unsure.
  EXPECT_EQ(s.next_size(two, 1.0, 2000, 5e-4, 1.1e-3, reason, 4e-4), 1000);
  EXPECT_EQ(s.next_size(two, 1.0, 2000, 5e-4, 1.1e-3, reason, 2e-4), 0);  // 12 %: settled
  EXPECT_EQ(reason, "target_error");
  EXPECT_EQ(s.next_size(capped, 4.0, 8000, 5e-4, 1.1e-3, reason, 4e-4), 0);  // kBiasPasses: stops
  EXPECT_EQ(reason, "target_error");
  EXPECT_EQ(s.next_size(two, 1.0, 2000, 5e-4, 1.1e-3, reason, 0.0), 0);  // no stderr: as before
  // Above a 1e-3 target: 1.1e-3 - 2 x 4e-4 is under it, so the passes go on; 1.6e-3 - 2 x 2e-4 is not.
  s.target_error = 1e-3;
  EXPECT_EQ(s.next_size(two, 1.0, 2000, 5e-4, 1.1e-3, reason, 4e-4), 1000);
  EXPECT_EQ(s.next_size(two, 1.0, 2000, 5e-4, 1.6e-3, reason, 2e-4), 0);
  EXPECT_EQ(reason, "bias_floor");
  EXPECT_EQ(s.next_size(capped, 4.0, 8000, 5e-4, 1.1e-3, reason, 4e-4), 0);
  EXPECT_EQ(reason, "bias_floor");
}

// A render under `schedule` whose passes cost `cost(k, size)` seconds (of which `fixed(k, size)`
// reported as not scaling, -1 none; `records(k)` rc's records' waves): the passes and the seconds
// at its end.
template <class Cost, class Fixed, class Records>
std::pair<std::vector<PassRecord>, double> simulate(const PassSchedule& schedule, double start, Cost cost, Fixed fixed,
                                                    Records records) {
  std::vector<PassRecord> done;
  double elapsed = start, weight = 0;
  std::string reason;
  for (int size = schedule.first_size(); size > 0;) {
    const int k = int(done.size());
    PassRecord r;
    r.size = size;
    r.time_s = cost(k, size);
    r.fixed_s = fixed(k, size);
    r.records_s = records(k);
    done.push_back(r);
    elapsed += r.time_s;
    weight += size;
    size = schedule.next_size(done, elapsed, weight, -1, -1, reason);
  }
  EXPECT_EQ(reason, "time_limit");
  return {done, elapsed};
}

TEST(Progressive, RcRefiningPassesAreSizedToEndAtTheLimit) {
  // rc at 64 px: the records' pass 2.3 s (2 s of it the records), each refining pass 0.5 s of new
  // records' waves (reported) and 0.11 s a sample per pixel.
  PassSchedule s;
  s.base_size = 2;
  s.max_size = 1 << 16;
  s.grows = true;
  s.records_pass = true;
  auto cost = [](int k, int size) { return k == 0 ? 2.3 : 0.5 + 0.11 * size; };
  auto fixed = [](int, int) { return -1.0; };
  auto records = [](int k) { return k == 0 ? 2.0 : 0.5; };
  EXPECT_EQ(s.first_size(), 2);  // the records are made at the option's spp
  for (double limit : {5.0, 10.0, 20.0}) {
    s.time_limit = limit;
    EXPECT_EQ(s.refine_size(), 1);
    const auto [done, end] = simulate(s, 0.3, cost, fixed, records);  // 0.3 s of planning first
    EXPECT_GE(end, 0.95 * limit) << limit;
    EXPECT_LE(end, limit) << limit;
    EXPECT_GE(done.size(), 3u) << limit;
    EXPECT_GT(done.back().size + done[done.size() - 2].size, 2) << limit;  // the passes grew
  }
}

TEST(Progressive, PmPassesShrinkOnlyNearTheEndAndNoBelowAQuarter) {
  // pm: 1.0 s a pass of 2^18 photons, 0.3 s of it the surface term, camera pass and gather.
  PassSchedule s;
  s.base_size = 1 << 18;
  s.min_size = s.base_size / 4;
  s.max_size = 1 << 28;
  auto cost = [&s](int, int size) { return 0.3 + 0.7 * size / double(s.base_size); };
  auto fixed = [](int, int) { return 0.3; };
  auto records = [](int) { return 0.0; };
  EXPECT_EQ(s.first_size(), 1 << 18);
  for (double limit : {5.0, 10.0, 20.0}) {
    s.time_limit = limit;
    const auto [done, end] = simulate(s, 0.2, cost, fixed, records);
    EXPECT_GE(end, 0.95 * limit) << limit;
    EXPECT_LE(end, limit) << limit;
    // The passes near the end halve what is left (PassSchedule::kTailShare): at most the last
    // three are smaller than the option's photons, none below a quarter.
    for (size_t i = 0; i + 3 < done.size(); ++i) EXPECT_EQ(done[i].size, s.base_size) << limit;
    for (const PassRecord& r : done) EXPECT_GE(r.size, s.min_size) << limit;
  }
  // 0.4 s left: a quarter's pass (0.475 s) does not fit, the render stops.
  s.time_limit = 10;
  std::string reason;
  std::vector<PassRecord> one(1);
  one[0].size = s.base_size;
  one[0].time_s = 1.0;
  one[0].fixed_s = 0.3;
  EXPECT_EQ(s.next_size(one, PassSchedule::kEndShare * 10 - 0.4, 1 << 18, -1, -1, reason), 0);
  EXPECT_EQ(reason, "time_limit");
  // cornell_aniso at 5 s: 0.565 s left after a pass of 84,983 photons in 0.24 s, 0.2 of it fixed.
  // Halving what is left would leave 0.28 s for a quarter's pass predicted at 0.24 (it ran 18 %
  // over its prediction and the render stopped at 0.939 x the limit); the pass takes all of it.
  s.time_limit = 5;
  std::vector<PassRecord> tail(1);
  tail[0].size = 84983;
  tail[0].time_s = 0.24;
  tail[0].fixed_s = 0.2;
  const double end = 0.565, elapsed = PassSchedule::kEndShare * 5 - end;
  const int size = s.next_size(tail, elapsed, 3e6, -1, -1, reason);
  EXPECT_GT(size, s.base_size);  // not halved: the rest of the limit in one pass
  EXPECT_LE((1 + PassSchedule::kTimeMargin) * s.predict(tail, size), end);
  EXPECT_GT((1 + PassSchedule::kTimeMargin) * s.predict(tail, size), 0.9 * end);
}

TEST(Progressive, OwnNoiseOfTheMeanAndPooledWithTheSpread) {
  PassOwnNoise own;
  const std::vector<float> mean(6, 0.0f);  // b = 0: relMSE = variance / 1e-2
  const std::vector<float> v1(6, 4e-5f), v2(6, 1e-5f);
  EXPECT_EQ(own.of_mean(mean), -1.0);  // no pass yet
  own.add(1.0, &v1);
  EXPECT_NEAR(own.of_mean(mean), 4e-3, 1e-9);
  own.add(2.0, &v2);  // (1 x 4e-5 + 4 x 1e-5) / 9
  EXPECT_NEAR(own.of_mean(mean), 8e-5 / 9 / 1e-2, 1e-9);
  // Pooled by degrees of freedom: the spread's passes - 1, the halves' passes.
  EXPECT_NEAR(PassOwnNoise::pooled(3e-3, 1e-3, 2), (3e-3 + 2 * 1e-3) / 3, 1e-15);
  EXPECT_EQ(PassOwnNoise::pooled(3e-3, -1.0, 2), 3e-3);  // no halves: the spread
  EXPECT_EQ(PassOwnNoise::pooled(-1.0, 1e-3, 1), 1e-3);  // no spread: the halves
  own.add(1.0, nullptr);  // a pass without its variance: the mean has none
  EXPECT_EQ(own.of_mean(mean), -1.0);
}

TEST(Progressive, OptionsOffRenderOnePassAsBefore) {
  auto scene = fog_point(16);
  const Image plain = test::render(scene, "pt", {{"spp", 8}, {"seed", 3}});
  const Image off = test::render(scene, "pt", {{"spp", 8}, {"seed", 3}, {"target_error", 0}, {"time_limit", 0}});
  EXPECT_EQ(plain.rgb, off.rgb);
  EXPECT_EQ(off.stats["passes"], 1);
  EXPECT_EQ(off.stats["stop_reason"], "single");
  EXPECT_TRUE(off.stats["error_estimate"].is_null());
}

TEST(Progressive, PtEstimateMatchesTheTrueRelMseAndMeetsTheTarget) {
  auto scene = fog_point(16);
  const std::vector<float>& ref = fog_point_reference();
  double previous_spp = 0;
  for (double target : {1e-2, 2e-3}) {
    const Image im = test::render(scene, "pt", {{"spp", 4}, {"target_error", target}});
    ASSERT_TRUE(im.stats["error_estimate"].is_number());
    const double estimate = im.stats["error_estimate"], truth = rel_mse(im.rgb, ref);
    EXPECT_EQ(im.stats["stop_reason"], "target_error");
    EXPECT_GE(im.stats["passes"].get<int>(), PassSchedule::kMinPasses);
    EXPECT_LE(estimate, target);
    EXPECT_LT(truth, 1.5 * target) << "target " << target;
    EXPECT_GT(estimate / truth, 0.5) << "target " << target << " estimate " << estimate << " true " << truth;
    EXPECT_LT(estimate / truth, 2.0) << "target " << target << " estimate " << estimate << " true " << truth;
    EXPECT_GT(im.stats["spp_total"].get<double>(), previous_spp);  // a tighter target takes more samples
    previous_spp = im.stats["spp_total"];
  }
}

TEST(Progressive, TimeLimitStopsWithinTheLimit) {
  auto scene = fog_point(16);
  const double limit = 1.0;
  const Image im = test::render(scene, "pt", {{"time_limit", limit}});
  EXPECT_EQ(im.stats["stop_reason"], "time_limit");
  // elapsed_s: since the render began, the planner's time too (what the limit bounds).
  EXPECT_LE(im.stats["elapsed_s"].get<double>(), 1.25 * limit);  // generous: bench/target-error measures it
  EXPECT_GE(im.stats["elapsed_s"].get<double>(), 0.5 * limit);
  EXPECT_LE(im.stats["time_s"].get<double>(), im.stats["elapsed_s"].get<double>());
  EXPECT_GE(im.stats["passes"].get<int>(), 2);
}

TEST(Progressive, RcAndPmReachTheTargetInPasses) {
  auto scene = fog_point(16);
  const std::vector<float>& ref = fog_point_reference();
  for (const char* integrator : {"rc", "pm"}) {
    std::map<std::string, double> options = {{"target_error", 5e-3}};
    if (std::string(integrator) == "pm") options["photons"] = 1 << 15;
    if (std::string(integrator) == "rc")  // fewer samples a record: four passes in a few seconds
      for (const char* name : {"record_samples_ms", "record_samples_surfaces", "record_samples_irradiance"})
        options[name] = 32;
    const Image im = test::render(scene, integrator, options);
    ASSERT_TRUE(im.stats["error_estimate"].is_number()) << integrator;
    const double estimate = im.stats["error_estimate"], truth = rel_mse(im.rgb, ref);
    EXPECT_EQ(im.stats["stop_reason"], "target_error") << integrator;
    EXPECT_GE(im.stats["passes"].get<int>(), PassSchedule::kMinWholePasses) << integrator;
    // The estimate sees the noise; the truth holds the bias as well, so the estimate is a lower bound.
    EXPECT_LE(estimate, truth * 1.5) << integrator << " estimate " << estimate << " true " << truth;
    EXPECT_LT(truth, 0.05) << integrator;
    if (std::string(integrator) != "rc") continue;
    // rc's bias is its cache check over the refining passes: none in the records pass (not in the
    // image), the first batch in pass 1, again in pass 2; the estimate no longer only a lower bound.
    const std::vector<double> checked = im.stats["pass_cache_check_pixels"];
    ASSERT_GE(checked.size(), 3u);
    EXPECT_EQ(checked[0], 0.0);
    EXPECT_GT(checked[1], 0.0);
    EXPECT_GE(checked[2], checked[1]);
    ASSERT_TRUE(im.stats["bias_estimate"].is_number());
    EXPECT_TRUE(im.stats["bias_estimate_stderr"].is_number());
    EXPECT_GE(estimate, truth / 2.5) << "estimate " << estimate << " true " << truth;
  }
}

TEST(Progressive, RcRefiningPassesReuseTheFirstPassRecords) {
  auto scene = fog_point(16);
  for (int reuse_cache : {1, 0}) {
    Renderer r(test::shared_device(), "rc");
    r.set_scene(scene);
    r.set_int("reuse_cache", reuse_cache);  // off: the records still serve the passes, then go
    for (const char* name : {"record_samples_ms", "record_samples_surfaces", "record_samples_irradiance"})
      r.set_int(name, 32);
    const double limit = 2.0;
    r.set_float("time_limit", float(limit));
    r.render();
    const nlohmann::json stats = nlohmann::json::parse(r.stats_json());
    ASSERT_GE(stats["passes"].get<int>(), 3) << stats.dump();
    const std::vector<double> made = stats["pass_records_made"];
    ASSERT_EQ(made.size(), stats["passes"].get<size_t>());
    EXPECT_GT(made[0], 0.0);
    // A refining pass makes records only where its new camera points fall outside every record:
    // a quarter of pass 0's count per pass of its spp (a larger pass, such as one sized to what is
    // left of the limit, has more new points: under ASan, where the passes are slower and so sized
    // otherwise, pass 2 made 151 against pass 0's 370).
    const std::vector<double> spp = stats["pass_spp"];
    for (size_t k = 1; k < made.size(); ++k)
      EXPECT_LT(made[k], 0.25 * made[0] * std::max(1.0, spp[k] / spp[0])) << "pass " << k << " " << stats["pass_spp"].dump();
    EXPECT_EQ(stats["cache"]["held_records"], 1.0);
    EXPECT_GT(stats["cache"]["reused_records"].get<double>(), 0.9 * made[0]);
    EXPECT_EQ(stats["stop_reason"], "time_limit");
    EXPECT_GE(stats["elapsed_s"].get<double>(), 0.8 * limit);  // generous: bench/target-error measures it
    EXPECT_LE(stats["elapsed_s"].get<double>(), 1.1 * limit);
    // The check runs under a time limit too.
    ASSERT_TRUE(stats["bias_estimate"].is_number());
    EXPECT_GE(stats["bias_estimate"].get<double>(), 0.0);
    EXPECT_TRUE(stats["noise_estimate"].is_number());
    // After the passes the records stay for the next render by reuse_cache's rule.
    r.set_float("time_limit", 0.0f);
    r.render();
    const double reused = nlohmann::json::parse(r.stats_json())["cache"]["reused_records"];
    if (reuse_cache)
      EXPECT_GT(reused, 0.0);
    else
      EXPECT_EQ(reused, 0.0);
  }
}

TEST(Progressive, BadValuesAreRefusedAndChangeNothing) {
  Renderer r(test::shared_device(), "pt");
  r.set_float("target_error", 0.01f);
  for (float bad : {-1.0f, std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    EXPECT_THROW(r.set_float("target_error", bad), Error);
    EXPECT_THROW(r.set_float("time_limit", bad), Error);
  }
  EXPECT_FLOAT_EQ(r.get_float("target_error"), 0.01f);
  EXPECT_FLOAT_EQ(r.get_float("time_limit"), 0.0f);
}

struct PassLog {
  std::vector<double> estimates;
  int width = 0;
};

bool log_pass(void* user, int pass, double estimate, const float* rgb, int width, int height) {
  auto* log = static_cast<PassLog*>(user);
  EXPECT_EQ(pass, int(log->estimates.size()));
  EXPECT_TRUE(rgb != nullptr && height == width);
  log->estimates.push_back(estimate);
  log->width = width;
  return true;
}

TEST(Progressive, CApiSetsTheOptionsAndReportsThePassesAndTheEstimate) {
  VRCDevice device = vrcNewDevice(nullptr);
  ASSERT_NE(device, nullptr);
  VRCScene scene = vrcNewScene(device);
  ASSERT_EQ(vrcSceneLoadFile(scene, (std::string(VRC_SOURCE_DIR) + "/tests/scenes/fog_point.json").c_str()),
            VRC_ERROR_NONE);
  float origin[3], target[3], up[3], fov;
  ASSERT_EQ(vrcGetSceneCamera(scene, origin, target, up, &fov, nullptr, nullptr), VRC_ERROR_NONE);
  ASSERT_EQ(vrcSceneSetCamera(scene, origin, target, up, fov, 16, 16), VRC_ERROR_NONE);
  ASSERT_EQ(vrcCommitScene(scene), VRC_ERROR_NONE);
  VRCRenderer renderer = vrcNewRenderer(device, "pt");
  ASSERT_EQ(vrcSetRendererScene(renderer, scene), VRC_ERROR_NONE);
  EXPECT_EQ(vrcSetRenderer1f(renderer, "target_error", -0.5f), VRC_ERROR_INVALID_ARGUMENT);
  const char* message = nullptr;
  EXPECT_EQ(vrcGetError(device, &message), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(message).find("target_error"), std::string::npos) << message;
  EXPECT_EQ(vrcSetRenderer1f(renderer, "target_error", 1e-2f), VRC_ERROR_NONE);
  float value = 0;
  EXPECT_EQ(vrcGetRenderer1f(renderer, "target_error", &value), VRC_ERROR_NONE);
  EXPECT_FLOAT_EQ(value, 1e-2f);
  PassLog log;
  EXPECT_EQ(vrcSetRendererPassFunction(nullptr, &log_pass, &log), VRC_ERROR_INVALID_ARGUMENT);
  vrcGetError(nullptr, nullptr);
  ASSERT_EQ(vrcSetRendererPassFunction(renderer, &log_pass, &log), VRC_ERROR_NONE);
  ASSERT_EQ(vrcRender(renderer), VRC_ERROR_NONE);
  const nlohmann::json stats = nlohmann::json::parse(vrcGetRendererStats(renderer));
  EXPECT_EQ(stats["passes"].get<size_t>(), log.estimates.size());
  EXPECT_EQ(log.width, 16);
  EXPECT_EQ(log.estimates.front(), -1.0);
  EXPECT_DOUBLE_EQ(stats["error_estimate"].get<double>(), log.estimates.back());
  EXPECT_LE(stats["error_estimate"].get<double>(), 1e-2);
  vrcReleaseRenderer(renderer);
  vrcReleaseScene(scene);
  vrcReleaseDevice(device);
}

}  // namespace
}  // namespace vrc
