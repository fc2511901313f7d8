// The BVH the kernels traverse: built with Embree's rtcBuildBVH (SAH, binary) and flattened into
// vrc_bvh_node in depth-first order, with the triangles reordered so every leaf is a contiguous range.
#pragma once
#include <vector>
#include "shared/types.h"

typedef struct RTCDeviceTy* RTCDevice;

namespace vrc {

// Builds nodes for `triangles` and reorders `triangles` to match the leaves. `order` receives, for
// each new triangle position, its index before reordering. Empty input gives no nodes.
void build_device_bvh(RTCDevice device, std::vector<vrc_triangle>& triangles, std::vector<vrc_bvh_node>& nodes,
                      std::vector<int>& order);

}  // namespace vrc
