// The device BVH built with rtcBuildBVH (lib/geometry/device_bvh.cpp) and the kernels' traversal of
// it (kernels/device/bvh.h, through kernels/trace.cl): every triangle in exactly one leaf, every
// child box containing what lies below it, unused lanes empty, the tree shallow enough for the
// traversal stack; and closest hits and occlusion on the device agreeing with Embree's own
// rtcIntersect1 / rtcOccluded1 on the same rays, axis-parallel and signed-zero directions included.
#include <gtest/gtest.h>

#include <embree3/rtcore.h>
#include <cmath>
#include <functional>
#include <random>
#include "geometry/device_bvh.h"
#include "geometry/host_ray.h"
#include "render/ray_queries.h"
#include "scene/device_scene.h"
#include "scene_builders.h"

using namespace vrc;
using namespace vrc::test;

namespace {

std::vector<vrc_triangle> random_triangles(size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-10.0f, 10.0f), e(-0.5f, 0.5f);
  std::vector<vrc_triangle> tris(n);
  for (size_t i = 0; i < n; ++i) {
    vrc_triangle& t = tris[i];
    t = {};
    for (int k = 0; k < 3; ++k) {
      t.v0.s[k] = u(rng);
      t.e1.s[k] = e(rng);
      t.e2.s[k] = e(rng);
    }
    t.pad = int(i);  // remembers the original index through the reordering
  }
  return tris;
}

struct Box {
  float lo[3], hi[3];
};

Box lane_box(const vrc_bvh_node& n, int k) {
  return {{n.lo_x.s[k], n.lo_y.s[k], n.lo_z.s[k]}, {n.hi_x.s[k], n.hi_y.s[k], n.hi_z.s[k]}};
}

bool inside(const Box& outer, const float p[3]) {
  const float slack = 1e-5f;
  for (int k = 0; k < 3; ++k)
    if (p[k] < outer.lo[k] - slack || p[k] > outer.hi[k] + slack) return false;
  return true;
}

}  // namespace

TEST(DeviceBVH, LeavesCoverEveryTriangleOnceAndBoxesNest) {
  for (size_t count : {size_t(1), size_t(3), size_t(5000)}) {
    SCOPED_TRACE(count);
    std::vector<vrc_triangle> tris = random_triangles(count, 1);
    std::vector<vrc_triangle> built = tris;
    std::vector<vrc_bvh_node> nodes;
    std::vector<int> order;
    RTCDevice device = rtcNewDevice(nullptr);
    build_device_bvh(device, built, nodes, order);
    rtcReleaseDevice(device);
    ASSERT_EQ(built.size(), tris.size());
    ASSERT_EQ(order.size(), tris.size());
    ASSERT_FALSE(nodes.empty());
    std::vector<int> seen(tris.size(), 0);
    for (size_t i = 0; i < built.size(); ++i) {
      EXPECT_EQ(built[i].pad, order[i]);
      seen[order[i]]++;
    }
    std::vector<int> in_leaf(tris.size(), 0);
    int max_depth = 0;
    std::function<void(int, int)> visit = [&](int index, int depth) {
      max_depth = std::max(max_depth, depth);
      ASSERT_LT(index, int(nodes.size()));
      const vrc_bvh_node& n = nodes[index];
      for (int k = 0; k < 4; ++k) {
        const int ref = n.child[k];
        const Box b = lane_box(n, k);
        if (ref == VRC_BVH_EMPTY) {
          EXPECT_TRUE(b.lo[0] > b.hi[0] && b.lo[1] > b.hi[1] && b.lo[2] > b.hi[2]) << "an unused lane's box is empty";
          continue;
        }
        if (ref >= 0) {
          const vrc_bvh_node& c = nodes[ref];
          for (int j = 0; j < 4; ++j) {
            if (c.child[j] == VRC_BVH_EMPTY) continue;
            const Box cb = lane_box(c, j);
            EXPECT_TRUE(inside(b, cb.lo) && inside(b, cb.hi));
          }
          visit(ref, depth + 1);
          continue;
        }
        const int first = VRC_BVH_LEAF_FIRST(ref), leaf_count = VRC_BVH_LEAF_COUNT(ref);
        EXPECT_GE(leaf_count, 1);
        EXPECT_LE(leaf_count, VRC_BVH_MAX_LEAF);
        for (int i = first; i < first + leaf_count; ++i) {
          ASSERT_LT(i, int(built.size()));
          in_leaf[i]++;
          const vrc_triangle& t = built[i];
          float p0[3], p1[3], p2[3];
          for (int a = 0; a < 3; ++a) {
            p0[a] = t.v0.s[a];
            p1[a] = t.v0.s[a] + t.e1.s[a];
            p2[a] = t.v0.s[a] + t.e2.s[a];
          }
          EXPECT_TRUE(inside(b, p0) && inside(b, p1) && inside(b, p2));
        }
      }
    };
    visit(0, 0);
    for (size_t i = 0; i < tris.size(); ++i) {
      EXPECT_EQ(seen[i], 1);
      EXPECT_EQ(in_leaf[i], 1) << "triangle " << i << " is in " << in_leaf[i] << " leaves";
    }
    EXPECT_LE(max_depth, VRC_BVH_MAX_DEPTH);
  }
}

