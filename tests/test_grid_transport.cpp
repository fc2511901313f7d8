// Light transport in dense, high-albedo grid media (clouds), where most of the light has scattered
// many times: the multiple-scattering kernel against the furnace's closed form and against the
// path-traced in-scattering reference at points inside a grid; the records' balls against the
// density around them; rc's image of a cloud with a thin fringe against pt's; and the light
// transmittance volumes against the density integrated along the connections.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <algorithm>
#include <functional>
#include <vector>
#include "render/multiple_scatter.h"
#include "render/path_tracer.h"
#include "render/renderer.h"
#include "render/world_radius.h"
#include "render/single_scatter.h"
#include "scene/density_grid.h"
#include "scene/light_volumes.h"
#include "scene/device_scene.h"
#include "scene/scene.h"
#include "scene_builders.h"
#include "seed_stats.h"
#include "reference/image_metrics.h"

using namespace vrc;
using namespace vrc::test;

namespace {


// A cloud-like grid: a smooth blob of peak density 1 with a soft edge, on n^3 voxels filling [lo, hi]^3.
void add_cloud(Scene& s, float lo, float hi, float sigma_t, float albedo, float g, int n = 24) {
  std::vector<float> v(size_t(n) * n * n);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const float dx = (x + 0.5f) / n - 0.5f, dy = (y + 0.5f) / n - 0.5f, dz = (z + 0.5f) / n - 0.5f;
        const float r2 = (dx * dx + dy * dy + dz * dz) / 0.16f;
        v[size_t(x) + size_t(n) * (size_t(y) + size_t(n) * z)] = std::max(0.0f, 1.0f - r2 * r2) + 0.01f;
      }
  add_grid_medium(s, density_grid_from_dense(v.data(), n, n, n, vec3(lo), (hi - lo) / float(n), {}, "cloud"),
                  make_box(vec3(lo), vec3(hi)), vec3(sigma_t), vec3(albedo), g);
}

}  // namespace

TEST(GridTransport, FurnaceCompletesSingleScatteringInADenseGrid) {
  // A non-absorbing grid inside a closed box of black emitters of radiance 1: Li = 1 everywhere,
  // so single scattering from the lights plus multiple scattering is 1 at every point, however
  // many times the light scattered (optical thickness about 16 through the centre).
  Scene s;
  add_furnace_walls(s);
  add_cloud(s, -0.95f, 0.95f, 20.0f, 1.0f, 0.0f);
  auto scene = std::make_shared<DeviceScene>(shared_device(), s);
  std::vector<float> pts = {0, 0, 0, 0.3f, -0.2f, 0.1f, -0.45f, 0.4f, -0.1f, 0.0f, 0.6f, 0.0f};
  const size_t floats = pts.size();
  const int seeds = 6;
  SeedStats ss = over_seeds(seeds, floats, [&](uint32_t seed, float* out) {
    single_scatter_device(*scene, make_batch(pts, nullptr, 1 << 13, seed), out, nullptr);
  });
  SeedStats ms = over_seeds(seeds, floats, [&](uint32_t seed, float* out) {
    multiple_scatter_device(*scene, make_batch(pts, nullptr, 1024, seed), out, nullptr);
  });
  for (size_t i = 0; i < floats; ++i) {
    const double sum = ss.mean[i] + ms.mean[i], se = std::hypot(ss.se[i], ms.se[i]);
    if (i % 3 == 0)
      std::printf("grid furnace point %zu: Ls %.4f + Lm %.4f = %.4f (se %.4f, %+.1f se)\n", i / 3, ss.mean[i],
                  ms.mean[i], sum, se, (sum - 1) / se);
    EXPECT_LT(se, 0.01) << "the test must be sharp";
    EXPECT_NEAR(sum, 1.0, std::max(4 * se, 0.005)) << "point " << i / 3;
  }
}

