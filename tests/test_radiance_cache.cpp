// The radiance cache: record extrapolation and blending, the octree, the radius limits, the wave
// scheduler (coverage, determinism), and the rc integrator against the path tracer restricted to
// the same light paths.
#include <gtest/gtest.h>

#include <tbb/global_control.h>
#include <chrono>
#include <cmath>
#include <random>
#include "core/error.h"
#include "cache/record_cache.h"
#include "cache/radius.h"
#include "device/device.h"
#include "io/image_io.h"
#include "reference/image_metrics.h"
#include "render/renderer.h"
#include "render/single_scatter.h"
#include "render/wave_scheduler.h"
#include "scene/device_scene.h"
#include "scene/scene.h"

using namespace vrc;

namespace {

std::shared_ptr<Device> rc_device() {
  static std::shared_ptr<Device> d = Device::create("");
  return d;
}

std::shared_ptr<DeviceScene> load(const std::string& name) {
  Scene s;
  load_scene_file(s, std::string(VRC_SOURCE_DIR) + "/tests/scenes/" + name);
  return std::make_shared<DeviceScene>(rc_device(), s);
}

std::vector<float> render(std::shared_ptr<DeviceScene> scene, const std::string& integrator,
                          const std::map<std::string, double>& options, std::string* stats = nullptr) {
  Renderer r(rc_device(), integrator);
  for (const auto& [k, v] : options) {
    if (k == "tolerance" || k == "max_radius_px" || k == "min_radius_px")
      r.set_float(k, float(v));
    else
      r.set_int(k, int(v));
  }
  r.set_scene(scene);
  r.render();
  if (stats) *stats = r.stats_json();
  return r.framebuffer();
}


}  // namespace

TEST(CacheRecord, ExponentialExtrapolationIsExactForFallingExponentials) {
  // L(x) = 2 exp(-0.7 x): value and gradient at 0 reproduce it wherever it falls (x > 0); where it
  // rises the extrapolation is exp's second-order Taylor polynomial (bounded growth).
  CacheRecord r;
  r.position = vec3(0);
  r.value = vec3(2.0f, 1.0f, 0.0f);
  r.gradient = {vec3(-1.4f, 0, 0), vec3(0.3f, 0, 0), vec3(0.0f)};
  r.radius = 1;
  for (float x : {-0.9f, -0.3f, 0.2f, 0.8f}) {
    vec3 L = extrapolate(r, vec3(x, 0, 0));
    float t0 = -0.7f * x, t1 = 0.3f * x;
    EXPECT_NEAR(L.x, x > 0 ? 2.0f * std::exp(t0) : 2.0f * (1 + t0 + 0.5f * t0 * t0), 1e-5f);
    EXPECT_NEAR(L.y, x < 0 ? std::exp(t1) : 1 + t1 + 0.5f * t1 * t1, 1e-5f);
    EXPECT_EQ(L.z, 0.0f);  // a zero channel stays zero, no 0/0
  }
  // A zero channel with a gradient extrapolates linearly, never below 0.
  r.value = vec3(0.0f);
  r.gradient = {vec3(1, 0, 0), vec3(0), vec3(0)};
  EXPECT_NEAR(extrapolate(r, vec3(0.5f, 0, 0)).x, 0.5f, 1e-6f);
  EXPECT_EQ(extrapolate(r, vec3(-0.5f, 0, 0)).x, 0.0f);
  // A huge rise stays bounded: at most 13x the value (t capped at 4), no exponential blow-up.
  r.value = vec3(1e-6f);
  r.gradient = {vec3(1e3f, 0, 0), vec3(0), vec3(0)};
  float big = extrapolate(r, vec3(1, 0, 0)).x;
  EXPECT_TRUE(std::isfinite(big));
  EXPECT_NEAR(big, 13e-6f, 1e-9f);
}

