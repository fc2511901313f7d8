// The photon-mapping integrator "pm" (lib/render/photon_map.cpp, kernels/pm.cl) against the
// Mitsuba 3 references of the validation scenes, its convergence with the photon count, and the
// properties every integrator owes: the same image for the same seed, black without lights,
// no non-finite pixel.
//
// pm is biased (fixed-radius density estimates: blur, and light lost where a ball reaches past a
// medium's boundary or a surface's edge); its bias shrinks as the radii shrink with more photons.
// Bounds, measured at 64^2: the means at 2^18 photons are 0.977-0.996 of the references on the
// scenes below, 0.985-0.999 at 2^20 (docs/photon-mapping.md).
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>
#include <random>
#include "device/device.h"
#include "io/image_io.h"
#include "reference/image_metrics.h"
#include "render/kernel_bias.h"
#include "render/pass_kernel_bias.h"
#include "render/pm_pass_noise.h"
#include "render/renderer.h"
#include "scene/device_scene.h"
#include "scene/scene.h"
#include "render_image.h"
#include "scene_builders.h"

using namespace vrc;

namespace {

std::shared_ptr<DeviceScene> test_scene(const std::string& name) {
  Scene s;
  load_scene_file(s, std::string(VRC_SOURCE_DIR) + "/tests/scenes/" + name + ".json");
  return std::make_shared<DeviceScene>(test::shared_device(), s);
}

std::vector<float> reference(const std::string& name) {
  int w = 0, h = 0;
  std::vector<float> ref;
  read_exr(std::string(VRC_SOURCE_DIR) + "/tests/data/" + name + ".exr", w, h, ref);
  return ref;
}

std::vector<float> render_pm(const std::shared_ptr<DeviceScene>& scene, int photons, int seed = 1) {
  Renderer r(test::shared_device(), "pm");
  r.set_int("photons", photons);
  r.set_int("seed", seed);
  r.set_scene(scene);
  r.render();
  return r.framebuffer();
}

double mean(const std::vector<float>& v) {
  double m = 0;
  for (float x : v) m += x;
  return m / double(v.size());
}

}  // namespace

TEST(PhotonMap, AgreesWithMitsubaAndConvergesWithThePhotonCount) {
  // A point light above a fog box on a floor (chromatic extinction), and an area light outside a
  // medium: the volume and surface maps both carry most of the indirect light.
  for (const char* name : {"fog_point", "area_outside"}) {
    SCOPED_TRACE(name);
    auto scene = test_scene(name);
    const std::vector<float> ref = reference(name);
    const std::vector<float> few = render_pm(scene, 1 << 16), many = render_pm(scene, 1 << 19);
    for (float x : many) ASSERT_TRUE(std::isfinite(x));
    const double ratio = mean(many) / mean(ref);
    std::cout << "[ pm/mitsuba ] " << name << ": mean " << ratio << ", relMSE 2^16 " << rel_mse(few, ref)
              << ", 2^19 " << rel_mse(many, ref) << "\n";
    EXPECT_NEAR(ratio, 1.0, 0.03);
    EXPECT_LT(rel_mse(many, ref), rel_mse(few, ref));  // more photons: less noise and a smaller radius
  }
}

// Issue 30, item 4: in a sigma_t 5000 smoke (albedo 0.99) the camera's first collisions sit in the
// thin fringe, the ball's photons in the dense core behind it. Dividing their scattered power by
// sigma_s at the query read +83 % against pt (0.262 against 0.143 at 32^2); the photons now carry
// fluence (power over their own sigma_s) and read -10 %, the thick-media skin bias
// docs/robustness.md describes.
TEST(PhotonMap, ADenseGridIsNotReadBrightAtItsFringe) {
  Scene s;
  load_scene_file(s, std::string(VRC_SOURCE_DIR) + "/tests/scenes/smoke_point.json");
  s.camera.width = s.camera.height = 32;
  s.media[0].sigma_t = vec3(5000.0f);
  s.media[0].albedo = vec3(0.99f);
  auto scene = std::make_shared<DeviceScene>(test::shared_device(), s);
  Renderer pt(test::shared_device(), "pt");
  pt.set_int("spp", 32);
  pt.set_scene(scene);
  pt.render();
  const double pm = mean(render_pm(scene, 1 << 18)), ref = mean(pt.framebuffer());
  std::cout << "[ pm/pt ] sigma_t 5000 smoke: " << pm / ref << "\n";
  EXPECT_LT(pm / ref, 1.05);
  EXPECT_GT(pm / ref, 0.8);
}

