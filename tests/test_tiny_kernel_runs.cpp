// The kernels that only tests and benchmarks launch — the ray queries of kernels/trace.cl and the
// in-scattering reference vrc_pt_inscatter — on batches small enough for scripts/oclgrind.sh to run
// them under Oclgrind in seconds, each against a closed form.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>
#include "render/path_tracer.h"
#include "render/ray_queries.h"
#include "scene_builders.h"

using namespace vrc;
using namespace vrc::test;

TEST(TinyKernelRuns, RayQueriesHitTheBoxWhereItIs) {
  Scene s;
  add_surface(s, make_box(vec3(-1.0f), vec3(1.0f)), vec3(0.5f), vec3(0.0f));
  DeviceScene scene(shared_device(), s);
  // From the centre along each axis: the wall is 1 away; a segment of length 0.5 misses it.
  std::vector<RaySegment> rays;
  for (int a = 0; a < 3; ++a)
    for (float sign : {-1.0f, 1.0f}) {
      RaySegment r{{0, 0, 0}, 0.0f, {0, 0, 0}, 10.0f};
      r.d[a] = sign;
      rays.push_back(r);
      r.tmax = 0.5f;
      rays.push_back(r);
    }
  DeviceRayBatch batch(scene, rays);
  const std::vector<RayHit> hits = batch.closest();
  const std::vector<int> blocked = batch.occluded();
  ASSERT_EQ(hits.size(), rays.size());
  for (size_t i = 0; i < rays.size(); ++i) {
    const bool reaches = rays[i].tmax > 1.0f;
    EXPECT_EQ(hits[i].tri >= 0, reaches) << i;
    if (reaches) {
      EXPECT_NEAR(hits[i].t, 1.0f, 1e-5f) << i;
    }
    EXPECT_EQ(blocked[i], reaches ? 1 : 0) << i;
  }
}

TEST(TinyKernelRuns, InScatteringReferenceInAFurnaceIsFiniteAndBounded) {
  // Inside a closed box of inward emitters of radiance 1 with an albedo-1 medium, L = 1 everywhere;
  // the reference leaves out the emitters on the first segment, so its mean lies in [0, 1] (16
  // samples of it: within [0, 3]).
  Scene s;
  add_furnace_walls(s);
  add_medium(s, make_box(vec3(-0.95f), vec3(0.95f)), vec3(1.5f), vec3(1.0f), 0.6f);
  DeviceScene scene(shared_device(), s);
  std::vector<float> pts = {0, 0, 0, 0.5f, -0.3f, 0.2f}, dirs = {0, 0, 1, 0.3f, 0.9f, -0.1f};
  InScatterBatch b;
  b.points = pts.data();
  b.directions = dirs.data();
  b.count = 2;
  b.samples = 16;
  std::vector<float> rest(6);
  inscatter_reference_device(scene, b, 64, false, rest.data());
  for (float v : rest) {
    EXPECT_TRUE(std::isfinite(v));
    EXPECT_GE(v, 0.0f);
    EXPECT_LE(v, 3.0f);
  }
}
