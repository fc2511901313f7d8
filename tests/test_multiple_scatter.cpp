// Multiple scattering at batches of points (kernels/ms.cl): the furnace (single scattering from
// lights + multiple scattering = 1 exactly), agreement with the path-traced in-scattering reference
// (vrc_pt_inscatter) in a scene with surfaces and every light kind, a dense high-albedo medium
// (finite, converging at 1/sqrt(n)), the translation gradient against finite differences with
// common random numbers, and the output layout.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <vector>
#include "device/device.h"
#include "render/multiple_scatter.h"
#include "render/path_tracer.h"
#include "render/single_scatter.h"
#include "scene/device_scene.h"
#include "scene/scene.h"
#include "scene_builders.h"
#include "seed_stats.h"

using namespace vrc;
using namespace vrc::test;

TEST(MultipleScatter, FurnaceCompletesSingleScatteringFromLights) {
  // Inside a closed box of black inward emitters of radiance 1 filled with a non-absorbing medium,
  // the radiance is 1 everywhere in every direction, so Li(x, omega) = 1 for any phase function.
  // The walls reflect nothing (single scattering from surfaces is 0), so Lm = 1 - Ls_lights
  // exactly. Chromatic extinction exercises the channel-averaged free-flight pdf.
  for (int dirs_on = 0; dirs_on < 2; ++dirs_on) {
    Scene s;
    add_furnace_walls(s);
    add_medium(s, make_box(vec3(-0.95f), vec3(0.95f)), vec3(1.0f, 1.3f, 1.6f), vec3(1.0f), dirs_on ? 0.6f : 0.0f);
    auto scene = std::make_shared<DeviceScene>(shared_device(), s);
    std::vector<float> pts = {0, 0, 0, 0.4f, -0.3f, 0.2f, -0.5f, 0.5f, -0.1f};
    std::vector<float> dirs = {0, 0, 1, 0.3f, 0.9f, -0.1f, -1, 0.2f, 0.2f};
    const std::vector<float>* d = dirs_on ? &dirs : nullptr;
    const int seeds = 16;
    SeedStats ss = over_seeds(seeds, 9, [&](uint32_t seed, float* out) {
      single_scatter_device(*scene, make_batch(pts, d, 1 << 15, seed), out, nullptr);
    });
    SeedStats ms = over_seeds(seeds, 9, [&](uint32_t seed, float* out) {
      multiple_scatter_device(*scene, make_batch(pts, d, 4096, seed), out, nullptr);
    });
    for (int i = 0; i < 9; ++i) {
      double sum = ss.mean[i] + ms.mean[i], se = std::hypot(ss.se[i], ms.se[i]);
      std::printf("furnace %s point %d ch %d: Ls %.4f (se %.4f) + Lm %.4f (se %.4f) = %.4f (%+.1f se)\n",
                  dirs_on ? "g=0.6" : "iso  ", i / 3, i % 3, ss.mean[i], ss.se[i], ms.mean[i], ms.se[i], sum,
                  (sum - 1) / se);
      EXPECT_LT(se, 0.008) << "the test must be sharp";
      EXPECT_GT(ms.mean[i], 0.4) << "multiple scattering carries most of the light here";
      EXPECT_NEAR(sum, 1.0, 4 * se) << "point " << i / 3 << " channel " << i % 3;
    }
  }
}