// Issue 29: pm reports its kernel-radius bias (render/kernel_bias.h), the error every pass shares,
// as bias_estimate. Against the bias measured on fog_point at 16^2 (the mean of 4 passes against a
// pt reference, the reference's noise and the passes' noise of the mean subtracted): with 512
// photons per ball the bias dominates and the estimate holds it within 1.5x (4.7e-3 against
// 3.8e-3); with a radius 6.3x smaller it is a tenth of that or less (1.1e-4).
TEST(PhotonMap, EstimatesItsKernelRadiusBias) {
  Scene s;
  load_scene_file(s, std::string(VRC_SOURCE_DIR) + "/tests/scenes/fog_point.json");
  s.camera.width = s.camera.height = 16;
  auto scene = std::make_shared<DeviceScene>(test::shared_device(), s);
  std::vector<float> half[2];
  for (int k = 0; k < 2; ++k) {
    Renderer pt(test::shared_device(), "pt");
    pt.set_int("spp", 1024);
    pt.set_int("seed", 900001 + k);
    pt.set_scene(scene);
    pt.render();
    half[k] = pt.framebuffer();
  }
  std::vector<float> ref(half[0].size());
  for (size_t i = 0; i < ref.size(); ++i) ref[i] = 0.5f * (half[0][i] + half[1][i]);
  const double ref_noise = rel_mse(half[0], half[1]) / 4;  // ~ (a - b)^2 / 4 / (b^2 + eps): the mean's own relMSE

  // The passes' mean bias_estimate, and the bias measured.
  auto measure = [&](float pm_k, int photons, double& estimate, double& measured) {
    const int passes = 4;
    std::vector<std::vector<float>> images;
    estimate = 0;
    for (int k = 0; k < passes; ++k) {
      Renderer r(test::shared_device(), "pm");
      r.set_int("photons", photons);
      r.set_float("pm_k", pm_k);
      r.set_int("seed", k + 1);
      r.set_scene(scene);
      r.render();
      images.push_back(r.framebuffer());
      const nlohmann::json stats = nlohmann::json::parse(r.stats_json());
      EXPECT_GE(double(stats["bias_estimate"]), 0.0);
      EXPECT_GE(double(stats["bias_estimate_stderr"]), 0.0);
      estimate += double(stats["bias_estimate"]) / passes;
    }
    std::vector<float> mean_image(ref.size(), 0.0f);
    double noise = 0;  // one pass's relMSE from the passes' spread
    for (size_t i = 0; i < ref.size(); ++i) {
      double m = 0, m2 = 0;
      for (const auto& im : images) m += im[i] / double(passes);
      for (const auto& im : images) m2 += (im[i] - m) * (im[i] - m) / double(passes - 1);
      mean_image[i] = float(m);
      noise += m2 / (double(ref[i]) * ref[i] + 1e-2) / double(ref.size());
    }
    measured = rel_mse(mean_image, ref) - ref_noise - noise / passes;
    std::cout << "[ pm bias ] pm_k " << pm_k << ": estimate " << estimate << ", measured " << measured
              << ", one pass's noise " << noise << "\n";
  };
  double wide_estimate, wide_measured, narrow_estimate, narrow_measured;
  measure(512.0f, 1 << 16, wide_estimate, wide_measured);
  measure(8.0f, 1 << 18, narrow_estimate, narrow_measured);  // a radius 6.3x smaller
  EXPECT_GT(wide_measured, 1e-3);  // the case is one where the bias shows
  EXPECT_LT(wide_estimate, 1.5 * wide_measured);
  EXPECT_GT(wide_estimate, wide_measured / 1.5);
  EXPECT_LT(narrow_estimate, 0.1 * wide_estimate);

  // A progressive render pools the steps over its passes (render/pass_kernel_bias.h): its bias
  // estimate holds the wide case's measured bias within 1.5x as the passes' mean did.
  Renderer r(test::shared_device(), "pm");
  r.set_int("photons", 1 << 16);
  r.set_float("pm_k", 512.0f);
  r.set_float("target_error", 1e-2f);
  r.set_scene(scene);
  r.render();
  const nlohmann::json stats = nlohmann::json::parse(r.stats_json());
  const double pooled = stats["bias_estimate"];
  std::cout << "[ pm bias ] pooled over " << stats["passes"] << " passes: " << pooled << "\n";
  EXPECT_GE(int(stats["passes"]), 2);
  EXPECT_LT(pooled, 1.5 * wide_measured);
  EXPECT_GT(pooled, wide_measured / 1.5);
  EXPECT_GT(double(stats["pm_bias_multiple"]), 0.5 * KernelBias::kStepToBias);  // a fringe's bias, or near it
}

