// Light transport in dense, high-albedo grid media (clouds), where most of the light has scattered
// many times: the multiple-scattering kernel against the furnace's closed form and against the
// path-traced in-scattering reference at points inside a grid; the records' balls against the
// density around them; and rc's image of a cloud with a thin fringe against pt's.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <vector>
#include "render/multiple_scatter.h"
#include "render/path_tracer.h"
#include "render/renderer.h"
#include "render/world_radius.h"
#include "render/single_scatter.h"
#include "scene/density_grid.h"
#include "scene/device_scene.h"
#include "scene/scene.h"
#include "scene_builders.h"
#include "reference/image_metrics.h"

using namespace vrc;
using namespace vrc::test;

namespace {

struct SeedStats {
  std::vector<double> mean, se;
};

SeedStats over_seeds(int seeds, size_t floats, const std::function<void(uint32_t, float*)>& run) {
  std::vector<double> sum(floats, 0.0), sum2(floats, 0.0);
  std::vector<float> out(floats);
  for (int s = 1; s <= seeds; ++s) {
    run(uint32_t(s), out.data());
    for (size_t i = 0; i < floats; ++i) {
      sum[i] += out[i];
      sum2[i] += double(out[i]) * out[i];
    }
  }
  SeedStats st{std::vector<double>(floats), std::vector<double>(floats)};
  for (size_t i = 0; i < floats; ++i) {
    st.mean[i] = sum[i] / seeds;
    st.se[i] = std::sqrt(std::max(0.0, (sum2[i] - seeds * st.mean[i] * st.mean[i]) / (seeds - 1)) / seeds);
  }
  return st;
}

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
  Medium m;
  m.kind = MediumKind::Heterogeneous;
  m.sigma_t = vec3(sigma_t);
  m.albedo = vec3(albedo);
  m.g = g;
  m.density = density_grid_from_dense(v.data(), n, n, n, vec3(lo), (hi - lo) / float(n), {}, "cloud");
  Mesh box = make_box(vec3(lo), vec3(hi));
  m.boundary = int(s.meshes.size());
  box.medium = int(s.media.size());
  box.material = -1;
  s.meshes.push_back(std::move(box));
  s.media.push_back(m);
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
