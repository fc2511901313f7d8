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
#include "device/device.h"
#include "io/image_io.h"
#include "reference/image_metrics.h"
#include "render/renderer.h"
#include "scene/device_scene.h"
#include "scene/scene.h"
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
