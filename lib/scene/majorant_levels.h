// The majorants a density grid is tracked against, at several block sizes, and the choice of one
// for a medium.
//
// Delta and ratio tracking draw tentative collisions at the rate sigma_t * majorant of the block a
// ray is in; collisions above the true density are wasted (null) work, block boundaries cost a
// step each. Large blocks make few steps but let one dense voxel raise the rate over a wide
// region (a 16^3 blob with one voxel at 1e4 tracked 60x slower in 8-voxel blocks); small blocks
// confine it but step often. Which is cheaper depends on sigma_t, which the grid does not know
// (one grid file can serve media of any extinction), so the grid keeps a pyramid of levels and
// each medium picks the one of least expected cost per unit ray length.
#pragma once
#include <array>
#include <string>
#include <vector>

namespace vrc {

// Block (x, y, z) covers index positions origin + B * [x, x + 1) per axis; positions outside every
// block read only the background. Its value is the largest density any trilinear sample inside
// it can read.
struct MajorantLevel {
  int block = 8;  // B, voxels per block edge
  std::array<int, 3> origin{};
  std::array<int, 3> dims{};
  std::array<int, 3> span{};  // voxels per axis from origin that the finest level's blocks cover
  std::vector<float> max;     // x fastest
  std::vector<float> mean;    // each block's mean density over its voxels within the span
  // The voxels of block b within the span: coarser blocks at the far edge reach past it (into
  // background only) and must not weigh as whole blocks when levels are compared.
  double covered(size_t b) const;
  double mean_max() const;  // over the span
};

// Appends to `levels` (one level, the finest, on entry) coarser levels with twice the block edge
// each, by taking the maximum over 2^3 children (exact: a parent covers its children's samples),
// until a level is one block or its blocks reach `coarsest_block` voxels.
void add_coarser_majorant_levels(std::vector<MajorantLevel>& levels, int coarsest_block);

// The level a medium of extinction sigma_t_max (per unit density) should be tracked against, its
// index into `levels`: the least of (block steps + weighted collisions) per unit world length for
// rays in random directions, with `voxel_world` the world length of a voxel edge.
size_t choose_majorant_level(const std::vector<MajorantLevel>& levels, float sigma_t_max, float voxel_world);

// A warning line when tracking `level` draws many more tentative collisions than real ones (voxels
// far denser than their neighbours everywhere: the blocks' maxima far above their means), or ""
// when it does not. A ray crossing block b (optical depth tau = sigma * mean_b * B * voxel) meets a
// real collision with probability 1 - exp(-tau), after max_b / mean_b tentative ones each: a lone
// thick spike costs the few rays that reach it a few collisions, not its optical depth, and is
// not worth a word. `label` names the medium and grid.
std::string majorant_warning(const MajorantLevel& level, float sigma_t_max, float voxel_world, float max_density,
                             const std::string& label);

}  // namespace vrc