namespace {

// A soup of 3000 small opaque triangles in a 20 m cube, as meshes of one triangle each group.
Scene triangle_soup(unsigned seed, bool with_medium) {
  Scene s;
  s.camera.origin = vec3(0, 0, 30);
  s.camera.target = vec3(0);
  std::vector<vrc_triangle> tris = random_triangles(3000, seed);
  Mesh m;
  for (const vrc_triangle& t : tris) {
    const uint32_t base = uint32_t(m.positions.size());
    vec3 v0(t.v0.s[0], t.v0.s[1], t.v0.s[2]);
    m.positions.push_back(v0);
    m.positions.push_back(v0 + vec3(t.e1.s[0], t.e1.s[1], t.e1.s[2]));
    m.positions.push_back(v0 + vec3(t.e2.s[0], t.e2.s[1], t.e2.s[2]));
    for (uint32_t k = 0; k < 3; ++k) m.indices.push_back(base + k);
  }
  add_surface(s, m, vec3(0.5f), vec3(0));
  // An axis-aligned floor and wall too, so axis-parallel rays meet faces at exactly their planes.
  add_surface(s, make_rectangle(vec3(0, -10, 0), vec3(0, 0, 10), vec3(10, 0, 0)), vec3(0.5f), vec3(0));
  add_surface(s, make_box(vec3(-2, -2, -2), vec3(2, 2, 2)), vec3(0.5f), vec3(0));
  if (with_medium) add_medium(s, make_box(vec3(-11), vec3(11)), vec3(0.5f), vec3(0.5f), 0.0f);
  return s;
}

std::vector<RaySegment> random_rays(size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<RaySegment> rays(n);
  for (size_t i = 0; i < n; ++i) {
    RaySegment& r = rays[i];
    for (int k = 0; k < 3; ++k) r.o[k] = 10.5f * u(rng);
    float d[3];
    if (i % 8 == 0) {  // axis-parallel, either sign, with signed zeros in the other components
      const int axis = int(i / 8) % 3;
      for (int k = 0; k < 3; ++k) d[k] = (i / 24) % 2 ? -0.0f : 0.0f;
      d[axis] = (i / 48) % 2 ? -1.0f : 1.0f;
    } else {
      float len = 0;
      do {
        for (float& c : d) c = u(rng);
        len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      } while (len < 0.1f || len > 1.0f);
      for (float& c : d) c /= len;
    }
    for (int k = 0; k < 3; ++k) r.d[k] = d[k];
    r.tmin = 0.0f;
    r.tmax = i % 3 == 0 ? INFINITY : 25.0f * (0.5f + 0.5f * u(rng));
  }
  return rays;
}

RTCRay embree_ray(const RaySegment& s) { return rtc_ray(s.o, s.d, s.tmin, s.tmax); }

}  // namespace

