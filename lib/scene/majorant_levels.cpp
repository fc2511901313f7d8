#include "scene/majorant_levels.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace vrc {
namespace {

// A tentative collision (a trilinear NanoVDB lookup, a logarithm, a random number) costs about
// four block steps of the kernels' DDA (a few comparisons and one majorant read).
constexpr double kCollisionCost = 4.0;
// A ray in a random direction crosses (|dx| + |dy| + |dz|) / B block faces per unit of length in
// voxels: 3/2 / B on average over the sphere.
constexpr double kFacesPerBlockLength = 1.5;
// Majorants this many times the mean density draw that many collisions per real one: slow enough
// to say so ...
constexpr double kWarnMajorantRatio = 4.0;
// ... and a ray across the grid draws at least this many tentative collisions.
constexpr double kWarnCollisions = 8.0;

}  // namespace

double MajorantLevel::covered(size_t b) const {
  const int index[3] = {int(b % size_t(dims[0])), int(b / size_t(dims[0]) % size_t(dims[1])),
                        int(b / (size_t(dims[0]) * size_t(dims[1])))};
  double voxels = 1.0;
  for (int a = 0; a < 3; ++a) voxels *= double(std::max(std::min(block, span[a] - index[a] * block), 0));
  return voxels;
}

double MajorantLevel::mean_max() const {
  double sum = 0.0, volume = 0.0;
  for (size_t b = 0; b < max.size(); ++b) {
    const double w = covered(b);
    sum += w * double(max[b]);
    volume += w;
  }
  return volume > 0.0 ? sum / volume : 0.0;
}

void add_coarser_majorant_levels(std::vector<MajorantLevel>& levels, int coarsest_block) {
  for (;;) {
    const MajorantLevel& fine = levels.back();
    if (fine.block >= coarsest_block || (fine.dims[0] == 1 && fine.dims[1] == 1 && fine.dims[2] == 1)) return;
    MajorantLevel coarse;
    coarse.block = 2 * fine.block;
    coarse.origin = fine.origin;
    coarse.span = fine.span;
    for (int a = 0; a < 3; ++a) coarse.dims[a] = (fine.dims[a] + 1) / 2;
    coarse.max.assign(size_t(coarse.dims[0]) * coarse.dims[1] * coarse.dims[2], 0.0f);
    coarse.mean.assign(coarse.max.size(), 0.0f);
    std::vector<double> mass(coarse.max.size(), 0.0);
    for (int z = 0; z < fine.dims[2]; ++z)
      for (int y = 0; y < fine.dims[1]; ++y)
        for (int x = 0; x < fine.dims[0]; ++x) {
          const size_t child = size_t(x) + size_t(fine.dims[0]) * (size_t(y) + size_t(fine.dims[1]) * z);
          const size_t parent = size_t(x / 2) + size_t(coarse.dims[0]) * (size_t(y / 2) + size_t(coarse.dims[1]) * (z / 2));
          coarse.max[parent] = std::max(coarse.max[parent], fine.max[child]);
          mass[parent] += fine.covered(child) * double(fine.mean[child]);
        }
    for (size_t b = 0; b < coarse.max.size(); ++b) coarse.mean[b] = float(mass[b] / std::max(coarse.covered(b), 1.0));
    levels.push_back(std::move(coarse));
  }
}

size_t choose_majorant_level(const std::vector<MajorantLevel>& levels, float sigma_t_max, float voxel_world) {
  size_t best = 0;
  double best_cost = 0.0;
  for (size_t i = 0; i < levels.size(); ++i) {
    const double steps = kFacesPerBlockLength / (double(levels[i].block) * double(voxel_world));
    const double cost = steps + kCollisionCost * double(sigma_t_max) * levels[i].mean_max();
    if (i == 0 || cost < best_cost) {
      best = i;
      best_cost = cost;
    }
  }
  return best;
}

std::string majorant_warning(const MajorantLevel& level, float sigma_t_max, float voxel_world, float max_density,
                             const std::string& label) {
  const double block_length = double(level.block) * double(voxel_world);
  double tentative = 0.0, real = 0.0, volume = 0.0;  // per block crossed, weighted by the span's share
  for (size_t b = 0; b < level.max.size(); ++b) {
    const double w = level.covered(b) / (double(level.block) * level.block * level.block);
    volume += w;
    const double tau = double(sigma_t_max) * double(level.mean[b]) * block_length;
    const double hit = -std::expm1(-tau);  // a real collision in the block
    // (max / mean) * hit, written so that a block of zero mean density still counts its draws.
    tentative += w * double(sigma_t_max) * double(level.max[b]) * block_length * (tau > 1e-6 ? hit / tau : 1.0);
    real += w * hit;
  }
  const double ratio = tentative / std::max(real, 1e-30);
  // Worth a word only where rays draw many collisions: a ray crosses about the widest extent's
  // count of blocks.
  const double crossed = double(std::max({level.dims[0], level.dims[1], level.dims[2]}));
  const double collisions = tentative / std::max(volume, 1e-30) * crossed;
  if (!(ratio >= kWarnMajorantRatio) || !(collisions >= kWarnCollisions)) return "";
  char text[320];
  std::snprintf(text, sizeof text,
                "%s: voxels far denser than their neighbours (peak %.3g): tracking draws about %.0f tentative "
                "collisions per real one in the best majorant blocks (%d voxels), so it is that much slower; "
                "smooth or clamp the density if that is not meant",
                label.c_str(), double(max_density), ratio, level.block);
  return text;
}

}  // namespace vrc
