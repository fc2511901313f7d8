// A grid's majorant pyramid (scene/majorant_levels.h): coarser levels bound the finer ones exactly,
// a medium picks fine blocks around a density spike and coarse ones in a smooth thin grid, the
// device gets the level chosen, and a warning comes only where even the best blocks waste most
// collisions.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>
#include "device/device.h"
#include "scene/density_grid.h"
#include "scene/device_scene.h"
#include "scene/majorant_levels.h"
#include "scene_builders.h"
#include "vrc.h"
#include <nlohmann/json.hpp>

using namespace vrc;

namespace {

// A Gaussian blob on n^3 voxels (peak 1), optionally with one voxel at `spike`.
std::vector<float> blob(int n, float spike) {
  std::vector<float> v(size_t(n) * n * n);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const float px = (x + 0.5f) / n - 0.5f, py = (y + 0.5f) / n - 0.5f, pz = (z + 0.5f) / n - 0.5f;
        v[size_t(x) + size_t(n) * (size_t(y) + size_t(n) * z)] = std::exp(-(px * px + py * py + pz * pz) / 0.08f);
      }
  if (spike > 0.0f) v[size_t(n / 2) + size_t(n) * (size_t(n / 2) + size_t(n) * (n / 2))] = spike;
  return v;
}

std::shared_ptr<const DensityGrid> grid_of(const std::vector<float>& v, int n) {
  return density_grid_from_dense(v.data(), n, n, n, vec3(-0.5f), 1.0f / float(n), {}, "test grid");
}

size_t cell(const MajorantLevel& l, int x, int y, int z) {
  return size_t(x) + size_t(l.dims[0]) * (size_t(y) + size_t(l.dims[1]) * z);
}

}  // namespace

TEST(MajorantLevels, EachCoarserLevelIsTheMaximumAndMeanOfItsChildren) {
  const int n = 16;
  auto g = grid_of(blob(n, 1e4f), n);
  ASSERT_GE(g->majorants.size(), 4u);
  EXPECT_EQ(g->majorants.front().block, 1);
  for (size_t k = 1; k < g->majorants.size(); ++k) {
    const MajorantLevel &fine = g->majorants[k - 1], &coarse = g->majorants[k];
    EXPECT_EQ(coarse.block, 2 * fine.block);
    for (int z = 0; z < coarse.dims[2]; ++z)
      for (int y = 0; y < coarse.dims[1]; ++y)
        for (int x = 0; x < coarse.dims[0]; ++x) {
          float m = 0.0f;
          double mass = 0.0;
          for (int c = 0; c < 8; ++c) {
            const int fx = 2 * x + (c & 1), fy = 2 * y + (c >> 1 & 1), fz = 2 * z + (c >> 2);
            if (fx >= fine.dims[0] || fy >= fine.dims[1] || fz >= fine.dims[2]) continue;
            m = std::max(m, fine.max[cell(fine, fx, fy, fz)]);
            mass += fine.mean[cell(fine, fx, fy, fz)] * fine.covered(cell(fine, fx, fy, fz));
          }
          const double mean = mass / coarse.covered(cell(coarse, x, y, z));
          EXPECT_EQ(coarse.max[cell(coarse, x, y, z)], m);
          EXPECT_NEAR(coarse.mean[cell(coarse, x, y, z)], mean, 1e-4 * (1.0 + mean));
        }
  }
  // Every level's means hold the grid's mass, the sum of its voxels.
  double mass = 0.0;
  for (float v : blob(n, 1e4f)) mass += v;
  for (const MajorantLevel& level : g->majorants) {
    double held = 0.0;
    for (size_t b = 0; b < level.mean.size(); ++b) held += level.mean[b] * level.covered(b);
    EXPECT_NEAR(held, mass, 1e-4 * mass) << "block " << level.block;
  }
}

TEST(MajorantLevels, ASpikeGetsFineBlocksAThinSmoothGridCoarseOnes) {
  const int n = 16;
  auto spiky = grid_of(blob(n, 1e4f), n);
  auto smooth = grid_of(blob(n, 0.0f), n);
  const float h = 1.0f / n;
  // The case (sigma_t 4, one voxel at 1e4): 8-voxel blocks tracked it 60x slower.
  EXPECT_LE(spiky->majorants[choose_majorant_level(spiky->majorants, 4.0f, h)].block, 2);
  // A thin smooth blob: block steps cost more than the few extra collisions.
  EXPECT_GE(smooth->majorants[choose_majorant_level(smooth->majorants, 0.5f, h)].block, 8);
  // Thicker, the same blob wants smaller blocks.
  EXPECT_LT(smooth->majorants[choose_majorant_level(smooth->majorants, 200.0f, h)].block,
            smooth->majorants[choose_majorant_level(smooth->majorants, 0.5f, h)].block);
}

