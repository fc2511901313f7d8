// Grid media at their extremes: a 256^3 procedural smoke grid loads and renders on the device
// within 2 GiB (its memory and load time printed), a grid with a single voxel, and a grid so
// dense that ratio tracking and the quadratures meet exp underflow.
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <chrono>
#include <cmath>
#include "../../examples/smoke/smoke_field.h"
#include "render/renderer.h"
#include "scene/density_grid.h"
#include "scene/device_scene.h"
#include "scene_builders.h"

using namespace vrc;
using namespace vrc::test;

namespace {

Scene grid_scene(std::shared_ptr<const DensityGrid> g, float sigma_t) {
  Scene s;
  s.camera.origin = vec3(0.5f, 0.6f, 2.6f);
  s.camera.target = vec3(0.5f, 0.5f, 0.5f);
  s.camera.width = s.camera.height = 16;
  Medium m;
  m.kind = MediumKind::Heterogeneous;
  m.sigma_t = vec3(sigma_t);
  m.albedo = vec3(0.9f);
  m.density = std::move(g);
  Mesh box = grid_box(*m.density);
  m.boundary = int(s.meshes.size());
  box.medium = 0;
  box.material = -1;
  s.meshes.push_back(std::move(box));
  s.media.push_back(m);
  Light l;
  l.position = vec3(1.6f, 1.8f, 1.2f);
  l.intensity = vec3(8.0f);
  s.lights.push_back(l);
  return s;
}

std::vector<float> render(const std::shared_ptr<DeviceScene>& scene, const char* integrator, int spp) {
  Renderer r(shared_device(), integrator);
  r.set_int("spp", spp);
  r.set_scene(scene);
  r.render();
  return r.framebuffer();
}

double mean_finite(const std::vector<float>& img) {
  double sum = 0.0;
  for (float v : img) {
    EXPECT_TRUE(std::isfinite(v));
    sum += v;
  }
  return sum / double(img.size());
}

}  // namespace

TEST(GridExtremes, A256CubedGridLoadsAndRendersWithinTwoGiB) {
  const int n = 256;
  std::vector<float> v(size_t(n) * n * n);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
        v[size_t(x) + size_t(n) * (size_t(y) + size_t(n) * z)] =
            vrc_smoke::density((x + 0.5f) / n, (y + 0.5f) / n, (z + 0.5f) / n, 0.0f, true);
  const auto t0 = std::chrono::steady_clock::now();
  auto g = density_grid_from_dense(v.data(), n, n, n, vec3(0.0f), 1.0f / n, {}, "smoke 256^3");
  const double load_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  auto scene = std::make_shared<DeviceScene>(shared_device(), grid_scene(g, 6.0f));
  const double mib = double(scene->grids.size()) / (1 << 20);
  std::vector<float>().swap(v);
  const double pt = mean_finite(render(scene, "pt", 16)), rc = mean_finite(render(scene, "rc", 2));
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  const double peak_mib = double(ru.ru_maxrss) / 1024.0;
  std::printf("[ grid ] 256^3: %zu active voxels, device grid %.1f MiB (%.2f bytes per active voxel), "
              "built in %.2f s; peak RSS %.0f MiB; mean pt %.4g rc %.4g\n",
              g->active_voxels, mib, double(scene->grids.size()) / double(g->active_voxels), load_s, peak_mib, pt, rc);
  EXPECT_LT(mib, 2048.0);
  EXPECT_LT(peak_mib, 2048.0);
  EXPECT_GT(pt, 0.0);
  EXPECT_NEAR(rc / pt, 1.0, 0.1);
}

TEST(GridExtremes, OneVoxelAndOpaqueGridsStayFinite) {
  // One voxel: the whole medium is the trilinear hat around it.
  std::vector<float> one(27, 0.0f);
  one[13] = 5.0f;
  auto tiny = density_grid_from_dense(one.data(), 3, 3, 3, vec3(0.0f), 1.0f / 3.0f, {}, "one voxel");
  auto s1 = std::make_shared<DeviceScene>(shared_device(), grid_scene(tiny, 4.0f));
  EXPECT_GT(mean_finite(render(s1, "pt", 16)), 0.0);
  mean_finite(render(s1, "rc", 2));
  // sigma_t * density up to 2e4 / m: optical depths in the thousands across the grid.
  std::vector<float> dense(8 * 8 * 8, 1.0f);
  auto opaque = density_grid_from_dense(dense.data(), 8, 8, 8, vec3(0.0f), 1.0f / 8.0f, {}, "opaque");
  auto s2 = std::make_shared<DeviceScene>(shared_device(), grid_scene(opaque, 2e4f));
  mean_finite(render(s2, "pt", 4));
  mean_finite(render(s2, "rc", 1));
}
