#include "scene/scene_edit.h"

#include <string>
#include "core/error.h"
#include "scene/checks.h"

namespace vrc {

size_t add_light(Scene& scene, Light light) {
  using namespace scene_detail;
  const std::string label = item_label("lights", scene.lights.size(), "");
  if (light.type != LightType::Point) {
    require(all_finite(light.direction), label + ": direction = " + fmt(light.direction) + " must be finite");
    require(length(dvec3(light.direction)) > 0.0, label + ": direction = " + fmt(light.direction) + " must be non-zero");
    light.direction = vec3(normalize(dvec3(light.direction)));
  }
  check_light(light, label);
  scene.lights.push_back(light);
  return scene.lights.size() - 1;
}

size_t add_medium(Scene& scene, Medium medium, Mesh boundary) {
  using namespace scene_detail;
  const size_t index = scene.media.size();
  if (medium.name.empty()) medium.name = "medium " + std::to_string(index);
  const std::string label = item_label("media", index, medium.name);
  check_medium(medium, label);
  check_closed_boundary(boundary, label + " boundary");
  boundary.name = medium.name;
  boundary.material = -1;
  boundary.medium = static_cast<int>(index);
  medium.boundary = static_cast<int>(scene.meshes.size());
  scene.media.reserve(index + 1);
  scene.meshes.reserve(scene.meshes.size() + 1);
  // Nothing below throws: the scene gets both or neither.
  scene.meshes.push_back(std::move(boundary));
  scene.media.push_back(std::move(medium));
  return index;
}

}  // namespace vrc
