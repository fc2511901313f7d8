// The light hierarchy (docs/light-hierarchy.md): a binary BVH over the finite lights, each node with
// the lights' box, total power and emission cone (shared/types.h vrc_light_node), built on the host
// at commit and walked by the kernels (device/light_choice.h) to choose a light in proportion to an
// importance for the shading point or camera segment (shared/light_bounds.h).
#pragma once
#include <vector>
#include "math/vec3.h"
#include "shared/types.h"

namespace vrc {

// Builds the hierarchy over `lights` (their triangles in `triangles`; power[i] the luminance-weighted
// power of light i, as the power sampler uses it) and sets each light's `leaf`. The node buffer
// starts with one leaf per directional light (they are chosen apart from the tree), then the tree;
// returns the number of directional lights (vrc_scene_info.light_infinite_count).
int build_light_tree(std::vector<vrc_light>& lights, const std::vector<vrc_triangle>& triangles,
                     const std::vector<float>& power, std::vector<vrc_light_node>& nodes);

// What a light choice is for, on the host (the kernels' vrc_light_query): the point p (tmax = 0;
// n its surface normal, 0 in a medium) or the segment p + t d, t in [0, tmax].
struct LightQuery {
  Vec3<double> p, d, n;
  double tmax = 0;
};

// The probability, in double, that the kernels' vrc_light_choose picks `light` for q: the FP64
// twin of vrc_light_pmf over the same node buffer (the tests hold the kernels to it).
double light_tree_pmf(const std::vector<vrc_light_node>& nodes, int infinite_count, const std::vector<vrc_light>& lights,
                      const LightQuery& q, int light);

}  // namespace vrc
