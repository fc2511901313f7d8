// rc's cache-error estimate (render/cache_error.h): the estimator on synthetic points whose truth is
// known, and on renders whose cache is poor or good against rc with a record at every point.
#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>
#include <random>
#include "reference/image_metrics.h"
#include "render/cache_error.h"
#include "render_image.h"

namespace vrc {
namespace {

// Pixels with 1-5 points each; truth T, cache C = T + bias, fresh F = T + noise of sd `noise`.
struct Synthetic {
  CheckedPoints points;
  std::vector<vec3> truth, cached;
  std::vector<float> image;
  double true_error = 0.0;  // mean over pixels and channels of e^2 / (b^2 + 0.01)
  double noise;

  Synthetic(size_t pixels, double bias, double noise_sd, int spp) : noise(noise_sd) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0.2f, 1.0f);
    std::vector<vec3> e(pixels, vec3(0.0f));
    image.resize(3 * pixels);
    for (size_t p = 0; p < pixels; ++p) {
      const int n = 1 + int(rng() % 5);
      for (int k = 0; k < n; ++k) {
        points.pixel.push_back(uint32_t(p));
        points.weight.push_back(vec3(u(rng), u(rng), u(rng)) * 0.3f);
        truth.push_back(vec3(u(rng), u(rng), u(rng)) * 2.0f);
        // A bias that changes sign between points: the pixel's error is not simply the sum of sizes.
        cached.push_back(truth.back() * float(1.0 + bias * (u(rng) - 0.4f)));
        e[p] += points.weight.back() * (cached.back() - truth.back()) * (1.0f / float(spp));
      }
      for (int c = 0; c < 3; ++c) image[3 * p + c] = 0.5f + 0.5f * u(rng);
    }
    for (size_t p = 0; p < pixels; ++p)
      for (int c = 0; c < 3; ++c)
        true_error += double(e[p][c]) * e[p][c] / (double(image[3 * p + c]) * image[3 * p + c] + 1e-2);
    true_error /= 3.0 * double(pixels);
    points.caches.push_back({"c", &cached, [this](const std::vector<size_t>& at, uint32_t seed) {
      std::mt19937 r(seed);
      std::normal_distribution<float> n(0.0f, float(noise));
      std::vector<vec3> out;
      for (size_t i : at) out.push_back(truth[i] + vec3(n(r), n(r), n(r)));
      return out;
    }});
  }
};

TEST(CacheError, TheTwoSidesProductIsTheSquaredErrorWithoutTheFreshNoise) {
  // Fresh noise (sd 0.1 per point) well above the cache's error (~5 % of ~1): one side's squared
  // difference would read mostly noise; the product of two independent sides does not.
  const int spp = 2;
  Synthetic s(1000, 0.2, 0.1, spp);
  CacheErrorOptions o;
  o.pixels = 1000;
  o.spp = spp;
  const CacheError e = estimate_cache_error({s.points}, s.image, o);
  std::cout << "[ cache error ] true " << s.true_error << ", estimate " << e.estimate << " +- " << e.stderr_ << "\n";
  EXPECT_EQ(e.pixels_checked, 1000u);
  EXPECT_EQ(e.evaluations, 2000u);
  EXPECT_NEAR(e.estimate, s.true_error, 3.5 * e.stderr_);
  EXPECT_LT(e.stderr_, 0.3 * s.true_error);
  ASSERT_EQ(e.per_cache.size(), 1u);
  EXPECT_DOUBLE_EQ(e.per_cache[0].estimate, e.estimate);
}

TEST(CacheError, AnExactCacheReadsZeroWithinItsError) {
  Synthetic s(500, 0.0, 0.1, 1);
  CacheErrorOptions o;
  o.pixels = 200;  // a subset: the share of cached pixels scales it (all 500 read the cache here)
  const CacheError e = estimate_cache_error({s.points}, s.image, o);
  EXPECT_EQ(s.true_error, 0.0);
  EXPECT_EQ(e.pixels_checked, 200u);
  EXPECT_LT(std::abs(e.raw), 3.5 * e.stderr_);
}