namespace {

// Synthetic passes of a step image: per pixel channel D = mean + noise of sd `sd`, its own product
// that of two independent quarters' (each the mean plus noise of sd 2 sd), D2 = rho D1's mean + noise.
struct SyntheticPasses {
  std::mt19937 rng{7};
  size_t n = 3 * 32 * 32;
  void add(PassKernelBias& pooled, double mean, double sd, double rho, double weight = 1.0) {
    std::normal_distribution<double> z;
    std::vector<float> d1(n), d2(n), q(n);
    for (size_t i = 0; i < n; ++i) {
      const double a = mean + 2 * sd * z(rng), b = mean + 2 * sd * z(rng);
      d1[i] = float(0.5 * (a + b));
      q[i] = float(a * b);
      d2[i] = float(rho * mean + sd * z(rng));
    }
    EXPECT_TRUE(pooled.add(weight, d1, d2, q));
  }
};

}  // namespace

TEST(PhotonMap, PoolsItsKernelBiasOverPasses) {
  const std::vector<float> black(3 * 32 * 32, 0.0f);  // b = 0: the weight 1 / 1e-2
  const double mean = 1e-3, sd = 4e-3;                 // the step's noise 4x its mean, as on cloud
  const double squared = mean * mean / 1e-2;           // E[D]^2 in relMSE units
  // One pass: the pass's own quarters' product, nothing else.
  {
    SyntheticPasses s;
    PassKernelBias pooled;
    s.add(pooled, mean, sd, 0.7);
    const PassKernelBias::Estimate e = pooled.estimate(black);
    EXPECT_EQ(e.rho, -1.0);  // no pairs of passes
    EXPECT_EQ(e.multiple, KernelBias::kStepToBias);
    EXPECT_NEAR(e.bias, KernelBias::kStepToBias * squared, 4 * e.stderr_ + 1e-12);
  }
  // Sixteen passes, weights 1 and 2: E[D]^2 within a few per cent (one pass's own product scatters
  // by 16 sd^2 / mean^2 / sqrt(3072) ~ 5x that), rho measured, the fringe's multiple kept at 0.7.
  {
    SyntheticPasses s;
    PassKernelBias pooled;
    for (int k = 0; k < 16; ++k) s.add(pooled, mean, sd, 0.7, 1 + k % 2);
    const PassKernelBias::Estimate e = pooled.estimate(black);
    EXPECT_EQ(pooled.passes(), 16);
    EXPECT_NEAR(e.multiple * squared / e.bias, 1.0, 0.1);
    EXPECT_NEAR(e.rho, 0.7, 0.1);
    EXPECT_EQ(e.multiple, KernelBias::kStepToBias);
  }
  // Smooth radiance (rho 0.5): the multiple falls toward a bias ~ r^2's.
  {
    SyntheticPasses s;
    PassKernelBias pooled;
    for (int k = 0; k < 16; ++k) s.add(pooled, mean, sd, 0.5);
    const PassKernelBias::Estimate e = pooled.estimate(black);
    EXPECT_NEAR(e.rho, 0.5, 0.1);
    EXPECT_LT(e.multiple, 0.5 * KernelBias::kStepToBias);
    EXPECT_GE(e.multiple, PassKernelBias::multiple_for(0.5));
  }
}

