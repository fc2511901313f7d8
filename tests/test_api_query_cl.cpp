// vrcQueryInScatteringCL as a caller with its own OpenCL context sees it: its buffers in, results in
// its buffers equal to vrcQueryInScattering's bit for bit, bad points marked NaN on the device, and
// every bad buffer refused with the outputs left as they were.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "api_helpers.h"
#include "vrc.h"

namespace {

const char* kScene = R"({
  "camera": {"origin": [0, 0, 3], "target": [0, 0, 0], "width": 8, "height": 8},
  "shapes": [{"type": "rectangle", "center": [0, -1, 0], "u": [2, 0, 0], "v": [0, 0, -2], "albedo": 0.7}],
  "media": [{"sigma_t": [0.5, 0.8, 1.1], "albedo": 0.8, "g": 0.4,
             "shape": {"type": "box", "min": [-1, -1, -1], "max": [1, 1, 1]}}],
  "lights": [{"type": "point", "position": [0.2, 0.3, -0.1], "intensity": 3},
             {"type": "spot", "position": [0, 2, 0], "direction": [0, -1, 0], "intensity": 10, "cutoff_angle": 40}]
})";

constexpr unsigned kAll = VRC_COMPONENT_SS_LIGHTS | VRC_COMPONENT_SS_SURFACES | VRC_COMPONENT_MS;

// A buffer of the caller's context holding `data` (or `floats` of 7.0 when data is empty).
cl_mem make_buffer(cl_context context, std::vector<float> data, size_t floats = 0, cl_mem_flags flags = CL_MEM_READ_WRITE) {
  if (data.empty()) data.assign(floats, 7.0f);
  cl_int err = CL_SUCCESS;
  cl_mem m = clCreateBuffer(context, flags | CL_MEM_COPY_HOST_PTR, data.size() * sizeof(float), data.data(), &err);
  EXPECT_EQ(err, CL_SUCCESS);
  return m;
}

std::vector<float> read_buffer(cl_command_queue queue, cl_mem m, size_t floats) {
  std::vector<float> out(floats);
  EXPECT_EQ(clEnqueueReadBuffer(queue, m, CL_TRUE, 0, floats * sizeof(float), out.data(), 0, nullptr, nullptr),
            CL_SUCCESS);
  return out;
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

class ApiQueryCL : public ::testing::Test {
 protected:
  void SetUp() override {
    clear_error();
    ASSERT_NE(cl.queue, nullptr);
    device = vrcNewDeviceFromCL(cl.context, cl.device, cl.queue);
    ASSERT_NE(device, nullptr) << last_message();
    scene = vrcNewScene(device);
    ASSERT_EQ(vrcSceneLoadString(scene, kScene, nullptr), VRC_ERROR_NONE) << last_message();
    ASSERT_EQ(vrcCommitScene(scene), VRC_ERROR_NONE) << last_message();
  }
  void TearDown() override {
    if (scene) vrcReleaseScene(scene);
    if (device) vrcReleaseDevice(device);
  }
  ClObjects cl;
  VRCDevice device = nullptr;
  VRCScene scene = nullptr;
  // Five points inside, one outside the medium; directions of any length.
  const std::vector<float> points = {0, 0, 0, 0.5f, -0.4f, 0.3f, -0.7f, 0.6f, -0.2f, 0.1f, 0.9f, 0.8f, -0.3f, -0.8f, 0, 3, 0, 0};
  const std::vector<float> dirs = {0, 0, -1, 0.3f, 0.1f, -2, 1, 0, 0, 0, 1, 0, -0.5f, 0.5f, 0.5f, 0, 0, 1};
  const size_t n = 6;
};

}  // namespace