namespace {

// A medium box [-1, 1]^3 (g as given, slightly chromatic, albedo 0.8) holding a diffuse floor and
// a coloured back wall, lit by a small downward area light, a directional light, and a point and a
// spot light either inside the medium or outside it (in vacuum above the box).
Scene lit_room(float g, bool point_lights_inside) {
  Scene s;
  add_surface(s, make_rectangle(vec3(0, -0.8f, 0), vec3(0.9f, 0, 0), vec3(0, 0, -0.9f)), vec3(0.6f), vec3(0));
  add_surface(s, make_rectangle(vec3(0, 0, -0.9f), vec3(0.9f, 0, 0), vec3(0, 0.9f, 0)), vec3(0.7f, 0.3f, 0.2f), vec3(0));
  add_surface(s, make_rectangle(vec3(0.2f, 0.9f, 0.1f), vec3(0.25f, 0, 0), vec3(0, 0, 0.25f)), vec3(0), vec3(4));
  add_medium(s, make_box(vec3(-1), vec3(1)), vec3(1.0f, 1.2f, 1.4f), vec3(0.8f), g);
  const float y = point_lights_inside ? 0.0f : 1.6f;
  Light p;
  p.position = vec3(-0.4f, 0.3f + y, 0.2f);
  p.intensity = vec3(1.5f);
  s.lights.push_back(p);
  Light spot;
  spot.type = LightType::Spot;
  spot.position = vec3(0.5f, 0.6f + y, 0.5f);
  spot.direction = normalize(vec3(-0.3f, -1, -0.2f));
  spot.intensity = vec3(3);
  spot.cutoff_angle = 30;
  spot.beam_width = 20;
  s.lights.push_back(spot);
  Light sun;
  sun.type = LightType::Directional;
  sun.direction = normalize(vec3(0.2f, -1, 0.1f));
  sun.intensity = vec3(0.5f);
  s.lights.push_back(sun);
  return s;
}

}  // namespace

TEST(MultipleScatter, MatchesPathTracedReferenceWithSurfacesAndEveryLightKind) {
  // The path-traced reference counts Ls_surf + Lm (surface_first = 0) and Ls_surf alone
  // (surface_first = 1, max_depth = 1); their difference is Lm. At max_depth 1 the difference is
  // Lm restricted to one interaction after x (NEE at a medium v1 and emitters hit from it), which
  // checks the path-space split at surfaces: no NEE at a surface v1, no emitter hit right after it.
  // Point-like lights in the medium are tested with the equiangular value estimator (plain NEE has
  // a heavy-tailed value there, see docs/multiple-scattering.md); outside the medium, both.
  struct Case {
    bool inside, equiangular;
    int depth;
  };
  const Case cases[] = {{true, true, 1024}, {true, true, 1}, {false, true, 1024}, {false, false, 1024}, {false, false, 1}};
  std::vector<float> pts = {0, 0, 0, 0.5f, -0.3f, 0.3f, -0.6f, 0.4f, -0.5f, 0.1f, 0.7f, 0.1f};
  std::vector<float> dirs = {0, 0, 1, 0.3f, 0.9f, -0.1f, -1, 0.2f, 0.2f, 0, -1, 0};
  const size_t floats = pts.size();
  for (int dirs_on = 0; dirs_on < 2; ++dirs_on)
    for (const Case& c : cases) {
      auto scene = std::make_shared<DeviceScene>(shared_device(), lit_room(dirs_on ? 0.5f : 0.0f, c.inside));
      const std::vector<float>* d = dirs_on ? &dirs : nullptr;
      // The light choice (by the hierarchy: a light's pmf changes from segment to segment) among four
      // kinds makes the variance per point uneven and heavy-tailed, and a standard error from 8 seeds
      // then too often too small for a 4-se check at 120 comparisons: 16 seeds everywhere.
      const int seeds = 16;
      SeedStats ms = over_seeds(seeds, floats, [&](uint32_t seed, float* out) {
        multiple_scatter_device(*scene, make_batch(pts, d, 8192, seed), out, nullptr, nullptr, c.depth, c.equiangular);
      });
      SeedStats ref = over_seeds(seeds, floats, [&](uint32_t seed, float* out) {
        std::vector<float> all(floats), surf(floats);
        inscatter_reference_device(*scene, make_batch(pts, d, 16384, seed), c.depth, false, all.data());
        inscatter_reference_device(*scene, make_batch(pts, d, 16384, seed + 1000), 1, true, surf.data());
        for (size_t i = 0; i < floats; ++i) out[i] = all[i] - surf[i];
      });
      double rel_sum = 0;
      for (size_t i = 0; i < floats; ++i) {
        double se = std::hypot(ms.se[i], ref.se[i]), rel = se / ref.mean[i];
        rel_sum += rel / floats;
        if (i % 3 == 0)
          std::printf("%s lights %s %s depth %4d point %zu R: Lm %.5f (se %.5f) ref %.5f (se %.5f) %+.1f se\n",
                      dirs_on ? "g=0.5" : "iso  ", c.inside ? "in " : "out", c.equiangular ? "equiangular" : "plain NEE  ",
                      c.depth, i / 3, ms.mean[i], ms.se[i], ref.mean[i], ref.se[i], (ms.mean[i] - ref.mean[i]) / se);
        EXPECT_LT(rel, 0.1) << "the test must be sharp: point " << i / 3;
        EXPECT_NEAR(ms.mean[i], ref.mean[i], 4 * se) << "point " << i / 3 << " channel " << i % 3;
      }
      EXPECT_LT(rel_sum, 0.05) << "the test must be sharp on average";
    }
}

