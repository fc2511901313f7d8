#include "geometry/device_bvh.h"

#include <embree3/rtcore.h>
#include <algorithm>
#include <cmath>
#include "api/error.h"

namespace vrc {
namespace {

// Nodes of the intermediate tree live in Embree's per-thread allocator (freed with the RTCBVH),
// so they must be trivially destructible.
struct BuildNode {
  bool leaf;
  RTCBounds bounds[2];
  BuildNode* children[2];
  unsigned count;   // leaf: number of primitives
  unsigned prims[1];  // leaf: primitive ids (allocated to `count`)
};

void* create_node(RTCThreadLocalAllocator alloc, unsigned int child_count, void*) {
  auto* n = static_cast<BuildNode*>(rtcThreadLocalAlloc(alloc, sizeof(BuildNode), 16));
  n->leaf = false;
  n->children[0] = n->children[1] = nullptr;
  n->count = 0;
  return n;
}

void set_children(void* node, void** children, unsigned int count, void*) {
  auto* n = static_cast<BuildNode*>(node);
  for (unsigned i = 0; i < count && i < 2; ++i) n->children[i] = static_cast<BuildNode*>(children[i]);
}

void set_bounds(void* node, const RTCBounds** bounds, unsigned int count, void*) {
  auto* n = static_cast<BuildNode*>(node);
  for (unsigned i = 0; i < count && i < 2; ++i) n->bounds[i] = *bounds[i];
}

void* create_leaf(RTCThreadLocalAllocator alloc, const RTCBuildPrimitive* prims, size_t count, void*) {
  size_t bytes = sizeof(BuildNode) + (count > 0 ? count - 1 : 0) * sizeof(unsigned);
  auto* n = static_cast<BuildNode*>(rtcThreadLocalAlloc(alloc, bytes, 16));
  n->leaf = true;
  n->count = static_cast<unsigned>(count);
  for (size_t i = 0; i < count; ++i) n->prims[i] = prims[i].primID;
  return n;
}

struct Flattener {
  const std::vector<vrc_triangle>& in;
  std::vector<vrc_triangle> out;
  std::vector<vrc_bvh_node>& nodes;
  std::vector<int>& order;

  // Writes node `n` with bounds `b` at the end of `nodes`; returns its index.
  int emit(const BuildNode* n, const RTCBounds& b) {
    int index = static_cast<int>(nodes.size());
    nodes.push_back({{b.lower_x, b.lower_y, b.lower_z}, 0, {b.upper_x, b.upper_y, b.upper_z}, 0});
    if (n->leaf) {
      nodes[index].first = static_cast<int>(out.size());
      nodes[index].count = static_cast<int>(n->count);
      for (unsigned i = 0; i < n->count; ++i) {
        out.push_back(in[n->prims[i]]);
        order.push_back(static_cast<int>(n->prims[i]));
      }
    } else {
      emit(n->children[0], n->bounds[0]);  // left child: index + 1
      int right = emit(n->children[1], n->bounds[1]);
      nodes[index].first = right;
      nodes[index].count = 0;
    }
    return index;
  }
};

RTCBounds triangle_bounds(const vrc_triangle& t) {
  float xs[3] = {t.v0.s[0], t.v0.s[0] + t.e1.s[0], t.v0.s[0] + t.e2.s[0]};
  float ys[3] = {t.v0.s[1], t.v0.s[1] + t.e1.s[1], t.v0.s[1] + t.e2.s[1]};
  float zs[3] = {t.v0.s[2], t.v0.s[2] + t.e1.s[2], t.v0.s[2] + t.e2.s[2]};
  RTCBounds b;
  b.lower_x = std::min({xs[0], xs[1], xs[2]});
  b.lower_y = std::min({ys[0], ys[1], ys[2]});
  b.lower_z = std::min({zs[0], zs[1], zs[2]});
  b.upper_x = std::max({xs[0], xs[1], xs[2]});
  b.upper_y = std::max({ys[0], ys[1], ys[2]});
  b.upper_z = std::max({zs[0], zs[1], zs[2]});
  b.align0 = b.align1 = 0;
  return b;
}

}  // namespace

void build_device_bvh(RTCDevice device, std::vector<vrc_triangle>& triangles, std::vector<vrc_bvh_node>& nodes,
                      std::vector<int>& order) {
  nodes.clear();
  order.clear();
  if (triangles.empty()) return;
  std::vector<RTCBuildPrimitive> prims(triangles.size());
  RTCBounds all{};
  for (size_t i = 0; i < triangles.size(); ++i) {
    RTCBounds b = triangle_bounds(triangles[i]);
    prims[i] = {b.lower_x, b.lower_y, b.lower_z, 0, b.upper_x, b.upper_y, b.upper_z, static_cast<unsigned>(i)};
    if (i == 0) all = b;
    all.lower_x = std::min(all.lower_x, b.lower_x);
    all.lower_y = std::min(all.lower_y, b.lower_y);
    all.lower_z = std::min(all.lower_z, b.lower_z);
    all.upper_x = std::max(all.upper_x, b.upper_x);
    all.upper_y = std::max(all.upper_y, b.upper_y);
    all.upper_z = std::max(all.upper_z, b.upper_z);
  }
  RTCBVH bvh = rtcNewBVH(device);
  RTCBuildArguments args = rtcDefaultBuildArguments();
  args.byteSize = sizeof(args);
  args.buildQuality = RTC_BUILD_QUALITY_MEDIUM;  // SAH without spatial splits: one reference per triangle
  args.maxBranchingFactor = 2;
  args.maxDepth = 60;  // below the kernels' traversal stack (VRC_BVH_STACK = 64)
  args.minLeafSize = 1;
  args.maxLeafSize = 4;
  args.traversalCost = 1.0f;
  args.intersectionCost = 1.0f;
  args.bvh = bvh;
  args.primitives = prims.data();
  args.primitiveCount = prims.size();
  args.primitiveArrayCapacity = prims.size();
  args.createNode = create_node;
  args.setNodeChildren = set_children;
  args.setNodeBounds = set_bounds;
  args.createLeaf = create_leaf;
  auto* root = static_cast<BuildNode*>(rtcBuildBVH(&args));
  if (!root) {
    rtcReleaseBVH(bvh);
    fail(VRC_ERROR_OUT_OF_MEMORY, "building the device BVH failed (Embree rtcBuildBVH returned no tree)");
  }
  Flattener f{triangles, {}, nodes, order};
  f.out.reserve(triangles.size());
  nodes.reserve(2 * triangles.size());
  f.emit(root, all);
  rtcReleaseBVH(bvh);
  triangles.swap(f.out);
}

}  // namespace vrc
