// Rendering a scene in a test: a scene from JSON text at a given size, and one render by integrator
// name with options by name (ints and floats set by the option's type), with its stats.
#pragma once
#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>
#include <nlohmann/json.hpp>
#include "render/renderer.h"
#include "scene/device_scene.h"
#include "scene/scene.h"
#include "scene_builders.h"

namespace vrc::test {

inline std::shared_ptr<DeviceScene> scene_from(const std::string& json, int size) {
  Scene s;
  load_scene_json(s, json, ".");
  s.camera.width = s.camera.height = size;
  return std::make_shared<DeviceScene>(shared_device(), s);
}

// A scene of tests/scenes (e.g. "fog_point") at size x size pixels.
inline std::shared_ptr<DeviceScene> test_scene(const std::string& name, int size) {
  Scene s;
  load_scene_file(s, std::string(VRC_SOURCE_DIR) + "/tests/scenes/" + name + ".json");
  s.camera.width = s.camera.height = size;
  return std::make_shared<DeviceScene>(shared_device(), s);
}

struct Image {
  std::vector<float> rgb;
  nlohmann::json stats;
  int size;
  // Mean over channels of rows [r0, r1) and columns [c0, c1) (square images).
  double mean(int r0 = 0, int r1 = -1, int c0 = 0, int c1 = -1) const {
    if (r1 < 0) r1 = size;
    if (c1 < 0) c1 = size;
    double sum = 0;
    for (int r = r0; r < r1; ++r)
      for (int c = c0; c < c1; ++c)
        for (int k = 0; k < 3; ++k) sum += rgb[3 * (size_t(r) * size + c) + k];
    return sum / (3.0 * (r1 - r0) * (c1 - c0));
  }
};

inline Image render(const std::shared_ptr<DeviceScene>& scene, const std::string& integrator,
                    const std::map<std::string, double>& options) {
  Renderer r(shared_device(), integrator);
  for (const auto& [k, v] : options) {
    if (r.is_int_option(k)) r.set_int(k, int(v));
    else r.set_float(k, float(v));
  }
  r.set_scene(scene);
  r.render();
  return {r.framebuffer(), nlohmann::json::parse(r.stats_json()), scene->info().width};
}

// pt's render of `scene` in two independent halves (spp / 2 samples each, seeds seed and seed + 1):
// their average is the image and their difference its noise, var(average) = relMSE(h0, h1) / 4.
inline std::array<std::vector<float>, 2> pt_halves(const std::shared_ptr<Device>& device,
                                                   const std::shared_ptr<DeviceScene>& scene, int spp, int seed) {
  std::array<std::vector<float>, 2> half;
  for (int k = 0; k < 2; ++k) {
    Renderer r(device, "pt");
    r.set_int("spp", spp / 2);
    r.set_int("seed", seed + k);
    r.set_scene(scene);
    r.render();
    half[k] = r.framebuffer();
  }
  return half;
}

}  // namespace vrc::test