namespace {

// The spread of the walks' mean over seeds, from 16 to 64 walks per point: the ratio of the pooled
// standard errors (channel G; the medium is grey), the mean relative standard error at each n
// (every point weighed alike), and the means over the points with their standard error.
struct SpreadFall {
  double ratio, rel16, rel64, mean16, mean64, se_means;
};

SpreadFall spread_fall(const DeviceScene& scene, const std::vector<float>& pts) {
  const int seeds = 8, np = int(pts.size() / 3);
  const size_t floats = pts.size();
  SeedStats a = over_seeds(seeds, floats, [&](uint32_t seed, float* out) {
    multiple_scatter_device(scene, make_batch(pts, nullptr, 16, seed), out, nullptr);
  });
  SeedStats b = over_seeds(seeds, floats, [&](uint32_t seed, float* out) {
    multiple_scatter_device(scene, make_batch(pts, nullptr, 64, seed + 100), out, nullptr);
  });
  double var_a = 0, var_b = 0;
  SpreadFall f{};
  for (int i = 0; i < np; ++i) {
    size_t k = 3 * size_t(i) + 1;
    var_a += a.se[k] * a.se[k];
    var_b += b.se[k] * b.se[k];
    f.rel16 += a.se[k] / a.mean[k] / np;
    f.rel64 += b.se[k] / b.mean[k] / np;
    f.mean16 += a.mean[k] / np;
    f.mean64 += b.mean[k] / np;
  }
  f.ratio = std::sqrt(var_a / var_b);
  f.se_means = std::sqrt(var_a + var_b) / np;
  return f;
}

}  // namespace

