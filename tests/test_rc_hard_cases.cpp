// The radiance cache on scenes of the kinds that broke it (issue "rc must pay"), each written from
// scratch and checked against the path tracer on the same scene: light that fog scatters onto a
// floor outside it, a point light above fog over a floor, a dense high-albedo block, and how the
// record count grows with the resolution.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>
#include <nlohmann/json.hpp>
#include "device/device.h"
#include "render/renderer.h"
#include "scene/device_scene.h"
#include "scene/scene.h"
#include "render_image.h"
#include "scene_builders.h"

using namespace vrc;

namespace {

using test::Image;
using test::render;
using test::scene_from;

// A spot light shines into a fog box standing on a larger floor; a sphere in the beam. The floor
// around the box is lit by the spot only through the fog.
const char* kFogBoxOnFloor = R"({
  "camera": {"origin": [0, 2.5, 6], "target": [0, 0.5, 0], "fov": 45, "width": 64, "height": 64},
  "shapes": [
    {"type": "rectangle", "name": "floor", "center": [0, 0, 0], "u": [4, 0, 0], "v": [0, 0, -4], "albedo": 0.7},
    {"type": "sphere", "name": "occluder", "center": [0.1, 1.0, 0], "radius": 0.25, "albedo": 0.5}
  ],
  "media": [{"name": "fog", "sigma_t": 0.4, "albedo": 0.7, "g": 0.0,
             "shape": {"type": "box", "min": [-1, 0.0, -1], "max": [1, 1.6, 1]}}],
  "lights": [{"type": "spot", "position": [0, 3, 0], "target": [0, 0, 0], "intensity": 40,
              "cutoff_angle": 30, "beam_width": 20}]
})";

// A point light above a fog box that hovers 1 cm over a floor.
const char* kLightAboveFogOverFloor = R"({
  "camera": {"origin": [0, 1, 4], "target": [0, 0.5, 0], "fov": 40, "width": 64, "height": 64},
  "shapes": [{"type": "rectangle", "name": "floor", "center": [0, 0, 0], "u": [2, 0, 0], "v": [0, 0, -2], "albedo": 0.6}],
  "media": [{"name": "fog", "sigma_t": 0.5, "albedo": 0.9, "g": 0.0,
             "shape": {"type": "box", "min": [-1, 0.01, -1], "max": [1, 1.5, 1]}}],
  "lights": [{"type": "point", "position": [0, 2.3, 0], "intensity": 4}]
})";

// A dense, high-albedo block on a floor, lit by a point light outside it.
const char* kDenseBlock = R"({
  "camera": {"origin": [0, 1.5, 4], "target": [0, 0.5, 0], "fov": 40, "width": 64, "height": 64},
  "shapes": [{"type": "rectangle", "name": "floor", "center": [0, 0, 0], "u": [3, 0, 0], "v": [0, 0, -3], "albedo": 0.5}],
  "media": [{"name": "block", "sigma_t": 10, "albedo": 0.99, "g": 0.0,
             "shape": {"type": "box", "min": [-0.5, 0.0, -0.5], "max": [0.5, 1, 0.5]}}],
  "lights": [{"type": "point", "position": [1.5, 2.0, 1.5], "intensity": 20}]
})";

}  // namespace

TEST(RcHardCases, FogScattersLightOntoTheFloorOutsideIt) {
  auto scene = scene_from(kFogBoxOnFloor, 48);
  Image pt = render(scene, "pt", {{"spp", 4096}, {"seed", 3}});
  Image rc = render(scene, "rc", {{"spp", 8}, {"seed", 3}});
  EXPECT_NEAR(rc.mean() / pt.mean(), 1.0, 0.015);
  // The floor in front of the box (the bottom rows) sees the spot only through the fog; the cache
  // used to leave that light out (2 % of pt's value).
  const double floor_ratio = rc.mean(40, 48) / pt.mean(40, 48);
  EXPECT_NEAR(floor_ratio, 1.0, 0.05) << "floor outside the fog";
  // No seam: across the bottom edge of the box's front face (fog above, floor below), rc follows
  // pt band by band (4 rows each) through the middle columns. Both images' own noise in a band of
  // the dim floor is 2-3 % (measured: pt at 1024 against 4096 spp, rc at 8 spp with other seeds).
  for (int row = 24; row < 44; row += 4) {
    const double a = rc.mean(row, row + 4, 16, 32), b = pt.mean(row, row + 4, 16, 32);
    EXPECT_NEAR(a / b, 1.0, 0.06) << "rows " << row << "-" << row + 3;
  }
}