TEST(CacheError, PixelsThatReadNoCacheCountAsExact) {
  // The same points in an image four times larger: three quarters of its pixels read no cache, so
  // the image's error is a quarter of the cached pixels'.
  Synthetic s(400, 0.2, 0.0, 1);
  std::vector<float> wide = s.image;
  wide.resize(4 * s.image.size(), 1.0f);
  CacheErrorOptions o;
  o.pixels = 400;
  const CacheError small = estimate_cache_error({s.points}, s.image, o);
  const CacheError large = estimate_cache_error({s.points}, wide, o);
  EXPECT_EQ(large.pixels_cached, 400u);
  EXPECT_NEAR(large.estimate, 0.25 * small.estimate, 1e-9 + 1e-6 * small.estimate);
}

TEST(CacheError, PassesThatCheckedTheSamePixelsShareOnlyTheirRecordsBias) {
  // Four passes whose caches share a bias (5 % of T, sign changing between points) and add noise of
  // their own (sd 0.1 per point, as a pass's camera points move its pixels' error): each pass's
  // products read bias^2 + noise^2, the pairs of passes (PooledCacheCheck) the bias^2 alone.
  const int renders = 4;
  Synthetic s(1500, 0.2, 0.05, 1);
  std::vector<std::vector<vec3>> cached(renders, s.cached);
  std::mt19937 rng(11);
  std::normal_distribution<float> n(0.0f, 0.1f);
  PooledCacheCheck pooled, first;
  CacheErrorOptions o;
  o.pixels = 1000;
  double own = 0.0;
  for (int r = 0; r < renders; ++r) {
    for (vec3& c : cached[r]) c += vec3(n(rng), n(rng), n(rng));
    CheckedPoints points = s.points;
    points.caches[0].cached = &cached[r];
    o.seed = uint32_t(r + 1);  // other points and fresh samples; the same pixels (pixel_seed)
    const CacheError check = estimate_cache_error({points}, s.image, o);
    own += check.estimate / renders;
    pooled.add(check, s.image.size() / 3);
    if (r == 0) first.add(check, s.image.size() / 3);
  }
  const PooledCacheCheck::Estimate shared = pooled.estimate(s.image);
  std::cout << "[ cache error ] shared bias^2 " << s.true_error << ": pairs " << shared.estimate << " +- "
            << shared.stderr_ << ", each pass " << own << "\n";
  EXPECT_EQ(pooled.pixels_paired(), 1000u);
  EXPECT_NEAR(shared.estimate, s.true_error, 3.5 * shared.stderr_);
  EXPECT_LT(shared.stderr_, 0.35 * s.true_error);
  EXPECT_GT(own, 1.5 * s.true_error);  // what the pass's own noise adds to its products (here 1.8x)
  // One pass alone: no pairs, its products stand in (and read high by that noise).
  EXPECT_EQ(first.pixels_paired(), 0u);
  EXPECT_NEAR(first.estimate(s.image).estimate, own, 0.5 * own);
  EXPECT_EQ(PooledCacheCheck().estimate(s.image).estimate, -1.0);
}

TEST(CacheError, SkipTakesTheNextPixelsOfTheSameOrderAndWraps) {
  Synthetic s(200, 0.2, 0.05, 1);
  CacheErrorOptions o;
  o.pixels = 60;
  const CacheError a = estimate_cache_error({s.points}, s.image, o);
  o.skip = 60;
  const CacheError b = estimate_cache_error({s.points}, s.image, o);
  o.skip = 0;
  o.pixels = 120;
  const CacheError both = estimate_cache_error({s.points}, s.image, o);
  std::vector<uint32_t> joined = a.pixels;
  joined.insert(joined.end(), b.pixels.begin(), b.pixels.end());
  std::sort(joined.begin(), joined.end());
  EXPECT_EQ(joined, both.pixels);  // a run of 120 is the two runs of 60, disjoint
  EXPECT_EQ(std::adjacent_find(joined.begin(), joined.end()), joined.end());
  // Past the end of the cached pixels the order wraps: rank 180 + 60 reads ranks 180-199 and 0-39.
  o.pixels = 60;
  o.skip = 180;
  const CacheError wrapped = estimate_cache_error({s.points}, s.image, o);
  EXPECT_EQ(wrapped.pixels_checked, 60u);
  size_t from_a = 0;
  for (uint32_t p : wrapped.pixels) from_a += std::count(a.pixels.begin(), a.pixels.end(), p);
  EXPECT_EQ(from_a, 40u);
}