TEST(DeviceBVH, ClosestHitsAndOcclusionAgreeWithEmbree) {
  DeviceScene scene(shared_device(), triangle_soup(7, false));
  const std::vector<RaySegment> rays = random_rays(20000, 11);
  DeviceRayBatch batch(scene, rays);
  const std::vector<RayHit> hits = batch.closest();
  const std::vector<int> blocked = batch.occluded();
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  int hit_count = 0, index_differs = 0, blocked_count = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    RTCRayHit rh;
    rh.ray = embree_ray(rays[i]);
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene.embree_scene(), &context, &rh);
    const bool embree_hit = rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
    RTCRay occ = embree_ray(rays[i]);
    rtcOccluded1(scene.embree_scene(), &context, &occ);
    const bool embree_blocked = occ.tfar < 0.0f;
    SCOPED_TRACE(i);
    ASSERT_EQ(hits[i].tri >= 0, embree_hit);
    EXPECT_EQ(blocked[i] != 0, embree_blocked);
    blocked_count += blocked[i];
    if (!embree_hit) continue;
    ++hit_count;
    // The same triangle, or one at the same distance (a ray through a shared edge).
    EXPECT_NEAR(hits[i].t, rh.ray.tfar, 1e-5f * std::max(1.0f, rh.ray.tfar));
    index_differs += hits[i].tri != int(rh.hit.primID);
  }
  EXPECT_GT(hit_count, 3000);  // the rays meet the soup, not only empty space
  EXPECT_GT(int(rays.size()) - blocked_count, 1000);
  EXPECT_LE(index_differs, 5);
}

TEST(DeviceBVH, OcclusionIgnoresMediumBoundaries) {
  // The same soup inside a fog box: rays crossing the box's faces are blocked only by surfaces,
  // so the answers equal those of the scene without the box.
  DeviceScene fog(shared_device(), triangle_soup(7, true)), bare(shared_device(), triangle_soup(7, false));
  std::vector<RaySegment> rays = random_rays(8000, 13);
  const std::vector<int> a = DeviceRayBatch(fog, rays).occluded(), b = DeviceRayBatch(bare, rays).occluded();
  int crossing = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    EXPECT_EQ(a[i], b[i]) << i;
    crossing += std::isinf(rays[i].tmax);
  }
  EXPECT_GT(crossing, 1000);  // unbounded rays leave the box through a boundary
}

TEST(DeviceBVH, HostClosestHitPrefersASurfaceCoplanarWithABoundary) {
  // A fog box standing on a floor: their bottom faces share the plane y = 0. Rays from inside the
  // box down onto it must end on the floor (as the kernels' tie-break decides), in either order of
  // the meshes, which changes the order Embree meets the two triangles in.
  for (int floor_first = 0; floor_first < 2; ++floor_first) {
    Scene s;
    s.camera.origin = vec3(0, 2, 5);
    s.camera.target = vec3(0);
    auto floor = [&] { add_surface(s, make_rectangle(vec3(0), vec3(3, 0, 0), vec3(0, 0, -3)), vec3(0.5f), vec3(0)); };
    if (floor_first) floor();
    add_medium(s, make_box(vec3(-1, 0, -1), vec3(1, 1, 1)), vec3(0.5f), vec3(0.5f), 0.0f);
    if (!floor_first) floor();
    DeviceScene scene(shared_device(), s);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-0.9f, 0.9f);
    for (int i = 0; i < 200; ++i) {
      const vec3 o(u(rng), 0.5f, u(rng)), target(u(rng), 0.0f, u(rng));
      const vec3 d = normalize(target - o);
      float t = 0.0f;
      const int tri = scene.closest_hit(o, d, 0.0f, t);
      ASSERT_GE(tri, 0);
      EXPECT_LT(scene.triangles[size_t(tri)].medium, 0) << "ray " << i << " ended on the fog's bottom face";
      EXPECT_NEAR(o.y + t * d.y, 0.0f, 1e-5f);
    }
  }
}
