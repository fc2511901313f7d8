#include "render/renderer.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include "api/error.h"
#include "device/device.h"
#include "render/path_tracer.h"
#include "scene/device_scene.h"

namespace vrc {

Renderer::Renderer(std::shared_ptr<Device> device, const std::string& integrator)
    : device_(std::move(device)), integrator_name_(integrator) {
  require(device_ != nullptr, "renderer needs a device");
  if (integrator == "pt") {
    integrator_ = std::make_unique<PathTracer>(*device_);
  } else {
    fail(VRC_ERROR_INVALID_ARGUMENT, "unknown integrator '" + integrator + "' (available: pt)");
  }
  // name -> {is_int, default, min, max}; documented in docs/c-api.md.
  options_ = {
      {"spp", {true, 16, 1, 1 << 24}},
      {"seed", {true, 0, -2147483648.0, 2147483647.0}},
      {"max_scatter", {true, -1, -1, 1 << 20}},
      {"max_depth", {true, 1024, 1, 1 << 20}},
      {"rr_depth", {true, 5, 1, 1 << 20}},
  };
}

void Renderer::set_int(const std::string& name, int value) {
  auto it = options_.find(name);
  require(it != options_.end(), "unknown renderer option '" + name + "' for integrator '" + integrator_name_ + "'");
  Option& o = it->second;
  require(o.is_int, "renderer option '" + name + "' is a float: use vrcSetRenderer1f");
  require(value >= o.min && value <= o.max, "renderer option '" + name + "' = " + std::to_string(value) +
                                                " is out of range [" + std::to_string((long long)o.min) + ", " +
                                                std::to_string((long long)o.max) + "]");
  o.value = value;
}

void Renderer::set_float(const std::string& name, float value) {
  auto it = options_.find(name);
  require(it != options_.end(), "unknown renderer option '" + name + "' for integrator '" + integrator_name_ + "'");
  Option& o = it->second;
  require(!o.is_int, "renderer option '" + name + "' is an integer: use vrcSetRenderer1i");
  require(std::isfinite(value) && value >= o.min && value <= o.max,
          "renderer option '" + name + "' = " + std::to_string(value) + " is out of range");
  o.value = value;
}

int Renderer::get_int(const std::string& name) const {
  auto it = options_.find(name);
  require(it != options_.end() && it->second.is_int, "unknown integer renderer option '" + name + "'");
  return int(it->second.value);
}

float Renderer::get_float(const std::string& name) const {
  auto it = options_.find(name);
  require(it != options_.end() && !it->second.is_int, "unknown float renderer option '" + name + "'");
  return float(it->second.value);
}

void Renderer::set_scene(std::shared_ptr<const DeviceScene> scene) {
  require(scene != nullptr, "renderer needs a committed scene");
  require(&scene->device() == device_.get(), "the scene was committed on another device", VRC_ERROR_INVALID_OPERATION);
  scene_ = std::move(scene);
}

void Renderer::render() {
  require(scene_ != nullptr, "no scene set on the renderer (vrcSetRendererScene)", VRC_ERROR_INVALID_OPERATION);
  std::map<std::string, double> values;
  for (const auto& [name, o] : options_) values[name] = o.value;
  std::vector<float> rgb;
  RenderStats stats;
  integrator_->render(*scene_, values, progress_, rgb, stats);
  rgb_.swap(rgb);
  width_ = scene_->info().width;
  height_ = scene_->info().height;
  nlohmann::json j;
  j["integrator"] = integrator_name_;
  j["width"] = width_;
  j["height"] = height_;
  j["spp"] = int(values["spp"]);
  j["seed"] = int(values["seed"]);
  j["max_scatter"] = int(values["max_scatter"]);
  j["max_depth"] = int(values["max_depth"]);
  j["time_s"] = stats.time_s;
  j["samples"] = stats.samples;
  j["samples_per_second"] = stats.samples_per_second;
  j["invalid_samples"] = stats.invalid_samples;
  j["device"] = device_->name();
  j["device_type"] = device_->type();
  j["platform"] = device_->platform();
  stats_json_ = j.dump();
}

}  // namespace vrc