TEST(CacheError, CheckSizingAsksForWhatThePrecisionNeedsWithinTheTimeShare) {
  // 100 pixels paired with a standard error of twice the precision wanted (0.2 x the estimate):
  // the error falls as 1 / sqrt(pixels), so 400 are needed, 300 more (less the 50 pending).
  Synthetic s(1000, 0.2, 0.05, 1);
  CacheErrorOptions o;
  o.pixels = 100;
  PooledCacheCheck pooled;
  for (uint32_t seed = 1; seed <= 2; ++seed) {
    o.seed = seed;
    pooled.add(estimate_cache_error({s.points}, s.image, o), s.image.size() / 3);
  }
  ASSERT_EQ(pooled.pixels_paired(), 100u);
  const CheckSizing sizing;
  const PooledCacheCheck::Estimate e{1e-3, 4e-4};
  EXPECT_EQ(sizing.new_pixels(pooled, e, 1e-3, 50, 0, 0.0, 0.0, 10.0, 1.0, 5000), 250);
  // Precise enough: none, unless a first batch is asked for.
  EXPECT_EQ(sizing.new_pixels(pooled, {1e-3, 1e-4}, 1e-3, 0, 0, 0.0, 0.0, 10.0, 1.0, 5000), 0);
  EXPECT_EQ(sizing.new_pixels(pooled, {1e-3, 1e-4}, 1e-3, 0, 64, 0.0, 0.0, 10.0, 1.0, 5000), 64);
  // 10 ms a pixel, 1 s of checks so far in a 10 s render with a 1 s pass to come: 0.3 x 11 s - 1 s
  // leaves 2.3 s, 230 pixel checks, 180 after the 50 pending, 90 new pixels checked twice each.
  EXPECT_NEAR(sizing.new_pixels(pooled, e, 1e-3, 50, 0, 0.01, 1.0, 10.0, 1.0, 5000), 90, 1);
  // No more than read a cache, and nothing below the least batch.
  EXPECT_EQ(sizing.new_pixels(pooled, e, 1e-3, 50, 0, 0.0, 0.0, 10.0, 1.0, 120), 120);
  EXPECT_EQ(sizing.new_pixels(pooled, e, 1e-3, 50, 0, 0.01, 3.0, 10.0, 1.0, 5000), 0);
}

std::shared_ptr<DeviceScene> scene_at(const std::string& name, int size) {
  Scene s;
  load_scene_file(s, std::string(VRC_SOURCE_DIR) + "/tests/scenes/" + name);
  s.camera.width = s.camera.height = size;
  return std::make_shared<DeviceScene>(test::shared_device(), s);
}

double stat(const nlohmann::json& j, const char* key) { return j.contains(key) ? j[key].get<double>() : -1.0; }

TEST(RcCacheError, ReadsTheErrorAgainstEveryPointEvaluatedFresh) {
  // The truth of a cache's error at the same march points: rc with a record at every query
  // (max_radius 1e-4 world units, no pixel floor) and 4x the records' samples is rc with the cache
  // off; the same seed gives the same camera pass and surface term, so the two images differ by the
  // cache's error alone (plus the fresh records' own noise, which makes the measure a little high).
  // fog_point at 16 px, the medium cache alone (no surface cache, no gather). A poor cache
  // (radius_scale 2: records 8x wider, up to a tenth of the scene; fit_reach 0: constant records)
  // and the default one, 256 pixels checked, 4 points per side each. Seed 3: poor measured 6.0e-4,
  // estimated 5.6e-4 +- 1.3e-4; default measured 1.3e-4, estimated 1.2e-4 +- 2.3e-5 (with 1 point
  // per side: 4.8e-4 +- 1.9e-4 and 7.3e-5 +- 5.5e-5).
  auto scene = scene_at("fog_point.json", 16);
  const std::map<std::string, double> base = {{"surface_cache", 0}, {"gather_rays", 0}, {"seed", 3}};
  auto with = [&](std::map<std::string, double> o) {
    o.insert(base.begin(), base.end());
    return test::render(scene, "rc", o);
  };
  const test::Image exact = with({{"max_radius", 1e-4}, {"min_radius_px", 0}, {"record_samples_ms", 1024},
                                  {"record_samples_surfaces", 512}});
  const test::Image poor =
      with({{"radius_scale", 2.0}, {"fit_reach", 0.0}, {"cache_check_pixels", 4096}});
  const test::Image good = with({{"cache_check_pixels", 4096}});
  const double e_poor = rel_mse(poor.rgb, exact.rgb), e_good = rel_mse(good.rgb, exact.rgb);
  const double est_poor = stat(poor.stats, "bias_estimate"), est_good = stat(good.stats, "bias_estimate");
  std::cout << "[ rc cache error ] poor: measured " << e_poor << ", estimate " << est_poor << " +- "
            << stat(poor.stats, "bias_estimate_stderr") << "; good: measured " << e_good << ", estimate " << est_good
            << " +- " << stat(good.stats, "bias_estimate_stderr") << "\n";
  ASSERT_GT(e_poor, 2.0 * e_good);  // the poor cache is poor
  EXPECT_GT(est_poor, 2.0 * est_good);
  EXPECT_GT(est_poor, e_poor / 1.5);
  EXPECT_LT(est_poor, e_poor * 1.5);
  EXPECT_GT(est_good, e_good / 2.0);
  EXPECT_LT(est_good, e_good * 2.0);
  // Per cache: the one medium cache carries it all.
  EXPECT_DOUBLE_EQ(poor.stats["cache"]["error_estimate"]["indirect"].get<double>(), est_poor);
}

