// The one definition of which path segments rc's caches own (kernels/shared/cache_split.h), the
// host's medium interface (scene/host_medium.h), the integrator registry (render/integrators.h),
// the planner's typed override of rc's options (RcOverride) and the launchers' buffer counts.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include "core/error.h"
#include "device/settled_waits.h"
#include "render/camera_pass.h"
#include "render/integrators.h"
#include "render/options.h"
#include "render/path_tracer.h"
#include "scene/device_scene.h"
#include "scene/host_medium.h"
#include "scene_builders.h"

using namespace vrc;
using namespace vrc::test;

namespace {

fp64::vrc_cache_split split(int mode, float max_g) { return fp64::vrc_cache_split_make(mode, max_g); }

// A camera looking down -z through a box [-1, 1]^3 of medium (asymmetry g) at a grey floor at
// z = -2: every camera ray crosses the box, and the floor's gather rays (into +z) enter it again.
std::shared_ptr<DeviceScene> box_over_floor(float g) {
  Scene s;
  s.camera.origin = vec3(0, 0, 5);
  s.camera.target = vec3(0, 0, 0);
  s.camera.fov_degrees = 10.0f;
  s.camera.width = s.camera.height = 4;
  add_surface(s, make_rectangle(vec3(0, 0, -2), vec3(4, 0, 0), vec3(0, 4, 0)), vec3(0.8f), vec3(0.0f));
  add_medium(s, make_box(vec3(-1.0f), vec3(1.0f)), vec3(0.5f), vec3(0.9f), g);
  s.lights.push_back(point_light(vec3(0, 0, 3), vec3(1.0f)));
  return std::make_shared<DeviceScene>(shared_device(), s);
}

// March points of the camera pass under `s`: on the camera rays, and on the gather rays.
std::pair<size_t, size_t> march_points(const DeviceScene& scene, const fp64::vrc_cache_split& s) {
  CameraPassOptions cp;
  cp.spp = 2;
  cp.split = s;
  const size_t camera = camera_pass(scene, cp).size();
  cp.gather_rays = 4;
  return {camera, camera_pass(scene, cp).size() - camera};
}

}  // namespace

TEST(CacheSplit, OwnsTheSegmentsItsModeNames) {
  const float iso = 0.0f, tiny = 0.5f * VRC_HG_ISOTROPIC_EPS, mid = 0.5f, strong = -0.95f;
  for (float g : {iso, tiny, mid, strong}) {
    const bool isotropic = std::fabs(g) < VRC_HG_ISOTROPIC_EPS, cached = std::fabs(g) <= 0.9f;
    EXPECT_FALSE(fp64::vrc_split_owns(split(VRC_SPLIT_NONE, 0.9f), 0, g)) << g;
    EXPECT_FALSE(fp64::vrc_split_owns(split(VRC_SPLIT_NONE, 0.9f), 1, g)) << g;
    for (int mode : {VRC_SPLIT_CAMERA, VRC_SPLIT_GATHER_ISOTROPIC, VRC_SPLIT_GATHER_CACHED}) {
      const fp64::vrc_cache_split s = split(mode, 0.9f);
      EXPECT_EQ(fp64::vrc_split_owns(s, 0, g) != 0, cached) << mode << " " << g;
      const bool gathered = mode == VRC_SPLIT_GATHER_ISOTROPIC ? isotropic
                            : mode == VRC_SPLIT_GATHER_CACHED  ? isotropic || cached
                                                               : false;
      EXPECT_EQ(fp64::vrc_split_owns(s, 1, g) != 0, gathered) << mode << " " << g;
      EXPECT_FALSE(fp64::vrc_split_owns(s, 2, g)) << "only the eye and gather segments";
    }
  }
  // |g| exactly at max_g is cached; every medium under VRC_SPLIT_EVERY_MEDIUM.
  EXPECT_TRUE(fp64::vrc_split_owns(split(VRC_SPLIT_CAMERA, 0.5f), 0, 0.5f));
  EXPECT_TRUE(fp64::vrc_split_owns(split(VRC_SPLIT_CAMERA, VRC_SPLIT_EVERY_MEDIUM), 0, -0.999f));
  // rc's split from its gather and records.
  EXPECT_EQ(fp64::vrc_rc_cache_split(0, 1, 0.9f).mode, VRC_SPLIT_CAMERA);
  EXPECT_EQ(fp64::vrc_rc_cache_split(1, 0, 0.9f).mode, VRC_SPLIT_GATHER_ISOTROPIC);
  EXPECT_EQ(fp64::vrc_rc_cache_split(1, 1, 0.9f).mode, VRC_SPLIT_GATHER_CACHED);
}