TEST(MajorantLevels, TheDeviceTracksTheChosenLevel) {
  const int n = 16;
  const std::vector<float> v = blob(n, 1e4f);
  Scene s;
  test::add_grid_medium(s, grid_of(v, n), make_box(vec3(-0.5f), vec3(0.5f)), vec3(4.0f), vec3(0.8f), 0.0f);
  DeviceScene d(test::shared_device(), s);
  ASSERT_EQ(d.media.size(), 1u);
  EXPECT_FLOAT_EQ(d.media[0].block_origin.s[3], 1.0f / 2.0f);  // 1 / B for B = 2
  EXPECT_TRUE(d.warnings.empty()) << d.warnings.front();
}

TEST(MajorantLevels, WarnsOnlyWhereTheBestBlocksWasteMostCollisions) {
  // A lone optically thick spike in a smooth blob: its few rays stop in it; no word.
  const int n = 16;
  auto spiky = grid_of(blob(n, 1e4f), n);
  const MajorantLevel& best = spiky->majorants[choose_majorant_level(spiky->majorants, 4.0f, 1.0f / n)];
  EXPECT_EQ(majorant_warning(best, 4.0f, 1.0f / n, 1e4f, "m"), "");
  // Blocks whose maxima are 100x their means, thick enough for rays to draw many: a warning that
  // names the medium and the ratio.
  MajorantLevel sparkly;
  sparkly.block = 8;
  sparkly.dims = {8, 8, 8};
  sparkly.span = {64, 64, 64};
  sparkly.max.assign(512, 100.0f);
  sparkly.mean.assign(512, 1.0f);
  const std::string w = majorant_warning(sparkly, 1.0f, 0.125f, 100.0f, "media[2] (g.vdb)");
  EXPECT_NE(w.find("media[2] (g.vdb)"), std::string::npos) << w;
  EXPECT_NE(w.find("about 100 tentative"), std::string::npos) << w;
  // The same blocks in a medium so thin that a ray draws a handful of collisions: no word.
  EXPECT_EQ(majorant_warning(sparkly, 0.001f, 0.125f, 100.0f, "m"), "");
  // Maxima close to the means: no word however thick.
  sparkly.max.assign(512, 2.0f);
  EXPECT_EQ(majorant_warning(sparkly, 10.0f, 0.125f, 2.0f, "m"), "");
}

// Through the C API: vrcGetSceneWarnings says "[]" for a smooth grid, names the medium for a grid
// whose best blocks still waste most collisions (130^3 voxels: the finest blocks are 2 voxels; one
// voxel in 27 at 100 times the rest puts a peak in every block), and fails before any commit.
TEST(MajorantLevels, SceneWarningsThroughTheCApi) {
  VRCDevice dev = vrcNewDevice(nullptr);
  ASSERT_NE(dev, nullptr);
  VRCScene s = vrcNewScene(dev);
  EXPECT_EQ(vrcGetSceneWarnings(s), nullptr);
  const char* msg = nullptr;
  EXPECT_EQ(vrcGetError(dev, &msg), VRC_ERROR_INVALID_OPERATION);
  const int n = 130;
  std::vector<float> v(size_t(n) * n * n, 1.0f);
  const float origin[3] = {-0.5f, -0.5f, -0.5f}, sigma_t[3] = {1, 1, 1}, albedo[3] = {0.8f, 0.8f, 0.8f};
  ASSERT_EQ(vrcSceneAddGridMedium(s, v.data(), n, n, n, origin, 1.0f / n, sigma_t, albedo, 0.0f, nullptr, 0, nullptr, 0),
            VRC_ERROR_NONE);
  ASSERT_EQ(vrcCommitScene(s), VRC_ERROR_NONE);
  ASSERT_NE(vrcGetSceneWarnings(s), nullptr);
  EXPECT_STREQ(vrcGetSceneWarnings(s), "[]");
  vrcReleaseScene(s);
  s = vrcNewScene(dev);
  for (int z = 0; z < n; z += 3)
    for (int y = 0; y < n; y += 3)
      for (int x = 0; x < n; x += 3) v[size_t(x) + size_t(n) * (size_t(y) + size_t(n) * z)] = 100.0f;
  ASSERT_EQ(vrcSceneAddGridMedium(s, v.data(), n, n, n, origin, 1.0f / n, sigma_t, albedo, 0.0f, nullptr, 0, nullptr, 0),
            VRC_ERROR_NONE);
  ASSERT_EQ(vrcCommitScene(s), VRC_ERROR_NONE);
  const nlohmann::json w = nlohmann::json::parse(vrcGetSceneWarnings(s));
  ASSERT_EQ(w.size(), 1u) << w.dump();
  EXPECT_NE(w[0].get<std::string>().find("media[0]"), std::string::npos) << w.dump();
  EXPECT_NE(w[0].get<std::string>().find("tentative collisions per real one"), std::string::npos) << w.dump();
  vrcReleaseScene(s);
  vrcReleaseDevice(dev);
}
