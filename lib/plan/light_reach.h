// Which lights can reach what the camera sees: light enters the picture only through free space
// connected to the camera (surfaces are opaque, diffuse and reflect on the side light arrives at;
// medium boundaries are index-matched). So from each light, random diffuse walks bounce through
// the scene with host rays (Embree, surfaces only), and every vertex is tested for an unoccluded
// segment to the camera. A light none of whose vertices sees the camera, and none of whose walks
// leaves the scene, is shut in an enclosure the camera is not in (a light boxed in by opaque walls):
// it contributes nothing to the image.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace vrc {

class DeviceScene;

struct LightReach {
  std::string label;     // "point", "spot", "area 'mesh name'", ...
  int scene_light = -1;  // index into Scene::lights, or -1
  int mesh = -1;         // index into Scene::meshes for an emissive mesh, or -1
  bool tested = true;    // false for directional lights (they arrive from outside the scene)
  int vertices = 0;      // walk vertices (the light's own point included)
  int seen = 0;          // vertices with an unoccluded segment to the camera
  int escaped = 0;       // walks that left the scene
  bool reaches() const { return !tested || seen > 0 || escaped > 0; }
};

// Every light of the scene in plan order: Scene::lights, then the emissive meshes in mesh order.
// `walks` walks per light of at most `bounces` diffuse reflections each; deterministic in `seed`.
std::vector<LightReach> light_reach(const DeviceScene& scene, int walks, int bounces, uint32_t seed);

}  // namespace vrc