TEST(GridTransport, MultipleScatteringMatchesThePathTracerInACloud) {
  // A cloud of albedo 0.99 (optical thickness about 16 across) over a floor, lit by a sun: the
  // multiple-scattering kernel against the path-traced reference (every path after the first
  // interaction minus single scattering from surfaces), at points inside the cloud, near its lit
  // top, in its core and at its shadowed bottom.
  Scene s;
  add_surface(s, make_rectangle(vec3(0, -1.0f, 0), vec3(2, 0, 0), vec3(0, 0, -2)), vec3(0.5f), vec3(0));
  add_cloud(s, -0.8f, 0.8f, 24.0f, 0.99f, 0.0f);
  s.lights.push_back(directional_light(normalize(vec3(0.3f, -1, 0.2f)), vec3(2.0f)));
  auto scene = std::make_shared<DeviceScene>(shared_device(), s);
  std::vector<float> pts = {0, 0.45f, 0, 0, 0, 0, 0.1f, -0.4f, 0.1f, -0.3f, 0.2f, 0.2f};
  const size_t floats = pts.size();
  const int seeds = 6;
  SeedStats ms = over_seeds(seeds, floats, [&](uint32_t seed, float* out) {
    multiple_scatter_device(*scene, make_batch(pts, nullptr, 1024, seed), out, nullptr);
  });
  SeedStats ref = over_seeds(seeds, floats, [&](uint32_t seed, float* out) {
    std::vector<float> all(floats), surf(floats);
    inscatter_reference_device(*scene, make_batch(pts, nullptr, 2048, seed), 1024, false, all.data());
    inscatter_reference_device(*scene, make_batch(pts, nullptr, 2048, seed + 1000), 1, true, surf.data());
    for (size_t i = 0; i < floats; ++i) out[i] = all[i] - surf[i];
  });
  for (size_t i = 0; i < floats; ++i) {
    const double se = std::hypot(ms.se[i], ref.se[i]);
    if (i % 3 == 0)
      std::printf("cloud point %zu: Lm %.5f (se %.5f) ref %.5f (se %.5f) ratio %.4f %+.1f se\n", i / 3, ms.mean[i],
                  ms.se[i], ref.mean[i], ref.se[i], ms.mean[i] / ref.mean[i], (ms.mean[i] - ref.mean[i]) / se);
    EXPECT_LT(se / ref.mean[i], 0.04) << "the test must be sharp: point " << i / 3;
    EXPECT_NEAR(ms.mean[i], ref.mean[i], 4 * se) << "point " << i / 3 << " channel " << i % 3;
  }
}

TEST(GridTransport, RecordBallsStopAtADenseCoreNextToAThinFringe) {
  // Density 0.01 (flat) around a core of density 1 (sigma_t 24): the centre's gradient is 0 in the
  // fringe, yet a ball from there must not reach the core, and one inside the flat core keeps its size.
  Scene s;
  add_cloud(s, -0.8f, 0.8f, 24.0f, 0.99f, 0.0f);
  const DensityGrid& g = *s.media[0].density;
  const vec3 fringe(0.0f, 0.0f, 0.75f);  // the core's density reaches 0.5 near r = 0.34
  ASSERT_NEAR(sample_density(g, fringe), 0.01f, 1e-4f);
  const float r = density_ball_radius(g, fringe, 0.5f, 24.0f);
  EXPECT_LT(r, 0.2f) << "the ball reaches into the core";
  EXPECT_GT(r, 0.02f) << "the fringe itself is flat";
  for (const vec3& d : {vec3(0, 0, -1), vec3(0.6f, 0, -0.8f), vec3(0, 0.6f, -0.8f)})
    for (float f : {0.25f, 0.5f, 1.0f})
      EXPECT_LE(std::fabs(sample_density(g, fringe + d * (f * r)) - 0.01f) * 24.0f * f * r,
                kBallOpticalDifference * 1.05f);
  EXPECT_NEAR(density_ball_radius(g, vec3(0.0f), 0.01f, 24.0f), 0.01f, 1e-6f) << "the core's centre is flat";
  EXPECT_NEAR(density_ball_radius(g, fringe, 0.5f, 0.1f), 0.5f, 1e-6f) << "optically thin: nothing changes";
}

TEST(GridTransport, CacheAgreesWithThePathTracerOnACloudWithAThinFringe) {
  // The case that fringe records got wrong: a cloud of albedo 0.99 with a thin, flat fringe filling
  // its box, lit by a sun over a floor. rc's records in the fringe reached into the core with the
  // radius of the fringe's long mean free path: rc's mean was 0.964 of pt's (48^2, sigma_t 30).
  Scene s;
  add_surface(s, make_rectangle(vec3(0, -0.7f, 0), vec3(3, 0, 0), vec3(0, 0, -3)), vec3(0.5f), vec3(0));
  add_cloud(s, -0.5f, 0.5f, 30.0f, 0.99f, 0.0f, 16);
  s.lights.push_back(directional_light(normalize(vec3(-0.3f, -1, -0.4f)), vec3(3.0f)));
  s.camera.origin = vec3(0, 0.5f, 3.2f);
  s.camera.target = vec3(0, -0.2f, 0);
  s.camera.width = s.camera.height = 32;
  auto scene = std::make_shared<DeviceScene>(shared_device(), s);
  auto render = [&](const char* integrator, int spp) {
    Renderer r(shared_device(), integrator);
    r.set_int("spp", spp);
    r.set_scene(scene);
    r.render();
    return r.framebuffer();
  };
  const std::vector<float> pt = render("pt", 1024), rc = render("rc", 2);
  double mp = 0, mr = 0;
  for (size_t i = 0; i < pt.size(); ++i) {
    ASSERT_TRUE(std::isfinite(rc[i]));
    mp += pt[i];
    mr += rc[i];
  }
  std::printf("cloud with a fringe: rc / pt %.4f, relMSE %.5f\n", mr / mp, rel_mse(rc, pt));
  EXPECT_NEAR(mr / mp, 1.0, 0.015);
}

