// Structure of the device BVH built with rtcBuildBVH: every triangle in exactly one leaf, every
// node's box containing its children and triangles, and the tree shallow enough for the kernels' stack.
#include <gtest/gtest.h>

#include <embree3/rtcore.h>
#include <functional>
#include <random>
#include "geometry/device_bvh.h"

using namespace vrc;

TEST(DeviceBVH, LeavesCoverEveryTriangleOnceAndBoxesNest) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-10.0f, 10.0f), e(-0.5f, 0.5f);
  std::vector<vrc_triangle> tris(5000);
  for (size_t i = 0; i < tris.size(); ++i) {
    vrc_triangle& t = tris[i];
    t = {};
    for (int k = 0; k < 3; ++k) {
      t.v0.s[k] = u(rng);
      t.e1.s[k] = e(rng);
      t.e2.s[k] = e(rng);
    }
    t.pad = int(i);  // remembers the original index through the reordering
  }
  std::vector<vrc_triangle> built = tris;
  std::vector<vrc_bvh_node> nodes;
  std::vector<int> order;
  RTCDevice device = rtcNewDevice(nullptr);
  build_device_bvh(device, built, nodes, order);
  rtcReleaseDevice(device);
  ASSERT_EQ(built.size(), tris.size());
  ASSERT_EQ(order.size(), tris.size());
  std::vector<int> seen(tris.size(), 0);
  for (size_t i = 0; i < built.size(); ++i) {
    EXPECT_EQ(built[i].pad, order[i]);
    seen[order[i]]++;
  }
  for (int n : seen) EXPECT_EQ(n, 1);

  const float slack = 1e-5f;
  auto inside = [&](const vrc_bvh_node& outer, const float p[3]) {
    for (int k = 0; k < 3; ++k)
      if (p[k] < outer.lo[k] - slack || p[k] > outer.hi[k] + slack) return false;
    return true;
  };
  int max_depth = 0;
  std::function<void(int, int)> visit = [&](int index, int depth) {
    max_depth = std::max(max_depth, depth);
    const vrc_bvh_node& n = nodes[index];
    if (n.count > 0) {
      for (int i = n.first; i < n.first + n.count; ++i) {
        const vrc_triangle& t = built[i];
        float p0[3], p1[3], p2[3];
        for (int k = 0; k < 3; ++k) {
          p0[k] = t.v0.s[k];
          p1[k] = t.v0.s[k] + t.e1.s[k];
          p2[k] = t.v0.s[k] + t.e2.s[k];
        }
        EXPECT_TRUE(inside(n, p0) && inside(n, p1) && inside(n, p2));
      }
      return;
    }
    for (int child : {index + 1, n.first}) {
      ASSERT_LT(child, int(nodes.size()));
      EXPECT_TRUE(inside(n, nodes[child].lo) && inside(n, nodes[child].hi));
      visit(child, depth + 1);
    }
  };
  visit(0, 0);
  EXPECT_LT(max_depth, 64);
}
