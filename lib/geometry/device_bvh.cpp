#include "geometry/device_bvh.h"

#include <embree3/rtcore.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include "core/error.h"

namespace vrc {
namespace {

constexpr int kWidth = 4;  // children per node: the lanes of vrc_bvh_node

// Nodes of the intermediate tree live in Embree's per-thread allocator (freed with the RTCBVH),
// so they must be trivially destructible.
struct BuildNode {
  bool leaf;
  unsigned child_count;
  RTCBounds bounds[kWidth];
  BuildNode* children[kWidth];
  unsigned count;     // leaf: number of primitives
  unsigned prims[1];  // leaf: primitive ids (allocated to `count`)
};

void* create_node(RTCThreadLocalAllocator alloc, unsigned int child_count, void*) {
  auto* n = static_cast<BuildNode*>(rtcThreadLocalAlloc(alloc, sizeof(BuildNode), 16));
  n->leaf = false;
  n->child_count = std::min<unsigned>(child_count, kWidth);
  for (int k = 0; k < kWidth; ++k) n->children[k] = nullptr;
  n->count = 0;
  return n;
}

void set_children(void* node, void** children, unsigned int count, void*) {
  auto* n = static_cast<BuildNode*>(node);
  n->child_count = std::min<unsigned>(count, kWidth);
  for (unsigned i = 0; i < n->child_count; ++i) n->children[i] = static_cast<BuildNode*>(children[i]);
}

void set_bounds(void* node, const RTCBounds** bounds, unsigned int count, void*) {
  auto* n = static_cast<BuildNode*>(node);
  for (unsigned i = 0; i < count && i < unsigned(kWidth); ++i) n->bounds[i] = *bounds[i];
}

void* create_leaf(RTCThreadLocalAllocator alloc, const RTCBuildPrimitive* prims, size_t count, void*) {
  size_t bytes = sizeof(BuildNode) + (count > 0 ? count - 1 : 0) * sizeof(unsigned);
  auto* n = static_cast<BuildNode*>(rtcThreadLocalAlloc(alloc, bytes, 16));
  n->leaf = true;
  n->child_count = 0;
  n->count = static_cast<unsigned>(count);
  for (size_t i = 0; i < count; ++i) n->prims[i] = prims[i].primID;
  return n;
}

void set_lane(vrc_bvh_node& node, int k, const RTCBounds& b, int child) {
  node.lo_x.s[k] = b.lower_x;
  node.lo_y.s[k] = b.lower_y;
  node.lo_z.s[k] = b.lower_z;
  node.hi_x.s[k] = b.upper_x;
  node.hi_y.s[k] = b.upper_y;
  node.hi_z.s[k] = b.upper_z;
  node.child[k] = child;
}

vrc_bvh_node empty_node() {
  vrc_bvh_node n{};
  const float inf = std::numeric_limits<float>::infinity();
  RTCBounds empty{inf, inf, inf, 0, -inf, -inf, -inf, 0};
  for (int k = 0; k < kWidth; ++k) set_lane(n, k, empty, VRC_BVH_EMPTY);
  return n;
}

struct Flattener {
  const std::vector<vrc_triangle>& in;
  std::vector<vrc_triangle> out;
  std::vector<vrc_bvh_node>& nodes;
  std::vector<int>& order;

  // The reference to leaf n, its triangles appended to `out`.
  int leaf(const BuildNode* n) {
    if (n->count == 0 || n->count > unsigned(VRC_BVH_MAX_LEAF))
      fail(VRC_ERROR_UNKNOWN, "device BVH: a leaf of " + std::to_string(n->count) + " triangles (1 to " +
                                   std::to_string(VRC_BVH_MAX_LEAF) + " fit a node's child reference)");
    const int first = static_cast<int>(out.size());
    for (unsigned i = 0; i < n->count; ++i) {
      out.push_back(in[n->prims[i]]);
      order.push_back(static_cast<int>(n->prims[i]));
    }
    return VRC_BVH_LEAF(first, int(n->count));
  }

  // Writes inner node n at the end of `nodes`, then its inner children depth-first; returns its index.
  int emit(const BuildNode* n) {
    const int index = static_cast<int>(nodes.size());
    nodes.push_back(empty_node());
    for (unsigned k = 0; k < n->child_count; ++k) {
      const BuildNode* c = n->children[k];
      const int ref = c->leaf ? leaf(c) : emit(c);
      set_lane(nodes[index], int(k), n->bounds[k], ref);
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
  args.maxBranchingFactor = kWidth;
  args.maxDepth = VRC_BVH_MAX_DEPTH;  // the kernels' traversal stack holds (kWidth - 1) entries per level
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
  nodes.reserve(triangles.size() / 2 + 1);
  try {
    if (root->leaf) {  // a tree of one leaf: node 0 holds it in lane 0
      nodes.push_back(empty_node());
      set_lane(nodes[0], 0, all, f.leaf(root));
    } else {
      f.emit(root);
    }
  } catch (...) {
    rtcReleaseBVH(bvh);
    throw;
  }
  rtcReleaseBVH(bvh);
  triangles.swap(f.out);
}

}  // namespace vrc