TEST(MultipleScatter, DenseHighAlbedoBoxIsFiniteConvergesAndFinishes) {
  // sigma_t = 10, albedo 0.99 in a 1 m box: walks of ~100 vertices. An area light outside above the
  // box and, in the first check, a point light inside. 256 points x 64 samples must finish (time
  // printed, not asserted), every output finite.
  // Convergence is checked on the area light alone: there the per-point standard deviation over
  // seeds must fall as 1/sqrt(n) (from n = 16 to 64: a factor 2) and the means agree. With the point
  // light inside, the walks' value is heavy-tailed whichever way the light is chosen: the
  // equiangular estimate of a segment passing at distance h from the light grows like 1/h while the
  // segments of a walk that circles the light pass at h with a density ~ h dh, a variance that
  // diverges logarithmically (the spread falls like sqrt(log n / n), 1.63x from 16 to 64, less as
  // 8 seeds see it: measured 1.3-1.6x by power and by the hierarchy alike, 1.9x without the point
  // light). There the check is that the means agree and that the hierarchy spreads no wider than
  // the choice by power.
  Scene s;
  add_medium(s, make_box(vec3(0), vec3(1)), vec3(10), vec3(0.99f), 0.3f);
  add_surface(s, make_rectangle(vec3(0.5f, 1.3f, 0.5f), vec3(0.3f, 0, 0), vec3(0, 0, 0.3f)), vec3(0), vec3(5));
  auto area_only = std::make_shared<DeviceScene>(shared_device(), s);
  Light p;
  p.position = vec3(0.4f, 0.45f, 0.55f);
  p.intensity = vec3(2);
  s.lights.push_back(p);
  auto scene = std::make_shared<DeviceScene>(shared_device(), s);
  const int np = 256;
  std::vector<float> pts(3 * np);
  uint32_t state = 12345;
  for (float& v : pts) {
    state = state * 1664525u + 1013904223u;
    v = 0.05f + 0.9f * float(state >> 8) / 16777216.0f;
  }
  {
    std::vector<float> v(3 * np), g(9 * np), m(kMetricFloats * np);
    auto t0 = std::chrono::steady_clock::now();
    multiple_scatter_device(*scene, make_batch(pts, nullptr, 64, 1), v.data(), g.data(), m.data());
    double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("dense box: 256 points x 64 walks in %.2f s\n", dt);
    for (float x : v) EXPECT_TRUE(std::isfinite(x) && x >= 0.0f);
    for (float x : g) EXPECT_TRUE(std::isfinite(x));
    for (float x : m) EXPECT_TRUE(std::isfinite(x));
  }
  auto print = [](const char* what, const SpreadFall& f) {
    std::printf("dense box, %s: mean relative std error %.4f at n=16, %.4f at n=64 (std ratio %.2f, "
                "1/sqrt(n): 2); mean Lm %.5f vs %.5f (se %.5f)\n",
                what, f.rel16, f.rel64, f.ratio, f.mean16, f.mean64, f.se_means);
  };
  {
    const SpreadFall f = spread_fall(*area_only, pts);
    print("area light", f);
    // Each standard error comes from 8 seeds (about 25 % relative error each, more with the tails of
    // unbiased Russian roulette in an albedo-0.99 medium), so the ratio of two is 2 within about
    // 2 x 35 % (pooled over the points: less).
    EXPECT_GT(f.ratio, 1.6);
    EXPECT_LT(f.ratio, 2.5);
    EXPECT_LT(f.rel64, 0.35);
    EXPECT_NEAR(f.mean16, f.mean64, 4 * f.se_means);
  }
  SpreadFall by[2];
  for (int sampler : {VRC_LIGHT_SAMPLER_POWER, VRC_LIGHT_SAMPLER_TREE}) {
    scene->set_light_sampler(sampler);
    by[sampler] = spread_fall(*scene, pts);
    print(sampler ? "point + area, hierarchy" : "point + area, by power", by[sampler]);
    EXPECT_GT(by[sampler].ratio, 1.15) << "the spread falls, if slower than 1/sqrt(n)";
    EXPECT_LT(by[sampler].rel64, 0.4);
    EXPECT_NEAR(by[sampler].mean16, by[sampler].mean64, 4 * by[sampler].se_means);
  }
  scene->set_light_sampler(VRC_LIGHT_SAMPLER_TREE);
  EXPECT_NEAR(by[0].mean64, by[1].mean64, 4 * std::hypot(by[0].se_means, by[1].se_means)) << "the same mean";
  EXPECT_LT(by[1].rel64, 1.1 * by[0].rel64) << "the hierarchy's walks spread no wider than by power";
}