TEST(CacheSplit, CameraPassMarchesExactlyTheOwnedSegments) {
  {
    auto scene = box_over_floor(0.0f);
    const auto none = march_points(*scene, split(VRC_SPLIT_NONE, 0.9f));
    EXPECT_EQ(none.first, 0u);
    EXPECT_EQ(none.second, 0u);
    const auto camera = march_points(*scene, split(VRC_SPLIT_CAMERA, 0.9f));
    EXPECT_GT(camera.first, 0u);
    EXPECT_EQ(camera.second, 0u) << "the camera split owns no gather segment";
    const auto gather = march_points(*scene, split(VRC_SPLIT_GATHER_ISOTROPIC, 0.9f));
    EXPECT_EQ(gather.first, camera.first);
    EXPECT_GT(gather.second, 0u);
  }
  {
    auto scene = box_over_floor(0.5f);
    EXPECT_EQ(march_points(*scene, split(VRC_SPLIT_CAMERA, 0.4f)).first, 0u) << "|g| above max_g: path traced";
    const auto isotropic_only = march_points(*scene, split(VRC_SPLIT_GATHER_ISOTROPIC, 0.9f));
    EXPECT_GT(isotropic_only.first, 0u);
    EXPECT_EQ(isotropic_only.second, 0u) << "RGB records cannot serve an anisotropic gather";
    EXPECT_GT(march_points(*scene, split(VRC_SPLIT_GATHER_CACHED, 0.9f)).second, 0u);
  }
}

TEST(HostMedium, HomogeneousIsTheDensityOneCase) {
  auto scene = box_over_floor(0.0f);
  const HostMedium m(*scene, 0);
  EXPECT_TRUE(m.homogeneous());
  EXPECT_EQ(m.grid(), nullptr);
  EXPECT_EQ(m.density(vec3(0.3f, -0.2f, 0.1f)), 1.0f);
  EXPECT_EQ(m.density_max(), 1.0f);
  const std::vector<float> D = m.density_integral(vec3(-1, 0, 0), vec3(1, 0, 0), 1.75f);
  ASSERT_EQ(D.size(), 2u);
  EXPECT_EQ(D[0], 0.0f);
  EXPECT_EQ(D[1], 1.75f);
  EXPECT_EQ(heterogeneous_media(*scene), 0);
}

TEST(HostMedium, GridDensityIntegralMatchesTheGrid) {
  // A density rising linearly along x over [-1, 1] (rho = 1 + x at the voxel centres).
  const int n = 16;
  std::vector<float> values(size_t(n) * n * n);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) values[(size_t(z) * n + y) * n + x] = 1.0f + (-1.0f + (x + 0.5f) * 2.0f / n);
  auto grid = density_grid_from_dense(values.data(), n, n, n, vec3(-1.0f), 2.0f / n, {}, "ramp");
  Scene s;
  s.camera.width = s.camera.height = 4;
  add_grid_medium(s, grid, grid_box(*grid), vec3(1.0f), vec3(0.9f), 0.0f);
  auto scene = std::make_shared<DeviceScene>(shared_device(), s);
  const HostMedium m(*scene, 0);
  ASSERT_FALSE(m.homogeneous());
  EXPECT_EQ(heterogeneous_media(*scene), 1);
  const vec3 x(0.31f, 0.05f, -0.2f);
  EXPECT_EQ(m.density(x), sample_density(*grid, x));
  EXPECT_GE(m.density_max(), m.density(x));
  const vec3 o(-1.0f, 0.05f, 0.0f), d(1.0f, 0.0f, 0.0f);
  const std::vector<float> D = m.density_integral(o, d, 2.0f);
  ASSERT_GT(D.size(), 2u);
  for (size_t i = 1; i < D.size(); ++i) EXPECT_GE(D[i], D[i - 1]);
  // Against a fine midpoint rule of the grid's own density in double (the boundary voxels'
  // half-voxel fringe included): the quadrature at half a voxel agrees to a fraction of a percent.
  double fine = 0.0;
  const int steps = 1 << 14;
  for (int i = 0; i < steps; ++i) fine += double(sample_density(*grid, o + d * (2.0f * (float(i) + 0.5f) / steps)));
  fine *= 2.0 / steps;
  EXPECT_NEAR(D.back(), fine, 2e-3 * fine);
  EXPECT_NEAR(fine, 2.0, 0.05) << "the ramp's integral";
}

