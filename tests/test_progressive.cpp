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

std::shared_ptr<DeviceScene> fog_point(int size) {
  Scene s;
  load_scene_file(s, std::string(VRC_SOURCE_DIR) + "/tests/scenes/fog_point.json");
  s.camera.width = s.camera.height = size;
  return std::make_shared<DeviceScene>(test::shared_device(), s);
}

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

TEST(Progressive, ScheduleStopsAtTheTargetAndBeforeTheLimit) {
  PassSchedule s;
  s.target_error = 1e-3;
  s.base_size = 4;
  s.max_size = 1 << 24;
  s.resizable = true;
  std::string reason;
  EXPECT_EQ(s.first_size(), 4);
  EXPECT_GT(s.next_size(3, 1.0, 0.1, 4, 0.1, 12, 1e-4, reason), 0);  // fewer than 4 passes: go on
  EXPECT_EQ(s.next_size(4, 1.0, 0.1, 4, 0.1, 16, 1e-3, reason), 0);
  EXPECT_EQ(reason, "target_error");
  // Each pass at most doubles the samples, no more than the estimate says the target needs.
  EXPECT_EQ(s.next_size(4, 1.0, 0.1, 4, 0.1, 16, 1e-1, reason), 16);
  EXPECT_EQ(s.next_size(4, 1.0, 0.1, 4, 0.1, 16, 1.5e-3, reason), int(std::ceil(1.1 * 8)));
  PassSchedule t;
  t.time_limit = 10;
  t.base_size = 16;
  t.max_size = 1 << 24;
  t.resizable = true;
  EXPECT_EQ(t.first_size(), 1);  // a time limit measures the rate on a small pass first
  // 1 s for 10 samples, 8 s gone: the pass that fits in 0.95 * 2 s less the overhead.
  EXPECT_EQ(t.next_size(6, 8.0, 1.0, 10, 0.01, 40, -1, reason), int(std::floor((0.95 * 2 - 0.01) / 0.1)));
  EXPECT_EQ(t.next_size(6, 9.99, 1.0, 10, 0.01, 40, -1, reason), 0);
  EXPECT_EQ(reason, "time_limit");
  t.resizable = false;  // rc, pm: the next whole pass must fit; two may meet a target
  EXPECT_EQ(t.min_passes(), PassSchedule::kMinWholePasses);
  EXPECT_GT(t.next_size(6, 8.0, 1.0, 16, 1.0, 96, -1, reason), 0);
  EXPECT_EQ(t.next_size(6, 8.97, 1.0, 16, 1.0, 96, -1, reason), 0);  // 1.03 s left: no 5 % margin
  EXPECT_EQ(t.next_size(6, 9.5, 1.0, 16, 1.0, 96, -1, reason), 0);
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

TEST(Progressive, RcAndPmRenderPassesWithNewRecordsAndPhotons) {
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