TEST(MultipleScatter, GradientIsTheCommonRandomNumberDerivativeOfTheEstimator) {
  // A 20 m box of homogeneous medium around a point light: walks practically never meet the
  // boundary, so every walk translates rigidly with x and the central finite difference of the
  // estimator with the same random numbers (same seed, same point index) equals the analytic
  // gradient sample by sample, up to truncation and rounding. The FD is of the plain-NEE value (the
  // distance-sampled vertices alone); the gradient must be the same bits with the equiangular value
  // estimator, which changes only the value. Tolerances from the spread over seeds.
  const float h = 1e-3f;
  const vec3 light(0.1f, 0.2f, -0.1f);
  std::vector<float> pts = {1, 0, 0, -0.5f, 1.0f, 0.8f, 0.3f, 0.2f, 2.0f};
  std::vector<float> dirs = {0, 0, 1, 1, 0, 0, 0.6f, 0.8f, 0};
  const int np = 3, seeds = 8, n = 4096;
  for (int dirs_on = 0; dirs_on < 2; ++dirs_on) {
    Scene s;
    add_medium(s, make_box(vec3(-10), vec3(10)), vec3(0.8f, 1.0f, 1.2f), vec3(0.8f), dirs_on ? 0.7f : 0.0f);
    Light l;
    l.position = light;
    l.intensity = vec3(5);
    s.lights.push_back(l);
    auto scene = std::make_shared<DeviceScene>(shared_device(), s);
    const std::vector<float>* d = dirs_on ? &dirs : nullptr;
    std::vector<double> G(seeds * 9 * np), D(seeds * 9 * np);
    for (int sd = 0; sd < seeds; ++sd) {
      std::vector<float> v(3 * np), g(9 * np), v_eq(3 * np), g_eq(9 * np);
      multiple_scatter_device(*scene, make_batch(pts, d, n, sd + 1), v.data(), g.data(), nullptr, 1024, false);
      multiple_scatter_device(*scene, make_batch(pts, d, n, sd + 1), v_eq.data(), g_eq.data(), nullptr, 1024, true);
      EXPECT_EQ(g, g_eq) << "the gradient does not depend on the value estimator";
      EXPECT_NE(v, v_eq);
      for (int a = 0; a < 3; ++a) {
        std::vector<float> pp = pts, pm = pts, vp(3 * np), vm(3 * np);
        for (int i = 0; i < np; ++i) {
          pp[3 * i + a] += h;
          pm[3 * i + a] -= h;
        }
        multiple_scatter_device(*scene, make_batch(pp, d, n, sd + 1), vp.data(), nullptr, nullptr, 1024, false);
        multiple_scatter_device(*scene, make_batch(pm, d, n, sd + 1), vm.data(), nullptr, nullptr, 1024, false);
        for (int i = 0; i < np; ++i)
          for (int c = 0; c < 3; ++c) {
            size_t k = sd * 9 * np + 9 * i + 3 * c + a;
            G[k] = g[9 * i + 3 * c + a];
            D[k] = G[k] - (double(vp[3 * i + c]) - vm[3 * i + c]) / (2 * h);
          }
      }
    }
    for (int i = 0; i < np; ++i) {
      for (int k = 0; k < 9; ++k) {
        double mg = 0, md = 0, vg = 0, vd = 0;
        for (int sd = 0; sd < seeds; ++sd) {
          mg += G[sd * 9 * np + 9 * i + k] / seeds;
          md += D[sd * 9 * np + 9 * i + k] / seeds;
        }
        for (int sd = 0; sd < seeds; ++sd) {
          vg += std::pow(G[sd * 9 * np + 9 * i + k] - mg, 2) / (seeds - 1);
          vd += std::pow(D[sd * 9 * np + 9 * i + k] - md, 2) / (seeds - 1);
        }
        double se_g = std::sqrt(vg / seeds), se_d = std::sqrt(vd / seeds);
        std::printf("%s point %d ch %d axis %d: grad %+.5f (se %.5f), grad - FD %+.2e (se %.2e)\n",
                    dirs_on ? "g=0.7" : "iso  ", i, k / 3, k % 3, mg, se_g, md, se_d);
        EXPECT_LT(std::fabs(md), 4 * se_d + 1e-4 * se_g) << "point " << i << " ch " << k / 3 << " axis " << k % 3;
        EXPECT_LT(se_d, 0.05 * se_g) << "CRN differences must be far tighter than the Monte Carlo noise";
      }
    }
  }
}