TEST_F(ApiQueryCL, EqualsTheHostQueryBitForBit) {
  for (unsigned components : {unsigned(VRC_COMPONENT_SS_LIGHTS), kAll})
    for (bool with_dirs : {true, false})
      for (bool with_gradient : {true, false}) {
        SCOPED_TRACE(std::to_string(components) + (with_dirs ? " dirs" : "") + (with_gradient ? " gradient" : ""));
        std::vector<float> want_r(3 * n), want_g(9 * n);
        ASSERT_EQ(vrcQueryInScattering(scene, points.data(), with_dirs ? dirs.data() : nullptr, n, components, 8, 99,
                                       want_r.data(), want_g.data()),
                  VRC_ERROR_NONE)
            << last_message();
        cl_mem p = make_buffer(cl.context, points, 0, CL_MEM_READ_ONLY), d = make_buffer(cl.context, dirs);
        cl_mem r = make_buffer(cl.context, {}, 3 * n), g = make_buffer(cl.context, {}, 9 * n);
        ASSERT_EQ(vrcQueryInScatteringCL(scene, p, with_dirs ? d : nullptr, n, components, 8, 99, r,
                                         with_gradient ? g : nullptr),
                  VRC_ERROR_NONE)
            << last_message();
        EXPECT_TRUE(same_bits(read_buffer(cl.queue, r, 3 * n), want_r));
        if (with_gradient)
          EXPECT_TRUE(same_bits(read_buffer(cl.queue, g, 9 * n), want_g));
        else
          EXPECT_TRUE(same_bits(read_buffer(cl.queue, g, 9 * n), std::vector<float>(9 * n, 7.0f)));
        EXPECT_GT(want_r[0], 0.0f);
        for (int c = 0; c < 3; ++c) EXPECT_EQ(want_r[15 + c], 0.0f);  // outside every medium
        for (cl_mem m : {p, d, r, g}) clReleaseMemObject(m);
      }
  EXPECT_TRUE(no_error());
}

TEST_F(ApiQueryCL, BadPointsAndDirectionsGetNaNTheOthersTheirValues) {
  std::vector<float> bad_points = points, bad_dirs = dirs;
  bad_points[4] = NAN;                              // point 1
  bad_dirs[6] = bad_dirs[7] = bad_dirs[8] = 0.0f;  // direction 2
  bad_dirs[13] = INFINITY;                         // direction 4
  cl_mem p = make_buffer(cl.context, bad_points), d = make_buffer(cl.context, bad_dirs);
  cl_mem r = make_buffer(cl.context, {}, 3 * n), g = make_buffer(cl.context, {}, 9 * n);
  ASSERT_EQ(vrcQueryInScatteringCL(scene, p, d, n, kAll, 8, 5, r, g), VRC_ERROR_NONE) << last_message();
  const std::vector<float> got_r = read_buffer(cl.queue, r, 3 * n), got_g = read_buffer(cl.queue, g, 9 * n);
  // The good points equal a host query (each point draws its own random numbers).
  std::vector<float> want_r(3 * n), want_g(9 * n);
  ASSERT_EQ(vrcQueryInScattering(scene, points.data(), dirs.data(), n, kAll, 8, 5, want_r.data(), want_g.data()),
            VRC_ERROR_NONE);
  for (size_t i = 0; i < n; ++i) {
    const bool bad = i == 1 || i == 2 || i == 4;
    for (int c = 0; c < 3; ++c) {
      if (bad) {
        EXPECT_TRUE(std::isnan(got_r[3 * i + c])) << i;
      } else {
        EXPECT_EQ(got_r[3 * i + c], want_r[3 * i + c]) << i;
      }
    }
    for (int k = 0; k < 9; ++k) EXPECT_EQ(std::isnan(got_g[9 * i + k]), bad) << i;
  }
  for (cl_mem m : {p, d, r, g}) clReleaseMemObject(m);
  EXPECT_TRUE(no_error());
}

