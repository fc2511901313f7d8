#include "scene/host_medium.h"

#include <algorithm>
#include <cmath>
#include "scene/density_grid.h"
#include "scene/device_scene.h"

namespace vrc {

HostMedium::HostMedium(const DeviceScene& scene, int medium)
    : m_(scene.media[size_t(medium)]),
      grid_(m_.kind == VRC_MEDIUM_GRID ? scene.scene().media[size_t(medium)].density.get() : nullptr) {}

float HostMedium::density(const vec3& x) const { return grid_ ? sample_density(*grid_, x) : 1.0f; }

float HostMedium::density_max() const { return grid_ ? m_.density_max : 1.0f; }

std::vector<float> HostMedium::density_integral(const vec3& o, const vec3& d, float t) const {
  if (!grid_) return {0.0f, t};
  const DensityGrid& g = *grid_;
  const int n = std::clamp(int(std::ceil(t / (0.5f * g.min_voxel_world))), 1, 1 << 16);
  const float h = t / float(n);
  std::vector<float> D(size_t(n) + 1, 0.0f);
  for (int i = 0; i < n; ++i) D[size_t(i) + 1] = D[size_t(i)] + sample_density(g, o + d * ((float(i) + 0.5f) * h)) * h;
  return D;
}

int heterogeneous_media(const DeviceScene& scene) {
  int n = 0;
  for (size_t m = 0; m < scene.media.size(); ++m) n += HostMedium(scene, int(m)).homogeneous() ? 0 : 1;
  return n;
}

}  // namespace vrc