TEST(RcHardCases, PointLightAboveFogOverAFloor) {
  auto scene = scene_from(kLightAboveFogOverFloor, 32);
  Image pt = render(scene, "pt", {{"spp", 2048}, {"seed", 5}});
  Image rc = render(scene, "rc", {{"spp", 8}, {"seed", 5}});
  EXPECT_NEAR(rc.mean() / pt.mean(), 1.0, 0.015);
}

TEST(RcHardCases, DenseHighAlbedoBlock) {
  auto scene = scene_from(kDenseBlock, 32);
  Image pt = render(scene, "pt", {{"spp", 1024}, {"seed", 7}});
  Image rc = render(scene, "rc", {{"spp", 4}, {"seed", 7}});
  EXPECT_NEAR(rc.mean() / pt.mean(), 1.0, 0.015);
  // The block's faces (the middle of the image) carry the multiple scattering; there the records'
  // own noise (256 walks each, a few hundred records) shows: +-1.5 % between seeds.
  EXPECT_NEAR(rc.mean(8, 24, 8, 24) / pt.mean(8, 24, 8, 24), 1.0, 0.03);
}

TEST(RcHardCases, NearlyForwardScatteringFogIsPathTracedNotCached) {
  // g = 0.999999: the in-scattered light images what lies behind each point through a lobe of
  // ~1e-3 rad, which no world-space record resolves (cached: 0.70 of pt, 0.84 at a fifth of the
  // radii). Media with |g| > cache_max_g are path traced in the surface term instead; and the phase
  // function no longer cancels to nothing in float32 at its peak (shared/phase.h).
  Scene s;
  load_scene_file(s, std::string(VRC_SOURCE_DIR) + "/tests/scenes/fog_point.json");
  s.media[0].g = 0.999999f;
  s.camera.width = s.camera.height = 32;
  auto scene = std::make_shared<DeviceScene>(test::shared_device(), s);
  Image pt = render(scene, "pt", {{"spp", 1024}, {"seed", 2}});
  Image rc = render(scene, "rc", {{"spp", 2}, {"seed", 2}});
  EXPECT_NEAR(rc.mean() / pt.mean(), 1.0, 0.015);
}

TEST(RcHardCases, ALightBoxedInByOpaqueWallsLightsNothing) {
  // An opaque box around a point light inside fog: no light can reach the fog or the camera.
  Scene s;
  load_scene_file(s, std::string(VRC_SOURCE_DIR) + "/tests/scenes/boxed_light.json");
  s.camera.width = s.camera.height = 32;
  auto scene = std::make_shared<DeviceScene>(test::shared_device(), s);
  Image rc = render(scene, "rc", {{"spp", 2}, {"seed", 1}});
  for (float v : rc.rgb) ASSERT_EQ(v, 0.0f);
}

TEST(RcHardCases, RecordsGrowSlowerThanThePixels) {
  // World-space radii: 16x the pixels (128^2 to 512^2) may at most double the records of any
  // component (pixel limits bind only as limits).
  for (const char* json : {kFogBoxOnFloor, kDenseBlock}) {
    Image small = render(scene_from(json, 128), "rc", {{"spp", 1}});
    Image large = render(scene_from(json, 512), "rc", {{"spp", 1}});
    for (const auto& [name, count] : small.stats["cache"]["records"].items()) {
      const double n_small = count.get<double>(), n_large = large.stats["cache"]["records"][name].get<double>();
      EXPECT_LE(n_large, 2.0 * n_small + 16) << name << ": " << n_small << " records at 128^2, " << n_large << " at 512^2";
      // Multiple scattering is the smoothest component: at most 1 % of the pixels.
      if (name == "ms") { EXPECT_LE(n_large, 0.01 * 512 * 512) << "ms records at 512^2"; }
    }
  }
}