TEST(PhotonMap, KernelBiasMultipleAndBadPasses) {
  EXPECT_EQ(PassKernelBias::multiple_for(-1.0), KernelBias::kStepToBias);  // not measured
  EXPECT_EQ(PassKernelBias::multiple_for(0.75), KernelBias::kStepToBias);
  EXPECT_NEAR(PassKernelBias::multiple_for(0.5), KernelBias::kStepToBias / 5.828, 1e-3);  // (rho / (1 - rho))^2 scaled
  EXPECT_EQ(PassKernelBias::multiple_for(0.2), PassKernelBias::multiple_for(0.5));       // held at 0.5
  EXPECT_LT(PassKernelBias::multiple_for(0.6), PassKernelBias::multiple_for(0.65));

  PassKernelBias pooled;
  const std::vector<float> a(12, 1.0f), short_one(9, 1.0f), none;
  EXPECT_FALSE(pooled.add(1.0, none, none, none));
  EXPECT_FALSE(pooled.add(0.0, a, a, a));
  EXPECT_FALSE(pooled.add(1.0, a, short_one, a));
  EXPECT_FALSE(pooled.known());
  EXPECT_EQ(pooled.estimate(a).bias, -1.0);
  EXPECT_TRUE(pooled.add(1.0, a, a, a));
  EXPECT_FALSE(pooled.add(1.0, short_one, short_one, short_one));  // another image size
  EXPECT_EQ(pooled.passes(), 1);
  EXPECT_EQ(pooled.estimate(short_one).bias, -1.0);
  EXPECT_GE(pooled.estimate(a).bias, 0.0);
}

TEST(PhotonMap, SameSeedSameImageAndBlackWithoutLights) {
  auto scene = test_scene("spot_fog_floor");
  const std::vector<float> a = render_pm(scene, 1 << 14, 5), b = render_pm(scene, 1 << 14, 5);
  EXPECT_EQ(a, b);  // the maps are written at prefix-summed offsets: no dependence on scheduling
  EXPECT_NE(a, render_pm(scene, 1 << 14, 6));

  Scene s;
  s.camera.origin = vec3(0, 1, 4);
  s.camera.target = vec3(0);
  s.camera.width = s.camera.height = 16;
  test::add_medium(s, make_box(vec3(-1), vec3(1)), vec3(1.0f), vec3(0.9f), 0.0f);
  test::add_surface(s, make_rectangle(vec3(0, -1, 0), vec3(2, 0, 0), vec3(0, 0, -2)), vec3(0.5f), vec3(0));
  const std::vector<float> dark = render_pm(std::make_shared<DeviceScene>(test::shared_device(), s), 1 << 12);
  for (float x : dark) EXPECT_EQ(x, 0.0f);
}

TEST(PhotonMap, RefusesBadOptions) {
  Renderer r(test::shared_device(), "pm");
  EXPECT_THROW(r.set_int("photons", 0), std::exception);
  EXPECT_THROW(r.set_float("pm_k", 0.0f), std::exception);
  EXPECT_THROW(r.set_float("pm_radius", -1.0f), std::exception);
  EXPECT_THROW(r.set_int("tolerance", 1), std::exception);  // an rc option
}