TEST_F(ApiQueryCL, BadBuffersAreRefusedAndTheOutputsStayAsTheyWere) {
  cl_mem p = make_buffer(cl.context, points), d = make_buffer(cl.context, dirs);
  cl_mem r = make_buffer(cl.context, {}, 3 * n), g = make_buffer(cl.context, {}, 9 * n);
  cl_mem small = make_buffer(cl.context, {}, 3 * n - 1);
  cl_mem read_only = make_buffer(cl.context, {}, 3 * n, CL_MEM_READ_ONLY);
  cl_mem write_only = make_buffer(cl.context, points, 0, CL_MEM_WRITE_ONLY);
  const VRCError ARG = VRC_ERROR_INVALID_ARGUMENT;
  auto call = [&](cl_mem points_, cl_mem dirs_, size_t count, unsigned comps, cl_mem rad, cl_mem grad) {
    return vrcQueryInScatteringCL(scene, points_, dirs_, count, comps, 8, 1, rad, grad);
  };
  EXPECT_TRUE(is_error(vrcQueryInScatteringCL(nullptr, p, d, n, kAll, 8, 1, r, g), ARG,
                       "vrcQueryInScatteringCL: scene is NULL"));
  EXPECT_TRUE(is_error(call(nullptr, d, n, kAll, r, g), ARG, "points is NULL"));
  EXPECT_TRUE(is_error(call(p, d, n, kAll, nullptr, g), ARG, "radiance is NULL"));
  EXPECT_TRUE(is_error(call(p, d, 0, kAll, r, g), ARG, "count is 0"));
  EXPECT_TRUE(is_error(call(p, d, n, 0x10u, r, g), ARG, "unknown bits"));
  EXPECT_TRUE(is_error(call(p, d, n, kAll, small, g), ARG, "radiance holds 68 bytes, the query needs 72"));
  EXPECT_TRUE(is_error(call(p, small, n, kAll, r, g), ARG, "directions holds 68 bytes"));
  EXPECT_TRUE(is_error(call(p, d, n, kAll, r, small), ARG, "gradient holds 68 bytes, the query needs 216"));
  EXPECT_TRUE(is_error(call(p, d, n, kAll, read_only, g), ARG, "radiance is CL_MEM_READ_ONLY"));
  EXPECT_TRUE(is_error(call(write_only, d, n, kAll, r, g), ARG, "points is CL_MEM_WRITE_ONLY"));
  EXPECT_TRUE(is_error(call(p, d, n, kAll, p, g), ARG, "radiance and points overlap"));
  EXPECT_TRUE(is_error(call(p, d, n, kAll, g, g), ARG, "gradient and radiance overlap"));
  std::vector<float> long_dirs = dirs;
  long_dirs.resize(9 * n, 1.0f);
  cl_mem dirs_and_more = make_buffer(cl.context, long_dirs);
  EXPECT_TRUE(is_error(call(p, dirs_and_more, n, kAll, r, dirs_and_more), ARG, "gradient and directions overlap"));
  clReleaseMemObject(dirs_and_more);
  // A buffer of another context.
  ClObjects other;
  ASSERT_NE(other.context, nullptr);
  cl_mem foreign = make_buffer(other.context, {}, 3 * n);
  EXPECT_TRUE(is_error(call(p, d, n, kAll, foreign, g), ARG, "radiance belongs to another OpenCL context"));
  clReleaseMemObject(foreign);
  // The scene changed since its commit.
  ASSERT_EQ(vrcSceneLoadString(scene, R"({"lights": [{"type": "point", "position": [0, 0, 0]}]})", nullptr),
            VRC_ERROR_NONE);
  EXPECT_TRUE(is_error(call(p, d, n, kAll, r, g), VRC_ERROR_INVALID_OPERATION, "not committed"));

  EXPECT_TRUE(same_bits(read_buffer(cl.queue, r, 3 * n), std::vector<float>(3 * n, 7.0f)));
  EXPECT_TRUE(same_bits(read_buffer(cl.queue, g, 9 * n), std::vector<float>(9 * n, 7.0f)));
  EXPECT_TRUE(same_bits(read_buffer(cl.queue, read_only, 3 * n), std::vector<float>(3 * n, 7.0f)));
  for (cl_mem m : {p, d, r, g, small, read_only, write_only}) clReleaseMemObject(m);
  EXPECT_TRUE(no_error());
}

TEST(ApiQueryCLDevice, BuffersMustBelongToTheDevicesContext) {
  // A device vrc made itself has its own context: the caller's buffers cannot be on it.
  clear_error();
  ClObjects cl;
  ASSERT_NE(cl.context, nullptr);
  VRCDevice device = vrcNewDevice(nullptr);
  ASSERT_NE(device, nullptr);
  VRCScene scene = vrcNewScene(device);
  ASSERT_EQ(vrcSceneLoadString(scene, kScene, nullptr), VRC_ERROR_NONE);
  ASSERT_EQ(vrcCommitScene(scene), VRC_ERROR_NONE);
  cl_mem p = make_buffer(cl.context, {}, 3), r = make_buffer(cl.context, {}, 3);
  EXPECT_TRUE(is_error(vrcQueryInScatteringCL(scene, p, nullptr, 1, kAll, 4, 0, r, nullptr),
                       VRC_ERROR_INVALID_ARGUMENT, "points belongs to another OpenCL context"));
  for (cl_mem m : {p, r}) clReleaseMemObject(m);
  vrcReleaseScene(scene);
  vrcReleaseDevice(device);
}
