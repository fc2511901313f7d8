// The camera pass of the radiance-cache integrator, on the host (Embree + TBB): jittered primary
// rays, the medium intervals they cross, and march points along them where the in-scattered
// radiance is needed, each with its quadrature weight Tr(eye -> x) sigma_s(x) dt.
#pragma once
#include <cstdint>
#include <vector>
#include "math/vec3.h"

namespace vrc {

class DeviceScene;

struct MarchPoint {
  vec3 position;
  vec3 weight;      // Tr(eye -> x) * sigma_s * dt, per channel
  vec3 direction;   // travel direction of the camera ray
  float depth;      // distance from the camera
  int medium;
  uint32_t pixel;
};

struct CameraPassOptions {
  int spp = 4;                  // camera rays per pixel
  uint32_t seed = 0;
  float steps_per_mfp = 4.0f;   // march steps per mean free path (1 / max sigma_t)
  int min_steps = 16;           // at least this many steps across each medium interval
};

// All march points of all camera rays, in pixel-major, sample, then ray order (deterministic).
std::vector<MarchPoint> camera_pass(const DeviceScene& scene, const CameraPassOptions& options);

}  // namespace vrc
