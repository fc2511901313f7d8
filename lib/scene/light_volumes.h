// Light transmittance volumes: for each grid medium and each point-like or directional light, the
// density integral D(p) from the nodes p of a lattice over the medium's box toward the light
// (kernels/shared/types.h, vrc_light_volume). A connection to the light then crosses the medium
// with the transmittance exp(-sigma_t (D(a) - D(b))) between its entry a and exit b, read in O(1)
// and without noise, instead of ratio tracking through the grid: the radiance cache's direct light
// under smoke and its records' walks read it (use_light_volumes); pt never does (it stays the
// unbiased reference). The ratio needs no boundary: the part of the light's ray beyond b cancels.
//
// The lattice has kLightVolumeNodesPerVoxel nodes per voxel of the grid over the medium's box (the
// box of its boundary), at most kMaxLightVolumeNodes per axis and never fewer than one per voxel:
// a medium more voxels across gets no volume (its connections keep ratio tracking: the lattice is
// built on the host at commit, and a coarser one blurs the grid's shadows), nor do the lights
// beyond the kMaxLightVolumeLights brightest. D is integrated by the midpoint rule at half a voxel through the density the kernels
// read. Trilinear between nodes: a bias of the order of the density's own trilinear
// reconstruction, measured in docs/rc.md.
#pragma once
#include <cstdint>
#include <vector>
#include "scene/scene.h"
#include "shared/types.h"

namespace vrc {

constexpr int kMaxLightVolumeNodes = 96;
constexpr float kLightVolumeNodesPerVoxel = 2.0f;  // 1: |Tr error| p95 0.03, max 0.11 on a cloud's edge
constexpr int kMaxLightVolumeLights = 8;

// Appends the table and the volumes to `grids` (32-byte aligned) and sets info.light_volumes (-1
// when no grid medium has a point-like or directional light to face). boundary_lo/hi: each medium's
// box, world space.
void append_light_volumes(const Scene& scene, const std::vector<vrc_medium>& media, const std::vector<vrc_light>& lights,
                          const std::vector<vec3>& boundary_lo, const std::vector<vec3>& boundary_hi,
                          std::vector<uint8_t>& grids, vrc_scene_info& info);

// The host's read of a volume (the kernels' vrc_light_volume_depth, for tests): the density integral
// toward its light from x, trilinear between the nodes; `at`: the volume's offset in `grids`.
float light_volume_depth(const std::vector<uint8_t>& grids, int at, const vec3& x);
// The offset of light `light`'s volume in medium `medium`, or -1.
int light_volume_of(const std::vector<uint8_t>& grids, const vrc_scene_info& info, int light, int medium);

}  // namespace vrc