TEST(RecordCache, LookupBlendsCoveringRecordsOnlyOfTheSameMedium) {
  RecordCache tree(vec3(-10), vec3(10));
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-9, 9), rad(0.05f, 3.0f);
  std::vector<CacheRecord> all;
  for (int i = 0; i < 2000; ++i) {
    CacheRecord r;
    r.position = vec3(u(rng), u(rng), u(rng));
    r.value = vec3(1.0f + i % 7);
    r.gradient = {vec3(0), vec3(0), vec3(0)};
    r.radius = rad(rng);
    r.medium = i % 2;
    tree.insert(r);
    all.push_back(r);
  }
  for (int q = 0; q < 500; ++q) {
    vec3 x(u(rng), u(rng), u(rng));
    // Brute-force blend.
    double sum = 0, w = 0;
    int covering = 0;
    for (const CacheRecord& r : all) {
      if (r.medium != 1) continue;
      float wi = blend_weight(length(x - r.position), r.radius);
      if (wi <= 0) continue;
      sum += wi * r.value.x;
      w += wi;
      ++covering;
    }
    vec3 v;
    int blended = tree.lookup(x, 1, v);
    bool hit = blended > 0;
    ASSERT_EQ(blended, covering);  // the count the heat map sums
    if (hit) {
      EXPECT_NEAR(v.x, sum / w, 1e-4 * (sum / w));
    }
  }
}

TEST(RadiusMetric, LimitsAndDegenerateInputs) {
  RadiusLimits lim;
  lim.min_world = 0.01f;
  lim.max_world = 2.0f;
  lim.min_px = 1.0f;
  lim.max_px = 10.0f;
  lim.pixel_angle = 0.01f;  // one pixel spans 0.01 m at 1 m
  EXPECT_FLOAT_EQ(clamp_radius(1e9f, lim, 1.0f), 0.1f);         // 10 px at 1 m
  EXPECT_FLOAT_EQ(clamp_radius(1e-9f, lim, 1.0f), 0.01f);       // 1 px at 1 m = 0.01 m
  EXPECT_FLOAT_EQ(clamp_radius(1e9f, lim, 100.0f), 2.0f);       // the world limit wins far away
  EXPECT_FLOAT_EQ(clamp_radius(INFINITY, lim, 1.0f), 0.1f);
  RadiusInput zero;
  for (RadiusMetric m : {RadiusMetric::First, RadiusMetric::Second}) {
    float r = metric_radius(m, zero, 0.05f);
    EXPECT_TRUE(std::isinf(r));  // nothing to extrapolate: only the limits bound it
    EXPECT_TRUE(std::isfinite(clamp_radius(r, lim, 3.0f)));
  }
  EXPECT_THROW(parse_radius_metric("third"), Error);
  double diag[6] = {3, -5, 1, 0, 0, 0};
  EXPECT_NEAR(spectral_norm_sym3(diag), 5.0, 1e-9);
  double m[6] = {2, 2, 2, 1, 1, 1};  // eigenvalues 4, 1, 1
  EXPECT_NEAR(spectral_norm_sym3(m), 4.0, 1e-9);
}

TEST(WaveScheduler, CacheIsContinuousAlongALine) {
  // Fill the cache from dense queries on a line through the fog, then walk the line in steps of
  // 1e-4 m: the blend is continuous, so consecutive values may differ only by ~|grad L| step / L,
  // far below the tolerance; a jump (a record appearing or disappearing with a non-zero weight)
  // would be of the order of the tolerance itself.
  auto scene = load("fog_point.json");
  std::vector<CacheQuery> queries;
  const vec3 a(-1.9f, 0.3f, -1.5f), b(1.8f, 1.4f, 1.7f);
  for (int i = 0; i <= 4000; ++i) {
    vec3 x = a + (b - a) * (float(i) / 4000);
    queries.push_back({x, normalize(b - a), 5.0f, 0});
  }
  WaveOptions wo;
  wo.tolerance = 0.05f;
  wo.limits.max_world = 0.5f;
  RecordEvaluator eval = [&](const std::vector<CacheQuery>& at, std::vector<float>& v, std::vector<float>& g,
                             std::vector<float>& m) {
    std::vector<float> p;
    for (const CacheQuery& q : at) p.insert(p.end(), {q.position.x, q.position.y, q.position.z});
    v.resize(3 * at.size());
    g.resize(9 * at.size());
    m.resize(kMetricFloats * at.size());
    InScatterBatch batch;
    batch.points = p.data();
    batch.count = at.size();
    batch.samples = 16;
    single_scatter_device(*scene, batch, v.data(), g.data(), m.data());
  };
  RecordCache cache(vec3(-3), vec3(3));
  WaveStats ws;
  fill_and_lookup(cache, queries, wo, eval, nullptr, nullptr, ws);
  ASSERT_GT(cache.size(), 2u);
  vec3 prev;
  ASSERT_TRUE(cache.lookup(a, 0, prev));
  float max_rel_jump = 0;
  const int steps = int(length(b - a) / 1e-4f);
  for (int i = 1; i <= steps; ++i) {
    vec3 x = a + (b - a) * (float(i) / steps), v;
    ASSERT_TRUE(cache.lookup(x, 0, v)) << "uncovered at step " << i;
    max_rel_jump = std::max(max_rel_jump, std::fabs(v.y - prev.y) / std::max(prev.y, 1e-6f));
    prev = v;
  }
  EXPECT_LT(max_rel_jump, 0.1f * wo.tolerance) << cache.size() << " records";
}

