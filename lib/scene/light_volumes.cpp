#include "scene/light_volumes.h"

#include <tbb/parallel_for.h>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include "core/error.h"
#include "scene/density_grid.h"
#include "scene/host_medium.h"

namespace vrc {
namespace {

vec3 v3(const cl_float4& v) { return vec3(v.s[0], v.s[1], v.s[2]); }

// Where the ray p + t d (d unit) leaves the box [lo, hi] that holds p.
float exit_distance(const vec3& p, const vec3& d, const vec3& lo, const vec3& hi) {
  float t = std::numeric_limits<float>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (d[a] > 0.0f) t = std::min(t, (hi[a] - p[a]) / d[a]);
    else if (d[a] < 0.0f) t = std::min(t, (lo[a] - p[a]) / d[a]);
  }
  return std::max(t, 0.0f);
}

// The density integral from p along unit d over [0, t], the midpoint rule at step h.
float density_integral(const DensityGrid& g, const vec3& p, const vec3& d, float t, float h) {
  const int n = std::clamp(int(std::ceil(t / h)), 1, 1 << 16);
  const float step = t / float(n);
  double sum = 0.0;
  for (int i = 0; i < n; ++i) sum += sample_density(g, p + d * ((float(i) + 0.5f) * step));
  return float(sum * step);
}

}  // namespace

void append_light_volumes(const Scene& scene, const std::vector<vrc_medium>& media, const std::vector<vrc_light>& lights,
                          const std::vector<vec3>& boundary_lo, const std::vector<vec3>& boundary_hi,
                          std::vector<uint8_t>& grids, vrc_scene_info& info) {
  info.light_volumes = -1;
  info.use_light_volumes = 0;
  const size_t M = media.size(), L = lights.size();
  auto faced = [](const vrc_light& l) { return l.type != VRC_LIGHT_AREA && l.type != VRC_LIGHT_CONSTANT; };
  auto grid_of = [&](size_t m) { return HostMedium(media[m], scene.media[m]).grid(); };
  bool any = false;
  for (size_t m = 0; m < M; ++m)
    for (size_t l = 0; l < L; ++l) any |= grid_of(m) && faced(lights[l]);
  if (!any) return;
  auto align = [&](size_t bytes) {
    const size_t at = (grids.size() + 31) / 32 * 32;
    if (at + bytes > size_t(std::numeric_limits<int>::max()))
      fail(VRC_ERROR_OUT_OF_MEMORY, "the scene's density grids and light volumes exceed 2 GiB");
    grids.resize(at + bytes, 0);
    return at;
  };
  const size_t table_at = align(sizeof(int) * M * L);
  std::vector<int> table(L * M, -1);  // [light][medium]
  // The brightest kMaxLightVolumeLights lights get volumes (each costs a lattice's integrals at
  // commit); the others keep ratio tracking.
  std::vector<size_t> order;
  for (size_t l = 0; l < L; ++l)
    if (faced(lights[l])) order.push_back(l);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return lights[a].pmf > lights[b].pmf; });
  if (order.size() > size_t(kMaxLightVolumeLights)) order.resize(size_t(kMaxLightVolumeLights));
  for (size_t m = 0; m < M; ++m) {
    const DensityGrid* grid = grid_of(m);
    if (!grid) continue;
    const DensityGrid& g = *grid;
    const vec3 lo = boundary_lo[m], hi = boundary_hi[m], extent = hi - lo;
    int dims[3];
    vec3 inv_cell;
    bool fits = true;
    for (int a = 0; a < 3; ++a) {
      const float voxels = std::ceil(extent[a] / g.min_voxel_world);
      fits &= voxels + 1.0f <= float(kMaxLightVolumeNodes);
      dims[a] = std::clamp(int(kLightVolumeNodesPerVoxel * voxels) + 1, 2, kMaxLightVolumeNodes);
      inv_cell[a] = extent[a] > 0.0f ? float(dims[a] - 1) / extent[a] : 0.0f;
    }
    // A lattice coarser than the voxels blurs the shadows the grid casts (a 256^3 smoke through a
    // 64^3 lattice: rc at 0.87 of pt): such a grid keeps ratio tracking.
    if (!fits) continue;
    const size_t nodes = size_t(dims[0]) * dims[1] * dims[2];
    for (size_t l : order) {
      const vrc_light& light = lights[l];
      const size_t at = align(sizeof(vrc_light_volume) + nodes * sizeof(float));
      vrc_light_volume head{};
      for (int a = 0; a < 3; ++a) {
        head.lo.s[a] = lo[a];
        head.inv_cell.s[a] = inv_cell[a];
        head.dims[a] = dims[a];
      }
      std::memcpy(grids.data() + at, &head, sizeof(head));
      float* D = reinterpret_cast<float*>(grids.data() + at + sizeof(head));
      const bool directional = light.type == VRC_LIGHT_DIRECTIONAL;
      const vec3 y = v3(light.position), toward_sun = -normalize(v3(light.direction));
      const float h = 0.5f * g.min_voxel_world;
      tbb::parallel_for(size_t(0), nodes, [&](size_t k) {
        const int i = int(k % dims[0]), j = int((k / dims[0]) % dims[1]), z = int(k / (size_t(dims[0]) * dims[1]));
        vec3 p;
        for (int a = 0; a < 3; ++a) {
          const int idx = a == 0 ? i : (a == 1 ? j : z);
          p[a] = inv_cell[a] > 0.0f ? lo[a] + float(idx) / inv_cell[a] : lo[a];
        }
        vec3 d = toward_sun;
        float t = exit_distance(p, d, lo, hi);
        if (!directional) {
          const vec3 v = y - p;
          const float r = length(v);
          d = r > 0.0f ? v / r : vec3(0, 1, 0);
          t = r > 0.0f ? std::min(r, exit_distance(p, d, lo, hi)) : 0.0f;
        }
        D[k] = t > 0.0f ? density_integral(g, p, d, t, h) : 0.0f;
      });
      table[l * M + m] = int(at);
    }
  }
  std::memcpy(grids.data() + table_at, table.data(), sizeof(int) * table.size());
  info.light_volumes = int(table_at);
}

float light_volume_depth(const std::vector<uint8_t>& grids, int at, const vec3& x) {
  vrc_light_volume v;
  std::memcpy(&v, grids.data() + at, sizeof(v));
  const float* D = reinterpret_cast<const float*>(grids.data() + at + sizeof(v));
  const int n[3] = {v.dims[0], v.dims[1], v.dims[2]};
  int i[3];
  float w[3];
  for (int a = 0; a < 3; ++a) {
    const float p = std::clamp((x[a] - v.lo.s[a]) * v.inv_cell.s[a], 0.0f, float(n[a] - 1));
    i[a] = std::min(int(p), n[a] - 2);
    w[a] = p - float(i[a]);
  }
  float sum = 0.0f;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = c >> 2;
    const float wt = (dx ? w[0] : 1 - w[0]) * (dy ? w[1] : 1 - w[1]) * (dz ? w[2] : 1 - w[2]);
    sum += wt * D[size_t(i[0] + dx) + size_t(n[0]) * (size_t(i[1] + dy) + size_t(n[1]) * size_t(i[2] + dz))];
  }
  return sum;
}

int light_volume_of(const std::vector<uint8_t>& grids, const vrc_scene_info& info, int light, int medium) {
  if (info.light_volumes < 0) return -1;
  int at;
  std::memcpy(&at, grids.data() + info.light_volumes + sizeof(int) * (size_t(light) * info.medium_count + medium),
              sizeof(int));
  return at;
}

}  // namespace vrc