// pm's noise from one pass's halves (render/pm_pass_noise.h), on synthetic quarters with known
// parts: X_ab = mu + r_a + p_b + i_ab per pixel channel, whose mean of four has variance
// var(r) / 2 + var(p) / 2 + var(i) / 4.
TEST(PhotonMap, PassNoiseFromItsHalvesIsUnbiased) {
  const size_t pixels = 20000;
  std::mt19937 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double sr = 0.3, sp = 0.5, si = 0.2;  // the parts' standard deviations
  // Two rays a pixel: the rays split; a quarter is 4 x its sums x w (w = 1 / 2 a ray).
  PmPassNoise split(pixels, 2);
  // Three rays a pixel: unequal ray halves, only the photon halves split (the rays' part is missed).
  PmPassNoise photons_only(pixels, 3);
  for (size_t p = 0; p < pixels; ++p) {
    for (int c = 0; c < 3; ++c) {
      const double r[2] = {sr * normal(rng), sr * normal(rng)}, q[2] = {sp * normal(rng), sp * normal(rng)};
      double x[2][2];
      for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b) x[a][b] = 1.0 + r[a] + q[b] + si * normal(rng);
      for (int a = 0; a < 2; ++a) {
        LadderSums s{};
        for (int b = 0; b < 2; ++b) s.sum[b][kOwnRung][c] = float(x[a][b] / 2.0);  // 4 x 0.5 x sum = x
        vec3 w(0.0f, 0.0f, 0.0f);
        w[c] = 0.5f;
        split.add(p, a, w, s, 1.0);
      }
      // One "ray" carrying the photon halves: X_b = 2 x w x sum with w = 1 (the rays' part shared).
      LadderSums t{};
      for (int b = 0; b < 2; ++b) t.sum[b][kOwnRung][c] = float(x[0][b] / 2.0);
      vec3 one(0.0f, 0.0f, 0.0f);
      one[c] = 1.0f;
      photons_only.add(p, 0, one, t, 1.0);
    }
  }
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return s / double(v.size());
  };
  const double whole = sr * sr / 2 + sp * sp / 2 + si * si / 4;
  EXPECT_NEAR(mean(split.photon_variance()) / whole, 1.0, 0.04);
  // The photon halves on shared rays: var(p) / 2 + var(i) / 2 (of X_0 and X_1 on ray half 0).
  EXPECT_NEAR(mean(photons_only.photon_variance()) / (sp * sp / 2 + si * si / 2), 1.0, 0.04);
  // The surface term's variance adds (S - S1)^2: a first half 0.1 off the whole.
  const std::vector<float> surface(3 * pixels, 1.0f), surface_half(3 * pixels, 0.9f);
  const std::vector<float> with = split.variance(surface, surface_half), without = split.variance(surface, {});
  EXPECT_NEAR(with[5] - without[5], 0.01, 1e-6);
  // In relMSE units against the image: b^2 from the image less the variance, as the spread's.
  EXPECT_NEAR(PmPassNoise::rel_mse(std::vector<float>(3, 1.0f), std::vector<double>(3, 0.01)), 0.01 / (1.0 - 0.01 + 1e-2),
              1e-12);
  EXPECT_EQ(PmPassNoise::rel_mse({}, {}), -1.0);
}

// On rendered passes: one pass's noise from its halves against the spread of eight seeds' passes
// (measured at 32 px: within 5 % on fog_point, spot_sphere, cornell_aniso, cloud, camera_in_fog and
// dense_block_floor over 8-10 seeds).
TEST(PhotonMap, PassNoiseMatchesTheSpreadOverSeeds) {
  auto scene = test::test_scene("spot_sphere", 16);
  const int seeds = 8;
  std::vector<std::vector<float>> images;
  double estimated = 0, eighth = 0;
  for (int s = 0; s < seeds; ++s) {
    const test::Image im = test::render(scene, "pm", {{"seed", 40 + s}, {"photons", 1 << 16}});
    images.push_back(im.rgb);
    estimated += im.stats["pm"]["noise_estimate"].get<double>() / seeds;
    // The same from the eighth of the pixels gathered first (auto's early reading).
    eighth += im.stats["pm"]["noise_estimate_eighth"].get<double>() / seeds;
  }
  const size_t n = images[0].size();
  double measured = 0;
  for (size_t i = 0; i < n; ++i) {
    double m = 0, v = 0;
    for (const auto& im : images) m += im[i] / double(seeds);
    for (const auto& im : images) v += (im[i] - m) * (im[i] - m) / double(seeds - 1);
    measured += v / (std::max(m * m - v / seeds, 0.0) + 1e-2) / double(n);
  }
  std::cout << "[ pm noise ] one pass's halves " << estimated << " (its first eighth of the pixels " << eighth
            << "), seeds' spread " << measured << "\n";
  // The spread of 8 seeds has 7 degrees of freedom a pixel channel: over 768 it is within ~10 %.
  EXPECT_NEAR(estimated / measured, 1.0, 0.25);
  EXPECT_NEAR(eighth / measured, 1.0, 0.5);  // 32 random pixels of 256
}