class RadianceCacheAgreement : public ::testing::TestWithParam<const char*> {};

TEST_P(RadianceCacheAgreement, MatchesTheRestrictedPathTracer) {
  // rc caches single scattering from lights and adds the surface term; its path space is pt with
  // max_depth = 1. Reference: pt at 1024 spp (its own relMSE against the truth is <= 3e-4 on these
  // scenes, ~0.005 on the Cornell box whose area light is the noisiest). The scenes cover a point
  // light (fog_point), a spot cone with a shadowing sphere (spot_sphere), an area light with g = 0.7
  // (cornell_aniso), and a camera inside fog under a directional light with shadows (camera_in_fog).
  // Bound: relMSE <= 0.01, the bound, and means within 2 %.
  auto scene = load(std::string(GetParam()) + ".json");
  std::vector<float> ref = render(scene, "pt", {{"spp", 1024}, {"max_depth", 1}});
  std::string stats;
  // Only the single-scattering-from-lights cache (direct_lights = 0: cached, not evaluated in the
  // surface term's paths), and the surface term cut to one interaction.
  std::vector<float> rc = render(
      scene, "rc", {{"spp", 4}, {"ss_surfaces", 0}, {"ms", 0}, {"surface_depth", 1}, {"direct_lights", 0}}, &stats);
  double e = rel_mse(rc, ref);
  RecordProperty("relMSE", std::to_string(e));
  double mean_rc = 0, mean_ref = 0;
  for (size_t i = 0; i < rc.size(); ++i) {
    ASSERT_TRUE(std::isfinite(rc[i]));
    mean_rc += rc[i];
    mean_ref += ref[i];
  }
  std::cout << "[ rc vs pt] " << GetParam() << ": relMSE " << e << ", mean ratio " << mean_rc / mean_ref
            << "; stats " << stats << "\n";
  EXPECT_LT(e, 0.01);
  EXPECT_NEAR(mean_rc / mean_ref, 1.0, 0.02);
  EXPECT_NE(stats.find("\"ss_lights\""), std::string::npos);
  EXPECT_NE(stats.find("\"waves\""), std::string::npos);
  EXPECT_NE(stats.find("\"camera_pass\""), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(Scenes, RadianceCacheAgreement,
                         ::testing::Values("fog_point", "spot_sphere", "cornell_aniso", "camera_in_fog"),
                         [](const ::testing::TestParamInfo<const char*>& info) { return std::string(info.param); });

TEST(RadianceCacheIntegrator, SurfaceGatherEstimatesTheLightTheMediaScatterOntoSurfaces) {
  // In the isotropic fog, the light the medium scatters onto the floor is either path traced
  // (gather_rays = 0, surface term at 256 spp) or read from the caches along gather rays (the
  // surface term then leaves those segments out: kernels/pt.cl, surface_first = 2). The two split the
  // same paths differently, so the images agree: means within 1 % per channel (the floor's share of
  // the image is ~13 %, the gathered light a part of it), relMSE between them under 0.003.
  auto scene = load("fog_point.json");
  std::string stats_off, stats_on;
  // (surface_cache = 0: with the surface cache the surface term has no gather at all.)
  std::vector<float> off =
      render(scene, "rc", {{"spp", 4}, {"gather_rays", 0}, {"surface_spp", 256}, {"surface_cache", 0}}, &stats_off);
  std::vector<float> on = render(scene, "rc", {{"spp", 4}, {"gather_rays", 8}, {"surface_cache", 0}}, &stats_on);
  double m_off[3] = {0, 0, 0}, m_on[3] = {0, 0, 0};
  for (size_t i = 0; i < on.size(); ++i) {
    ASSERT_TRUE(std::isfinite(on[i]));
    m_off[i % 3] += off[i];
    m_on[i % 3] += on[i];
  }
  const double e = rel_mse(on, off);
  std::cout << "[ gather ] relMSE " << e << ", mean ratio " << m_on[0] / m_off[0] << " " << m_on[1] / m_off[1] << " "
            << m_on[2] / m_off[2] << "\n";
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(m_on[c] / m_off[c], 1.0, 0.01) << "channel " << c;
  EXPECT_LT(e, 0.003);
  // The gather adds queries (its points), so the two runs' query counts differ.
  auto queries = [](const std::string& s) { return std::stod(s.substr(s.find("\"queries\":") + 10)); };
  EXPECT_GT(queries(stats_on), 1.5 * queries(stats_off));
}

TEST(RadianceCacheIntegrator, SameSeedSameBitsWhateverTheThreadCount) {
  auto scene = load("spot_sphere.json");
  std::vector<float> one, two;
  std::string s1, s2;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = render(scene, "rc", {{"spp", 2}, {"seed", 5}}, &s1);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = render(scene, "rc", {{"spp", 2}, {"seed", 5}}, &s2);
  }
  EXPECT_EQ(one, two);
  auto records = [](const std::string& s) { return s.substr(s.find("\"records\""), 48); };
  EXPECT_EQ(records(s1), records(s2));
  for (float v : one) ASSERT_TRUE(std::isfinite(v));
}

TEST(RadianceCacheIntegrator, ProgressMovesWithTheWork) {
  // Issue 27: rc reported nothing during its surface term (a 21 s render drew its first bar, 10 %,
  // after 14 s) and 0.9 through its surface cache's waves. Now it counts paths: the reports rise
  // through the surface term and the waves, near the share of the render's time gone by. On
  // examples/scenes/fog.json (one run each on the shared 2-core CPU) the largest difference was 0.67
  // before (0.9 from 25 % of the time on), 0.33 after (0.5 from 17 % to 49 % of the time: the
  // surface cache made 3,134 records where 1,024 were guessed).
  Scene s;
  load_scene_file(s, std::string(VRC_SOURCE_DIR) + "/examples/scenes/fog.json");
  auto scene = std::make_shared<DeviceScene>(rc_device(), s);
  Renderer r(rc_device(), "rc");
  r.set_scene(scene);
  r.plan();  // planned before the clock starts: the integrator's progress is what is measured
  using Clock = std::chrono::steady_clock;
  std::vector<std::pair<double, double>> reports;  // seconds since the start, progress
  const Clock::time_point start = Clock::now();
  r.set_progress([&](double p) {
    reports.emplace_back(std::chrono::duration<double>(Clock::now() - start).count(), p);
    return true;
  });
  r.render();
  const double total = std::chrono::duration<double>(Clock::now() - start).count();
  ASSERT_GE(reports.size(), 8u);
  EXPECT_EQ(reports.back().second, 1.0);
  int below_half = 0;
  double worst = 0.0;
  for (size_t i = 0; i < reports.size(); ++i) {
    worst = std::max(worst, std::fabs(reports[i].second - reports[i].first / total));
    if (i > 0) {
      EXPECT_GE(reports[i].second, reports[i - 1].second) << "report " << i;
    }
    below_half += reports[i].second < 0.5 ? 1 : 0;
    // Time on a shared machine is noisy: a generous bound.
    EXPECT_LT(std::fabs(reports[i].second - reports[i].first / total), 0.45)
        << "report " << i << ": " << reports[i].second << " at " << reports[i].first << " s of " << total << " s";
  }
  EXPECT_GE(below_half, 4);  // the surface term reports as it goes
  std::printf("%zu reports, largest |progress - time share| %.3f\n", reports.size(), worst);
}