TEST(Integrators, RegistryHoldsEveryIntegratorAndItsTable) {
  ASSERT_EQ(integrators().size(), integrator_names().size());
  for (size_t i = 0; i < integrators().size(); ++i) {
    const IntegratorEntry& e = integrators()[i];
    EXPECT_EQ(integrator_names()[i], e.name);
    EXPECT_EQ(option_table(e.name), e.options);
    EXPECT_EQ(&integrator_entry(e.name), &e);
    // "auto" has no integrator of its own: it renders with the others (render/auto_choice.h).
    if (std::string(e.name) == "auto")
      EXPECT_EQ(e.create, nullptr);
    else
      EXPECT_NE(e.create(*shared_device()), nullptr) << e.name;
    EXPECT_NE(std::strstr(e.fewer, "fewer pixels"), nullptr) << e.name;
  }
  EXPECT_TRUE(integrator_entry("rc").plans_components);
  EXPECT_FALSE(integrator_entry("pt").plans_components);
  EXPECT_EQ(find_integrator("vpt"), nullptr);
  EXPECT_EQ(option_table("vpt"), nullptr);
  try {
    integrator_entry("vpt");
    FAIL() << "an unknown integrator must be refused";
  } catch (const Error& e) {
    EXPECT_EQ(e.code, VRC_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(e.what()).find("'vpt' (available: pt, rc, pm, auto)"), std::string::npos) << e.what();
  }
}

TEST(RcOverride, SetsItsFieldsAndOnlyThoseInTheStructAndTheMap) {
  RcOverride ov;
  ov.ms = 0;
  ov.record_samples_ms = 64;
  ov.tolerance = 0.125;
  RcOptions typed;
  ov.apply(typed);
  OptionMap map = default_options("rc");
  ov.apply(map);
  EXPECT_EQ(map.at("ms"), 0.0);
  EXPECT_EQ(map.at("record_samples_ms"), 64.0);
  EXPECT_EQ(map.at("tolerance"), 0.125);
  const RcOptions read = RcOptions::from(map), defaults;
#define VRC_EXPECT_FIELD(type, name, def, lo, hi, doc) EXPECT_EQ(read.name, typed.name) << #name;
  VRC_RC_OPTIONS(VRC_EXPECT_FIELD)
#undef VRC_EXPECT_FIELD
  EXPECT_EQ(typed.ms, 0);
  EXPECT_EQ(typed.record_samples_ms, 64);
  EXPECT_EQ(typed.tolerance, 0.125);
  EXPECT_EQ(typed.ss_surfaces, defaults.ss_surfaces) << "an unset field keeps the renderer's value";
  EXPECT_EQ(typed.spp, defaults.spp);
}

// Each launcher counts the buffers its wait settles on (SceneKernel): the path tracer's count typed
// by hand (1 + 9 of its 10) made its first launch spin out Device::wait's second (a 16x16 pt render
// took 1.0 s instead of 0.006 s) and vrc stopped waiting for the rest of the process.
TEST(KernelLaunch, PathTracerWaitsSettleOnTheBuffersItTouched) {
  ASSERT_FALSE(device_waits_gave_up()) << "a test before this one in the process gave up already";
  auto scene = box_over_floor(0.0f);
  PathTracer pt(scene->device());
  PathTraceParams p;
  p.pt.spp = 2;
  std::vector<float> rgb;
  RenderStats stats;
  pt.trace(*scene, p, nullptr, rgb, stats);
  ASSERT_EQ(rgb.size(), size_t(3 * 4 * 4));
  // A launch that spun out the wait's one-second deadline sets the flag; the render's time is no
  // check of it on a loaded machine (it failed at 1.56 s under a load of 15 with no spin).
  EXPECT_FALSE(device_waits_gave_up()) << "a launch spun out the wait's deadline";
}
