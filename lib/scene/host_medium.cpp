#include "scene/host_medium.h"

#include <algorithm>
#include <cmath>
#include "scene/density_grid.h"
#include "scene/device_scene.h"
#include "scene/majorant_levels.h"

namespace vrc {

HostMedium::HostMedium(const DeviceScene& scene, int medium)
    : HostMedium(scene.media[size_t(medium)], scene.scene().media[size_t(medium)]) {}

HostMedium::HostMedium(const vrc_medium& device, const Medium& medium)
    : m_(device), grid_(device.kind == VRC_MEDIUM_GRID ? medium.density.get() : nullptr) {}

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

void describe_grid_medium(vrc_medium& d, const DensityGrid& g, const MajorantLevel& level, int grid_at,
                          int majorants_at) {
  d.kind = VRC_MEDIUM_GRID;
  d.grid = grid_at;
  d.majorants = majorants_at;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) d.to_index[r].s[c] = g.world_to_index[size_t(4 * r + c)];
  d.block_origin = {
      {float(level.origin[0]), float(level.origin[1]), float(level.origin[2]), 1.0f / float(level.block)}};
  for (int a = 0; a < 3; ++a) d.block_dims[a] = level.dims[size_t(a)];
  d.block_dims[3] = 0;
  d.background = g.background;
  d.step = 0.5f * g.min_voxel_world;
  d.density_max = g.max_value;
}

}  // namespace vrc