TEST(GridTransport, LightVolumesHoldTheOpticalDepthOfEveryConnection) {
  // A point light inside the cloud's box, a sun and a point light outside: for points a of the
  // medium and b between a and the light, the transmittance from the volume,
  // exp(-sigma_t (D(a) - D(b))), against the density integrated finely along the same connection.
  Scene s;
  add_cloud(s, -0.8f, 0.8f, 6.0f, 0.99f, 0.0f, 20);
  s.lights.push_back(point_light(vec3(0.2f, 0.5f, 0.1f), vec3(1.0f)));
  s.lights.push_back(directional_light(normalize(vec3(0.3f, -1, 0.2f)), vec3(1.0f)));
  s.lights.push_back(point_light(vec3(3.0f, 2.0f, 1.0f), vec3(1.0f)));  // outside the box
  auto scene = std::make_shared<DeviceScene>(shared_device(), s);
  const DensityGrid& g = *s.media[0].density;
  ASSERT_GE(scene->info().light_volumes, 0);
  auto fine = [&](vec3 a, vec3 b) {  // density integral over [a, b], midpoint at 1/16 voxel
    const float len = length(b - a);
    const int n = std::max(1, int(std::ceil(len / (g.min_voxel_world / 16.0f))));
    double sum = 0.0;
    for (int i = 0; i < n; ++i) sum += sample_density(g, a + (b - a) * ((i + 0.5f) / n));
    return sum * len / n;
  };
  uint32_t state = 12345;
  auto u = [&]() { state = state * 1664525u + 1013904223u; return float(state >> 8) / 16777216.0f; };
  for (int light = 0; light < 3; ++light) {
    const int at = light_volume_of(scene->grids, scene->info(), light, 0);
    ASSERT_GE(at, 0) << "light " << light;
    double worst = 0.0, sum_err = 0.0;
    std::vector<double> errs;
    for (int k = 0; k < 200; ++k) {
      const vec3 a(-0.75f + 1.5f * u(), -0.75f + 1.5f * u(), -0.75f + 1.5f * u());
      // b: part of the way from a toward the light, still inside the box.
      vec3 toward = light == 1 ? -s.lights[1].direction : normalize(s.lights[light].position - a);
      float reach = 0.0f;  // distance to the box's exit or the light
      for (float t = 0.0f; t < 3.0f; t += 0.001f) {
        const vec3 p = a + toward * t;
        if (std::fabs(p.x) > 0.8f || std::fabs(p.y) > 0.8f || std::fabs(p.z) > 0.8f) break;
        if (light != 1 && t >= length(s.lights[light].position - a)) break;
        reach = t;
      }
      const vec3 b = a + toward * (reach * u());
      const double from_volume = 6.0 * (light_volume_depth(scene->grids, at, a) - light_volume_depth(scene->grids, at, b));
      const double direct = 6.0 * fine(a, b);
      worst = std::max(worst, std::fabs(from_volume - direct) / (1.0 + direct));
      errs.push_back(std::fabs(std::exp(-from_volume) - std::exp(-direct)));
      sum_err += errs.back();
    }
    std::sort(errs.begin(), errs.end());
    std::printf("light %d: worst |tau_volume - tau| / (1 + tau) = %.4f; |Tr error| mean %.4f p95 %.4f max %.4f\n", light,
                worst, sum_err / errs.size(), errs[errs.size() * 95 / 100], errs.back());
    // The lattice's trilinear bias, two nodes per voxel (one gave mean 0.006, p95 0.03, max 0.11).
    EXPECT_LT(sum_err / double(errs.size()), 0.004) << "light " << light;
    EXPECT_LT(errs[errs.size() * 95 / 100], 0.02) << "light " << light;
    EXPECT_LT(errs.back(), 0.08) << "light " << light;
  }
}

TEST(GridTransport, RcWithLightVolumesMatchesRatioTracking) {
  // The committed smoke with its point light, at 32^2: rc with the volumes and with ratio tracking
  // estimate the same image (means within 1 %).
  Scene s;
  load_scene_file(s, std::string(VRC_SOURCE_DIR) + "/tests/scenes/smoke_point.json");
  s.camera.width = s.camera.height = 32;
  auto scene = std::make_shared<DeviceScene>(shared_device(), s);
  auto render = [&](int volumes) {
    Renderer r(shared_device(), "rc");
    r.set_int("spp", 4);
    r.set_int("light_volumes", volumes);
    r.set_scene(scene);
    r.render();
    double sum = 0.0;
    for (float v : r.framebuffer()) sum += v;
    return sum;
  };
  const double with = render(1), without = render(0);
  std::printf("rc with light volumes / with ratio tracking: %.4f\n", with / without);
  EXPECT_NEAR(with / without, 1.0, 0.01);
}