TEST(RcCacheError, OffMeansNoKeyAndTheSameImage) {
  auto scene = scene_at("fog_point.json", 12);
  const test::Image on = test::render(scene, "rc", {{"cache_check_pixels", 64}});
  const test::Image off = test::render(scene, "rc", {{"cache_check_pixels", 0}});
  EXPECT_EQ(on.rgb, off.rgb);  // the check reads the records, it changes no pixel
  EXPECT_GE(stat(on.stats, "bias_estimate"), 0.0);
  EXPECT_GT(on.stats["cache"]["check"]["pixels"].get<double>(), 0.0);
  EXPECT_FALSE(off.stats.contains("bias_estimate"));
}

TEST(RcCacheError, PassesCheckTheNextPixelsAndTheirPairsReadTheSharedError) {
  // Two renders at seeds 1 and 2 (as two refining passes, render_passes): the first checks ranks
  // 0-31, the second 0-63 (the first's batch again and its own); their checks read back from the
  // stats' images, and the pairs' estimate of the error they share exists and is finite.
  auto scene = scene_at("fog_point.json", 12);
  std::vector<CacheError> checks;
  std::vector<float> mean;
  PooledCacheCheck pooled;
  for (int seed = 1; seed <= 2; ++seed) {
    Renderer r(test::shared_device(), "rc");
    r.set_int("seed", seed);
    r.set_int("cache_check_pixels", 32 * seed);
    r.set_scene(scene);
    r.render();
    std::map<std::string, std::vector<float>> images;
    for (const char* name : {"cache_check.side1", "cache_check.side2", "cache_check.pixels"}) {
      ASSERT_NE(r.image(name), nullptr) << name;
      images[name] = *r.image(name);
    }
    const nlohmann::json j = nlohmann::json::parse(r.stats_json());
    const std::map<std::string, double> extra = {
        {"cache.check.pixels_cached", j["cache"]["check"]["pixels_cached"].get<double>()}};
    CacheError c;
    ASSERT_TRUE(read_cache_check(images, extra, c));
    EXPECT_EQ(c.pixels_checked, 32u * seed);
    checks.push_back(c);
    pooled.add(c, r.framebuffer().size() / 3);
    mean.resize(r.framebuffer().size(), 0.0f);
    for (size_t i = 0; i < mean.size(); ++i) mean[i] += 0.5f * r.framebuffer()[i];
  }
  // Nearly the first's pixels again: the order is the seed's alone, the pixels that read a cache
  // nearly so.
  size_t same = 0;
  for (uint32_t p : checks[0].pixels)
    same += std::count(checks[1].pixels.begin(), checks[1].pixels.end(), p);
  EXPECT_GE(same, 28u);
  EXPECT_EQ(pooled.pixels_paired(), same);
  const PooledCacheCheck::Estimate shared = pooled.estimate(mean);
  std::cout << "[ rc cache error ] two passes share " << shared.estimate << " +- " << shared.stderr_ << "\n";
  EXPECT_GE(shared.estimate, 0.0);
  EXPECT_TRUE(std::isfinite(shared.stderr_));
}

}  // namespace
}  // namespace vrc