TEST(MultipleScatter, OutputLayoutAndDegenerateCases) {
  Scene s;
  add_surface(s, make_rectangle(vec3(0, -0.8f, 0), vec3(0.9f, 0, 0), vec3(0, 0, -0.9f)), vec3(0.6f), vec3(0));
  add_medium(s, make_box(vec3(-1), vec3(1)), vec3(1.0f, 1.2f, 1.4f), vec3(0.8f), 0.4f);
  Light l;
  l.position = vec3(0, 0.5f, 0);
  l.intensity = vec3(2);
  s.lights.push_back(l);
  auto scene = std::make_shared<DeviceScene>(shared_device(), s);
  // Points 0-1 in the medium, point 2 outside every medium.
  std::vector<float> pts = {0.2f, 0.1f, -0.3f, -0.5f, -0.5f, 0.4f, 3, 0, 0};
  std::vector<float> dirs = {0, 0, 1, 1, 0, 0, 0, 1, 0};
  const size_t np = 3;
  std::vector<float> v(3 * np), g(9 * np), m(kMetricFloats * np, -1.0f);
  multiple_scatter_device(*scene, make_batch(pts, &dirs, 256, 7), v.data(), g.data(), m.data());
  for (size_t i = 0; i < 2; ++i) {
    for (int c = 0; c < 3; ++c) EXPECT_GT(v[3 * i + c], 0.0f) << "point " << i;
    // metric[0] = sum_k |grad_k| / n >= |sum_k grad_k / n| in luminance (triangle inequality).
    double lg[3];
    for (int a = 0; a < 3; ++a) lg[a] = 0.2126 * g[9 * i + a] + 0.7152 * g[9 * i + 3 + a] + 0.0722 * g[9 * i + 6 + a];
    double norm = std::sqrt(lg[0] * lg[0] + lg[1] * lg[1] + lg[2] * lg[2]);
    EXPECT_GT(norm, 0.0);
    EXPECT_GE(m[kMetricFloats * i], norm * (1 - 1e-5));
    for (int k = 1; k < kMetricFloats; ++k) EXPECT_EQ(m[kMetricFloats * i + k], 0.0f) << "no Hessian for MS";
  }
  for (int k = 0; k < 3; ++k) EXPECT_EQ(v[6 + k], 0.0f) << "outside every medium";
  for (int k = 0; k < 9; ++k) EXPECT_EQ(g[18 + k], 0.0f);
  for (int k = 0; k < kMetricFloats; ++k) EXPECT_EQ(m[2 * kMetricFloats + k], 0.0f);
  // Same seed, same bits; another seed, other noise; null gradient and metric are fine.
  std::vector<float> v2(3 * np), v3(3 * np);
  multiple_scatter_device(*scene, make_batch(pts, &dirs, 256, 7), v2.data(), nullptr);
  multiple_scatter_device(*scene, make_batch(pts, &dirs, 256, 8), v3.data(), nullptr);
  EXPECT_EQ(v, v2);
  EXPECT_NE(v, v3);
  // No interaction after x allowed: nothing is multiple scattering.
  std::vector<float> v0(3 * np, -1.0f), g0(9 * np, -1.0f);
  multiple_scatter_device(*scene, make_batch(pts, &dirs, 64, 7), v0.data(), g0.data(), nullptr, 0);
  for (float x : v0) EXPECT_EQ(x, 0.0f);
  for (float x : g0) EXPECT_EQ(x, 0.0f);
  // Deeper walks only add light.
  std::vector<float> v1(3 * np), vd(3 * np);
  multiple_scatter_device(*scene, make_batch(pts, &dirs, 4096, 9), v1.data(), nullptr, nullptr, 1);
  multiple_scatter_device(*scene, make_batch(pts, &dirs, 4096, 9), vd.data(), nullptr, nullptr, 1024);
  for (size_t i = 0; i < 6; ++i) EXPECT_GT(vd[i], v1[i] * 1.05f) << i;
  // Bad arguments are refused.
  InScatterBatch bad = make_batch(pts, &dirs, 0, 1);
  EXPECT_THROW(multiple_scatter_device(*scene, bad, v.data(), nullptr), std::exception);
}
