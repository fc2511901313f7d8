// The C API as a user sees it (only vrc.h and the OpenCL API): argument checks, handles and
// reference counts, the per-thread error state and error function, commit rules, interop, and a
// small end-to-end render.
#include <gtest/gtest.h>

#include <CL/cl.h>
#include <stdlib.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "api_helpers.h"
#include "vrc.h"

namespace fs = std::filesystem;

namespace {

const float kOrigin[3] = {0.0f, 1.0f, 3.0f};
const float kTarget[3] = {0.0f, 0.0f, 0.0f};
const float kUp[3] = {0.0f, 1.0f, 0.0f};
const float kGrey[3] = {0.8f, 0.8f, 0.8f};
const float kBlack[3] = {0.0f, 0.0f, 0.0f};
// A 2x2 m floor facing +y (counter-clockwise seen from above).
const float kFloor[] = {-1, 0, -1, 1, 0, -1, 1, 0, 1, -1, 0, 1};
const uint32_t kFloorIndices[] = {0, 2, 1, 0, 3, 2};
const char* kPointLight = R"({"lights": [{"type": "point", "position": [0, 1, 0], "intensity": 2}]})";

// One rectangle, one point light, a 16x16 camera; committed.
VRCScene make_tiny_scene(VRCDevice device, int width = 16, int height = 16) {
  VRCScene scene = vrcNewScene(device);
  EXPECT_NE(scene, nullptr);
  EXPECT_EQ(vrcSceneAddMesh(scene, kFloor, 4, kFloorIndices, 2, kGrey, kBlack), VRC_ERROR_NONE);
  EXPECT_EQ(vrcSceneLoadString(scene, kPointLight, nullptr), VRC_ERROR_NONE);
  EXPECT_EQ(vrcSceneSetCamera(scene, kOrigin, kTarget, kUp, 50.0f, width, height), VRC_ERROR_NONE);
  EXPECT_EQ(vrcCommitScene(scene), VRC_ERROR_NONE);
  EXPECT_TRUE(no_error());
  return scene;
}

class Api : public ::testing::Test {
 protected:
  void SetUp() override {
    clear_error();
    device = vrcNewDevice("cpu");
    ASSERT_NE(device, nullptr) << "no CPU OpenCL device";
  }
  void TearDown() override {
    vrcReleaseDevice(device);
    EXPECT_TRUE(no_error());
  }
  VRCDevice device = nullptr;
};

}  // namespace

TEST(ApiLibrary, VersionMatchesTheHeader) {
  const std::string expected = std::to_string(VRC_VERSION_MAJOR) + "." + std::to_string(VRC_VERSION_MINOR) + "." +
                               std::to_string(VRC_VERSION_PATCH);
  EXPECT_EQ(std::string(vrcGetVersion()), expected);
}

TEST(ApiLibrary, FailedNewDeviceReportsThroughANullDevice) {
  clear_error();
  EXPECT_EQ(vrcNewDevice("9:9"), nullptr);
  const char* message = nullptr;
  EXPECT_EQ(vrcGetError(nullptr, &message), VRC_ERROR_NO_DEVICE);
  ASSERT_NE(message, nullptr);
  std::string m = message;
  EXPECT_NE(m.find("'9:9'"), std::string::npos) << m;
  EXPECT_NE(m.find("available: 0:0 "), std::string::npos) << m;
  // The message stays readable until the next vrc call on this thread.
  EXPECT_EQ(std::string(message), m);
  // Queried once: cleared.
  EXPECT_EQ(vrcGetError(nullptr, &message), VRC_ERROR_NONE);
  EXPECT_STREQ(message, "");
  EXPECT_EQ(vrcNewDevice("no-such-kind"), nullptr);
  EXPECT_TRUE(pending_error(VRC_ERROR_INVALID_ARGUMENT, "no-such-kind"));
}

TEST(ApiLibrary, TheFirstUnqueriedErrorIsKept) {
  clear_error();
  EXPECT_EQ(vrcNewDevice("9:9"), nullptr);
  EXPECT_EQ(vrcCommitScene(nullptr), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_TRUE(pending_error(VRC_ERROR_NO_DEVICE, "9:9"));
  EXPECT_TRUE(no_error());
}

TEST(ApiLibrary, ErrorsArePerThread) {
  clear_error();
  EXPECT_EQ(vrcCommitScene(nullptr), VRC_ERROR_INVALID_ARGUMENT);
  VRCError other = VRC_ERROR_UNKNOWN;
  std::thread([&] { other = vrcGetError(nullptr, nullptr); }).join();
  EXPECT_EQ(other, VRC_ERROR_NONE);
  EXPECT_TRUE(pending_error(VRC_ERROR_INVALID_ARGUMENT, "scene is NULL"));
}

TEST(ApiLibrary, DeviceEnumeration) {
  clear_error();
  int n = vrcGetDeviceCount();
  ASSERT_GE(n, 1);
  char buf[512];
  ASSERT_EQ(vrcGetDeviceDescription(0, buf, sizeof(buf)), VRC_ERROR_NONE);
  EXPECT_EQ(std::string(buf).rfind("0:0 ", 0), 0u) << buf;
  EXPECT_TRUE(is_error(vrcGetDeviceDescription(n, buf, sizeof(buf)), VRC_ERROR_INVALID_ARGUMENT, "out of range"));
  EXPECT_TRUE(is_error(vrcGetDeviceDescription(-1, buf, sizeof(buf)), VRC_ERROR_INVALID_ARGUMENT, "out of range"));
  EXPECT_TRUE(is_error(vrcGetDeviceDescription(0, nullptr, 10), VRC_ERROR_INVALID_ARGUMENT, "buf is NULL"));
  EXPECT_TRUE(is_error(vrcGetDeviceDescription(0, buf, 0), VRC_ERROR_INVALID_ARGUMENT, "size"));
  std::string before = buf;
  EXPECT_TRUE(is_error(vrcGetDeviceDescription(0, buf, 4), VRC_ERROR_INVALID_ARGUMENT, "needs"));
  EXPECT_EQ(std::string(buf), before);  // a failed call writes nothing
}

TEST(ApiLibrary, NullHandlesAreInvalidArguments) {
  clear_error();
  const VRCError E = VRC_ERROR_INVALID_ARGUMENT;
  int i = 0;
  float f = 0;
  float rgb[3];
  EXPECT_TRUE(is_error(vrcSetDeviceErrorFunction(nullptr, nullptr, nullptr), E, "device is NULL"));
  EXPECT_EQ(vrcGetDeviceString(nullptr, "name"), nullptr);
  EXPECT_TRUE(pending_error(E, "device is NULL"));
  vrcRetainDevice(nullptr);
  EXPECT_TRUE(pending_error(E, "device is NULL"));
  vrcReleaseDevice(nullptr);
  EXPECT_TRUE(pending_error(E, "device is NULL"));
  EXPECT_EQ(vrcNewDeviceFromCL(nullptr, nullptr, nullptr), nullptr);
  EXPECT_TRUE(pending_error(E, "context is NULL"));

  EXPECT_EQ(vrcNewScene(nullptr), nullptr);
  EXPECT_TRUE(pending_error(E, "device is NULL"));
  vrcRetainScene(nullptr);
  EXPECT_TRUE(pending_error(E, "scene is NULL"));
  vrcReleaseScene(nullptr);
  EXPECT_TRUE(pending_error(E, "scene is NULL"));
  EXPECT_TRUE(is_error(vrcSceneLoadFile(nullptr, "x.json"), E, "scene is NULL"));
  EXPECT_TRUE(is_error(vrcSceneLoadString(nullptr, "{}", nullptr), E, "scene is NULL"));
  EXPECT_TRUE(is_error(vrcSceneAddMesh(nullptr, kFloor, 4, kFloorIndices, 2, kGrey, kBlack), E, "scene is NULL"));
  EXPECT_TRUE(is_error(vrcSceneSetCamera(nullptr, kOrigin, kTarget, kUp, 45, 8, 8), E, "scene is NULL"));
  EXPECT_TRUE(is_error(vrcCommitScene(nullptr), E, "scene is NULL"));

  EXPECT_EQ(vrcNewRenderer(nullptr, "pt"), nullptr);
  EXPECT_TRUE(pending_error(E, "device is NULL"));
  vrcRetainRenderer(nullptr);
  EXPECT_TRUE(pending_error(E, "renderer is NULL"));
  vrcReleaseRenderer(nullptr);
  EXPECT_TRUE(pending_error(E, "renderer is NULL"));
  EXPECT_TRUE(is_error(vrcSetRendererScene(nullptr, nullptr), E, "renderer is NULL"));
  EXPECT_TRUE(is_error(vrcSetRenderer1i(nullptr, "spp", 1), E, "renderer is NULL"));
  EXPECT_TRUE(is_error(vrcSetRenderer1f(nullptr, "spp", 1), E, "renderer is NULL"));
  EXPECT_TRUE(is_error(vrcGetRenderer1i(nullptr, "spp", &i), E, "renderer is NULL"));
  EXPECT_TRUE(is_error(vrcGetRenderer1f(nullptr, "spp", &f), E, "renderer is NULL"));
  EXPECT_TRUE(is_error(vrcSetRendererProgressFunction(nullptr, nullptr, nullptr), E, "renderer is NULL"));
  EXPECT_TRUE(is_error(vrcRender(nullptr), E, "renderer is NULL"));
  EXPECT_TRUE(is_error(vrcGetFramebufferSize(nullptr, &i, &i), E, "renderer is NULL"));
  EXPECT_TRUE(is_error(vrcGetFramebuffer(nullptr, rgb, 3), E, "renderer is NULL"));
  EXPECT_EQ(vrcGetRendererStats(nullptr), nullptr);
  EXPECT_TRUE(pending_error(E, "renderer is NULL"));
  // Messages name the function that failed.
  EXPECT_TRUE(is_error(vrcRender(nullptr), E, "vrcRender: "));
}

TEST_F(Api, DeviceStrings) {
  EXPECT_STREQ(vrcGetDeviceString(device, "type"), "cpu");
  EXPECT_NE(std::string(vrcGetDeviceString(device, "name")), "");
  EXPECT_NE(std::string(vrcGetDeviceString(device, "platform")), "");
  EXPECT_NE(std::string(vrcGetDeviceString(device, "spec")).find(':'), std::string::npos);
  EXPECT_TRUE(no_error());
  EXPECT_EQ(vrcGetDeviceString(device, "colour"), nullptr);
  EXPECT_TRUE(pending_error(VRC_ERROR_INVALID_ARGUMENT, "colour"));
  EXPECT_EQ(vrcGetDeviceString(device, nullptr), nullptr);
  EXPECT_TRUE(pending_error(VRC_ERROR_INVALID_ARGUMENT, "name is NULL"));
}

TEST_F(Api, WrongKindAndReleasedHandlesAreDetected) {
  VRCScene scene = vrcNewScene(device);
  ASSERT_NE(scene, nullptr);
  // A scene where a renderer or a device is expected.
  EXPECT_TRUE(is_error(vrcRender(reinterpret_cast<VRCRenderer>(scene)), VRC_ERROR_INVALID_ARGUMENT,
                       "renderer is a VRCScene, not a VRCRenderer"));
  EXPECT_EQ(vrcNewScene(reinterpret_cast<VRCDevice>(scene)), nullptr);
  EXPECT_TRUE(pending_error(VRC_ERROR_INVALID_ARGUMENT, "device is a VRCScene"));
  EXPECT_TRUE(is_error(vrcCommitScene(reinterpret_cast<VRCScene>(device)), VRC_ERROR_INVALID_ARGUMENT,
                       "scene is a VRCDevice"));
  // A pointer vrc never handed out.
  int not_a_handle = 42;
  EXPECT_TRUE(is_error(vrcCommitScene(reinterpret_cast<VRCScene>(&not_a_handle)), VRC_ERROR_INVALID_ARGUMENT,
                       "not a valid VRCScene"));
  // A released handle.
  vrcReleaseScene(scene);
  EXPECT_TRUE(no_error());
  EXPECT_TRUE(is_error(vrcCommitScene(scene), VRC_ERROR_INVALID_ARGUMENT, "not a valid VRCScene"));
  vrcReleaseScene(scene);
  EXPECT_TRUE(pending_error(VRC_ERROR_INVALID_ARGUMENT, "not a valid VRCScene"));
}

TEST_F(Api, ReferenceCounts) {
  VRCScene scene = vrcNewScene(device);
  ASSERT_NE(scene, nullptr);
  vrcRetainScene(scene);
  vrcReleaseScene(scene);
  EXPECT_TRUE(no_error());
  EXPECT_EQ(vrcSceneSetCamera(scene, kOrigin, kTarget, kUp, 45, 8, 8), VRC_ERROR_NONE);  // still alive
  // A scene keeps its device: the caller's last device reference may go first.
  vrcRetainDevice(device);
  VRCDevice extra = device;
  vrcReleaseDevice(extra);
  EXPECT_TRUE(no_error());
  vrcReleaseScene(scene);
  EXPECT_TRUE(no_error());
  EXPECT_TRUE(is_error(vrcCommitScene(scene), VRC_ERROR_INVALID_ARGUMENT, "not a valid"));

  VRCDevice own = vrcNewDevice("cpu");
  ASSERT_NE(own, nullptr);
  VRCScene kept = vrcNewScene(own);
  ASSERT_NE(kept, nullptr);
  vrcReleaseDevice(own);  // the scene holds the device now
  EXPECT_TRUE(no_error());
  EXPECT_EQ(vrcSceneAddMesh(kept, kFloor, 4, kFloorIndices, 2, kGrey, kBlack), VRC_ERROR_NONE);
  vrcReleaseScene(kept);  // releases the device too
  EXPECT_TRUE(no_error());
  EXPECT_EQ(vrcGetDeviceString(own, "name"), nullptr);
  EXPECT_TRUE(pending_error(VRC_ERROR_INVALID_ARGUMENT, "not a valid VRCDevice"));
}

TEST_F(Api, MeshAndCameraArgumentsAreChecked) {
  VRCScene scene = vrcNewScene(device);
  ASSERT_NE(scene, nullptr);
  const VRCError E = VRC_ERROR_INVALID_ARGUMENT;
  const float nan = std::nanf("");
  const float bad_albedo[3] = {0.5f, 1.5f, 0.5f};
  const float negative[3] = {0.0f, -1.0f, 0.0f};
  const float nan3[3] = {0.0f, nan, 0.0f};
  float nan_floor[12];
  std::copy(kFloor, kFloor + 12, nan_floor);
  nan_floor[4] = nan;
  const uint32_t out_of_range[] = {0, 1, 4};
  EXPECT_TRUE(is_error(vrcSceneAddMesh(scene, nullptr, 4, kFloorIndices, 2, kGrey, kBlack), E, "positions is NULL"));
  EXPECT_TRUE(is_error(vrcSceneAddMesh(scene, kFloor, 0, kFloorIndices, 2, kGrey, kBlack), E, "vertex_count"));
  EXPECT_TRUE(is_error(vrcSceneAddMesh(scene, kFloor, 4, nullptr, 2, kGrey, kBlack), E, "indices is NULL"));
  EXPECT_TRUE(is_error(vrcSceneAddMesh(scene, kFloor, 4, kFloorIndices, 0, kGrey, kBlack), E, "triangle_count"));
  EXPECT_TRUE(is_error(vrcSceneAddMesh(scene, kFloor, 4, kFloorIndices, 2, nullptr, kBlack), E, "albedo is NULL"));
  EXPECT_TRUE(is_error(vrcSceneAddMesh(scene, kFloor, 4, kFloorIndices, 2, kGrey, nullptr), E, "emission is NULL"));
  EXPECT_TRUE(is_error(vrcSceneAddMesh(scene, nan_floor, 4, kFloorIndices, 2, kGrey, kBlack), E, "vertex 1"));
  EXPECT_TRUE(is_error(vrcSceneAddMesh(scene, kFloor, 4, out_of_range, 1, kGrey, kBlack), E, "vertex 4"));
  EXPECT_TRUE(is_error(vrcSceneAddMesh(scene, kFloor, 4, kFloorIndices, 2, bad_albedo, kBlack), E, "albedo"));
  EXPECT_TRUE(is_error(vrcSceneAddMesh(scene, kFloor, 4, kFloorIndices, 2, kGrey, negative), E, "emission"));
  EXPECT_TRUE(is_error(vrcSceneAddMesh(scene, kFloor, 4, kFloorIndices, 2, nan3, kBlack), E, "non-finite"));

  EXPECT_TRUE(is_error(vrcSceneSetCamera(scene, nullptr, kTarget, kUp, 45, 8, 8), E, "origin is NULL"));
  EXPECT_TRUE(is_error(vrcSceneSetCamera(scene, kOrigin, nullptr, kUp, 45, 8, 8), E, "target is NULL"));
  EXPECT_TRUE(is_error(vrcSceneSetCamera(scene, kOrigin, kTarget, nullptr, 45, 8, 8), E, "up is NULL"));
  EXPECT_TRUE(is_error(vrcSceneSetCamera(scene, kOrigin, kTarget, kUp, 45, 0, 8), E, "resolution"));
  EXPECT_TRUE(is_error(vrcSceneSetCamera(scene, kOrigin, kTarget, kUp, 45, 8, -2), E, "resolution"));
  EXPECT_TRUE(is_error(vrcSceneSetCamera(scene, kOrigin, kTarget, kUp, 0, 8, 8), E, "fov"));
  EXPECT_TRUE(is_error(vrcSceneSetCamera(scene, kOrigin, kTarget, kUp, 180, 8, 8), E, "fov"));
  EXPECT_TRUE(is_error(vrcSceneSetCamera(scene, kOrigin, kTarget, kUp, nan, 8, 8), E, "fov"));
  EXPECT_TRUE(is_error(vrcSceneSetCamera(scene, kOrigin, kOrigin, kUp, 45, 8, 8), E, "coincide"));
  EXPECT_TRUE(is_error(vrcSceneSetCamera(scene, kOrigin, kTarget, nan3, 45, 8, 8), E, "non-finite"));
  const float along[3] = {0.0f, -1.0f, -3.0f};
  EXPECT_TRUE(is_error(vrcSceneSetCamera(scene, kOrigin, kTarget, along, 45, 8, 8), E, "parallel"));

  EXPECT_TRUE(is_error(vrcSceneLoadFile(scene, nullptr), E, "path is NULL"));
  EXPECT_TRUE(is_error(vrcSceneLoadString(scene, nullptr, nullptr), E, "json is NULL"));
  vrcReleaseScene(scene);
}

TEST_F(Api, MalformedJsonLeavesTheSceneAsItWas) {
  VRCScene scene = make_tiny_scene(device);
  EXPECT_TRUE(is_error(vrcSceneLoadString(scene, "{\"lights\": [", nullptr), VRC_ERROR_PARSE, ""));
  EXPECT_TRUE(is_error(vrcSceneLoadString(scene, R"({"lights": [{"type": "point", "positon": [0, 1, 0]}]})", nullptr),
                       VRC_ERROR_PARSE, "positon"));
  EXPECT_TRUE(is_error(vrcSceneLoadFile(scene, "/no/such/scene.json"), VRC_ERROR_IO, "/no/such/scene.json"));
  // Failed loads changed nothing: the scene is still committed (a renderer accepts it) and commits again.
  VRCRenderer renderer = vrcNewRenderer(device, "pt");
  ASSERT_NE(renderer, nullptr);
  EXPECT_EQ(vrcSetRendererScene(renderer, scene), VRC_ERROR_NONE);
  EXPECT_EQ(vrcCommitScene(scene), VRC_ERROR_NONE);
  EXPECT_TRUE(no_error());
  vrcReleaseRenderer(renderer);
  vrcReleaseScene(scene);
}

TEST_F(Api, FailedCommitKeepsThePreviousCommit) {
  VRCScene scene = make_tiny_scene(device);
  // A zero-area emissive triangle passes the argument checks but not the scene validation.
  const float degenerate[] = {0, 0, 0, 1, 0, 0, 2, 0, 0};
  const uint32_t tri[] = {0, 1, 2};
  const float bright[3] = {1, 1, 1};
  ASSERT_EQ(vrcSceneAddMesh(scene, degenerate, 3, tri, 1, kGrey, bright), VRC_ERROR_NONE);
  VRCError err = vrcCommitScene(scene);
  EXPECT_NE(err, VRC_ERROR_NONE);
  EXPECT_TRUE(is_error(err, VRC_ERROR_INVALID_ARGUMENT, "vrcCommitScene: "));
  VRCRenderer renderer = vrcNewRenderer(device, "pt");
  ASSERT_NE(renderer, nullptr);
  EXPECT_TRUE(is_error(vrcSetRendererScene(renderer, scene), VRC_ERROR_INVALID_OPERATION, "scene is not committed"));
  vrcReleaseRenderer(renderer);
  vrcReleaseScene(scene);
}

TEST_F(Api, RenderingNeedsACommittedScene) {
  VRCRenderer renderer = vrcNewRenderer(device, "pt");
  ASSERT_NE(renderer, nullptr);
  EXPECT_TRUE(is_error(vrcRender(renderer), VRC_ERROR_INVALID_OPERATION, "no scene"));
  float rgb[3];
  EXPECT_TRUE(is_error(vrcGetFramebuffer(renderer, rgb, 3), VRC_ERROR_INVALID_OPERATION, "nothing has been rendered"));

  VRCScene fresh = vrcNewScene(device);
  EXPECT_EQ(vrcSceneSetCamera(fresh, kOrigin, kTarget, kUp, 45, 8, 8), VRC_ERROR_NONE);
  EXPECT_TRUE(is_error(vrcSetRendererScene(renderer, fresh), VRC_ERROR_INVALID_OPERATION, "scene is not committed"));

  VRCScene scene = make_tiny_scene(device);
  ASSERT_EQ(vrcSetRendererScene(renderer, scene), VRC_ERROR_NONE);
  // An edit after the commit: rendering refuses until the scene is committed again.
  ASSERT_EQ(vrcSceneSetCamera(scene, kOrigin, kTarget, kUp, 45, 8, 8), VRC_ERROR_NONE);
  EXPECT_TRUE(is_error(vrcRender(renderer), VRC_ERROR_INVALID_OPERATION, "not committed"));
  ASSERT_EQ(vrcSceneLoadString(scene, kPointLight, nullptr), VRC_ERROR_NONE);
  EXPECT_TRUE(is_error(vrcRender(renderer), VRC_ERROR_INVALID_OPERATION, "not committed"));

  // A scene of another device is refused.
  VRCDevice other = vrcNewDevice("cpu");
  ASSERT_NE(other, nullptr);
  VRCScene foreign = make_tiny_scene(other);
  EXPECT_TRUE(is_error(vrcSetRendererScene(renderer, foreign), VRC_ERROR_INVALID_ARGUMENT, "different devices"));
  vrcReleaseScene(foreign);
  vrcReleaseDevice(other);

  vrcReleaseScene(fresh);
  vrcReleaseScene(scene);  // the renderer still holds it
  EXPECT_TRUE(no_error());
  vrcReleaseRenderer(renderer);
  EXPECT_TRUE(no_error());
}

TEST_F(Api, RendererOptions) {
  VRCRenderer renderer = vrcNewRenderer(device, "pt");
  ASSERT_NE(renderer, nullptr);
  int v = -7;
  const std::pair<const char*, int> defaults[] = {
      {"spp", 16}, {"seed", 0}, {"max_scatter", -1}, {"max_depth", 1024}, {"rr_depth", 5}};
  for (const auto& [name, value] : defaults) {
    ASSERT_EQ(vrcGetRenderer1i(renderer, name, &v), VRC_ERROR_NONE) << name;
    EXPECT_EQ(v, value) << name;
  }
  EXPECT_EQ(vrcSetRenderer1i(renderer, "spp", 3), VRC_ERROR_NONE);
  EXPECT_EQ(vrcGetRenderer1i(renderer, "spp", &v), VRC_ERROR_NONE);
  EXPECT_EQ(v, 3);
  EXPECT_EQ(vrcSetRenderer1i(renderer, "max_scatter", -1), VRC_ERROR_NONE);

  const VRCError E = VRC_ERROR_INVALID_ARGUMENT;
  EXPECT_TRUE(is_error(vrcSetRenderer1i(renderer, "no_such_option", 1), E, "no_such_option"));
  EXPECT_TRUE(is_error(vrcGetRenderer1i(renderer, "no_such_option", &v), E, "no_such_option"));
  float f = 0;
  EXPECT_TRUE(is_error(vrcSetRenderer1f(renderer, "no_such_option", 1.0f), E, "no_such_option"));
  EXPECT_TRUE(is_error(vrcGetRenderer1f(renderer, "no_such_option", &f), E, "no_such_option"));
  EXPECT_TRUE(is_error(vrcSetRenderer1i(renderer, "spp", 0), E, "spp"));
  EXPECT_TRUE(is_error(vrcSetRenderer1i(renderer, "max_scatter", -2), E, "max_scatter"));
  EXPECT_TRUE(is_error(vrcSetRenderer1i(renderer, "max_depth", 0), E, "max_depth"));
  EXPECT_TRUE(is_error(vrcSetRenderer1i(renderer, "rr_depth", 0), E, "rr_depth"));
  EXPECT_TRUE(is_error(vrcSetRenderer1f(renderer, "spp", std::nanf("")), E, "not finite"));
  EXPECT_TRUE(is_error(vrcSetRenderer1i(renderer, nullptr, 1), E, "name is NULL"));
  EXPECT_TRUE(is_error(vrcGetRenderer1i(renderer, "spp", nullptr), E, "value is NULL"));
  // Failed sets changed nothing.
  EXPECT_EQ(vrcGetRenderer1i(renderer, "spp", &v), VRC_ERROR_NONE);
  EXPECT_EQ(v, 3);
  vrcReleaseRenderer(renderer);
}

TEST_F(Api, UnknownIntegratorIsRefused) {
  EXPECT_EQ(vrcNewRenderer(device, "photon-soup"), nullptr);
  EXPECT_TRUE(pending_error(VRC_ERROR_INVALID_ARGUMENT, "photon-soup"));
  EXPECT_EQ(vrcNewRenderer(device, nullptr), nullptr);
  EXPECT_TRUE(pending_error(VRC_ERROR_INVALID_ARGUMENT, "integrator is NULL"));
}

namespace {
struct CallbackLog {
  int calls = 0;
  VRCError last = VRC_ERROR_NONE;
  std::string message;
};
void log_error(void* user, VRCError code, const char* message) {
  auto* log = static_cast<CallbackLog*>(user);
  log->calls++;
  log->last = code;
  log->message = message ? message : "";
}
}  // namespace

TEST_F(Api, ErrorFunctionIsCalledOncePerError) {
  CallbackLog log;
  ASSERT_EQ(vrcSetDeviceErrorFunction(device, log_error, &log), VRC_ERROR_NONE);
  VRCScene scene = vrcNewScene(device);
  ASSERT_NE(scene, nullptr);
  EXPECT_EQ(log.calls, 0);
  EXPECT_EQ(vrcSceneSetCamera(scene, kOrigin, kTarget, kUp, 45, 0, 8), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(log.calls, 1);
  EXPECT_EQ(log.last, VRC_ERROR_INVALID_ARGUMENT);
  const char* message = nullptr;
  EXPECT_EQ(vrcGetError(device, &message), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(log.message, message);
  EXPECT_EQ(vrcSceneLoadString(scene, "[", nullptr), VRC_ERROR_PARSE);
  EXPECT_EQ(log.calls, 2);
  EXPECT_EQ(log.last, VRC_ERROR_PARSE);
  // Calls that succeed, and errors with no device to attribute them to, do not call it.
  EXPECT_EQ(vrcSceneSetCamera(scene, kOrigin, kTarget, kUp, 45, 8, 8), VRC_ERROR_NONE);
  EXPECT_EQ(vrcCommitScene(nullptr), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(log.calls, 2);
  // Removed: no more calls.
  ASSERT_EQ(vrcSetDeviceErrorFunction(device, nullptr, nullptr), VRC_ERROR_NONE);
  EXPECT_EQ(vrcSceneSetCamera(scene, kOrigin, kTarget, kUp, 45, 0, 8), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(log.calls, 2);
  clear_error();
  vrcReleaseScene(scene);
}

namespace {
cl_uint refcount(cl_context c) {
  cl_uint n = 0;
  EXPECT_EQ(clGetContextInfo(c, CL_CONTEXT_REFERENCE_COUNT, sizeof(n), &n, nullptr), CL_SUCCESS);
  return n;
}
cl_uint refcount(cl_command_queue q) {
  cl_uint n = 0;
  EXPECT_EQ(clGetCommandQueueInfo(q, CL_QUEUE_REFERENCE_COUNT, sizeof(n), &n, nullptr), CL_SUCCESS);
  return n;
}
}  // namespace

TEST(ApiInterop, TheCallersContextOutlivesTheVrcDevice) {
  clear_error();
  ClObjects cl;
  ASSERT_NE(cl.queue, nullptr);
  const cl_uint context_refs = refcount(cl.context), queue_refs = refcount(cl.queue);
  VRCDevice device = vrcNewDeviceFromCL(cl.context, cl.device, cl.queue);
  ASSERT_NE(device, nullptr) << last_message();
  EXPECT_STREQ(vrcGetDeviceString(device, "spec"), "interop");
  EXPECT_GT(refcount(cl.context), context_refs);
  EXPECT_GT(refcount(cl.queue), queue_refs);
  // vrc works on it.
  VRCScene scene = make_tiny_scene(device);
  vrcReleaseScene(scene);
  vrcReleaseDevice(device);
  EXPECT_TRUE(no_error());
  // vrc dropped exactly its own references; the caller's objects still work.
  EXPECT_EQ(refcount(cl.context), context_refs);
  EXPECT_EQ(refcount(cl.queue), queue_refs);
  EXPECT_EQ(clFinish(cl.queue), CL_SUCCESS);
}

TEST(ApiInterop, MismatchedObjectsAreRefused) {
  clear_error();
  ClObjects a, b;
  ASSERT_NE(a.queue, nullptr);
  ASSERT_NE(b.queue, nullptr);
  const cl_uint a_refs = refcount(a.context), b_refs = refcount(b.context), queue_refs = refcount(a.queue);
  EXPECT_EQ(vrcNewDeviceFromCL(b.context, a.device, a.queue), nullptr);
  EXPECT_TRUE(pending_error(VRC_ERROR_INVALID_ARGUMENT, "does not belong to the given context"));
  EXPECT_EQ(vrcNewDeviceFromCL(a.context, a.device, nullptr), nullptr);
  EXPECT_TRUE(pending_error(VRC_ERROR_INVALID_ARGUMENT, "queue is NULL"));
  EXPECT_EQ(vrcNewDeviceFromCL(a.context, nullptr, a.queue), nullptr);
  EXPECT_TRUE(pending_error(VRC_ERROR_INVALID_ARGUMENT, "device is NULL"));
  // Nothing was retained by the failed calls.
  EXPECT_EQ(refcount(a.context), a_refs);
  EXPECT_EQ(refcount(b.context), b_refs);
  EXPECT_EQ(refcount(a.queue), queue_refs);
}

namespace {
struct ProgressLog {
  int calls = 0;
  double last = -1;
  bool in_range = true;
  bool monotonic = true;
  bool cancel = false;
  VRCRenderer renderer = nullptr;
  VRCError reentrant = VRC_ERROR_NONE;
};
bool on_progress(void* user, double p) {
  auto* log = static_cast<ProgressLog*>(user);
  log->calls++;
  if (!(p >= 0.0 && p <= 1.0)) log->in_range = false;
  if (p < log->last) log->monotonic = false;
  log->last = p;
  if (log->renderer) {
    int spp = 0;
    log->reentrant = vrcGetRenderer1i(log->renderer, "spp", &spp);
    vrcGetError(nullptr, nullptr);
  }
  return !log->cancel;
}
}  // namespace

TEST_F(Api, RendersATinyScene) {
  VRCScene scene = make_tiny_scene(device);
  VRCRenderer renderer = vrcNewRenderer(device, "pt");
  ASSERT_NE(renderer, nullptr);
  ASSERT_EQ(vrcSetRendererScene(renderer, scene), VRC_ERROR_NONE);
  ASSERT_EQ(vrcSetRenderer1i(renderer, "spp", 4), VRC_ERROR_NONE);
  ProgressLog progress;
  ASSERT_EQ(vrcSetRendererProgressFunction(renderer, on_progress, &progress), VRC_ERROR_NONE);
  ASSERT_EQ(vrcRender(renderer), VRC_ERROR_NONE) << last_message();
  EXPECT_GE(progress.calls, 1);
  EXPECT_TRUE(progress.in_range);
  EXPECT_TRUE(progress.monotonic);

  int w = 0, h = 0;
  ASSERT_EQ(vrcGetFramebufferSize(renderer, &w, &h), VRC_ERROR_NONE);
  EXPECT_EQ(w, 16);
  EXPECT_EQ(h, 16);
  std::vector<float> rgb(3 * 16 * 16, -1.0f);
  EXPECT_TRUE(is_error(vrcGetFramebuffer(renderer, rgb.data(), rgb.size() - 1), VRC_ERROR_INVALID_ARGUMENT, "needs"));
  EXPECT_EQ(rgb[0], -1.0f);  // a failed call wrote nothing
  ASSERT_EQ(vrcGetFramebuffer(renderer, rgb.data(), rgb.size()), VRC_ERROR_NONE);
  double sum = 0;
  for (float v : rgb) {
    ASSERT_TRUE(std::isfinite(v));
    EXPECT_GE(v, 0.0f);
    sum += v;
  }
  EXPECT_GT(sum, 0.0);
  const char* stats = vrcGetRendererStats(renderer);
  ASSERT_NE(stats, nullptr);
  EXPECT_EQ(stats[0], '{');

  // The renderer follows the scene's latest commit without another vrcSetRendererScene.
  ASSERT_EQ(vrcSceneSetCamera(scene, kOrigin, kTarget, kUp, 50.0f, 8, 4), VRC_ERROR_NONE);
  ASSERT_EQ(vrcCommitScene(scene), VRC_ERROR_NONE);
  ASSERT_EQ(vrcRender(renderer), VRC_ERROR_NONE);
  ASSERT_EQ(vrcGetFramebufferSize(renderer, &w, &h), VRC_ERROR_NONE);
  EXPECT_EQ(w, 8);
  EXPECT_EQ(h, 4);

  // A call on the renderer from its own progress function is refused, not a deadlock.
  progress = ProgressLog();
  progress.renderer = renderer;
  ASSERT_EQ(vrcRender(renderer), VRC_ERROR_NONE);
  EXPECT_EQ(progress.reentrant, VRC_ERROR_INVALID_OPERATION);

  // Cancelling.
  progress = ProgressLog();
  progress.cancel = true;
  EXPECT_TRUE(is_error(vrcRender(renderer), VRC_ERROR_CANCELLED, ""));

  EXPECT_EQ(vrcSetRendererProgressFunction(renderer, nullptr, nullptr), VRC_ERROR_NONE);
  vrcReleaseScene(scene);
  vrcReleaseRenderer(renderer);
}

TEST_F(Api, ConcurrentUseOfOneDevice) {
  VRCScene shared = make_tiny_scene(device);
  std::atomic<int> failures{0};
  auto worker = [&](int seed) {
    VRCScene own = make_tiny_scene(device, 8, 8);
    VRCRenderer renderer = vrcNewRenderer(device, "pt");
    for (int i = 0; i < 200; ++i) {  // retain/release racing with the other thread
      vrcRetainScene(shared);
      vrcReleaseScene(shared);
    }
    bool ok = renderer && vrcSetRenderer1i(renderer, "spp", 2) == VRC_ERROR_NONE &&
              vrcSetRenderer1i(renderer, "seed", seed) == VRC_ERROR_NONE &&
              vrcSetRendererScene(renderer, seed % 2 ? own : shared) == VRC_ERROR_NONE &&
              vrcRender(renderer) == VRC_ERROR_NONE;
    if (!ok) {
      ADD_FAILURE() << last_message();
      failures++;
    }
    vrcReleaseRenderer(renderer);
    vrcReleaseScene(own);
    if (vrcGetError(nullptr, nullptr) != VRC_ERROR_NONE) failures++;
  };
  std::thread a(worker, 1), b(worker, 2), c(worker, 3);
  a.join();
  b.join();
  c.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(vrcCommitScene(shared), VRC_ERROR_NONE);  // still alive: one reference left
  vrcReleaseScene(shared);
  EXPECT_TRUE(no_error());
}

TEST(ApiImages, WriteAndReadBack) {
  clear_error();
  std::string pattern = (fs::temp_directory_path() / "vrc-test-api-XXXXXX").string();
  const fs::path dir = mkdtemp(&pattern[0]);
  const std::string exr = (dir / "img.exr").string(), png = (dir / "img.png").string();
  std::vector<float> rgb = {0.0f, 0.25f, 0.5f, 1.0f, 2.0f, 4.0f};  // 2x1
  ASSERT_EQ(vrcWriteImage(exr.c_str(), rgb.data(), 2, 1), VRC_ERROR_NONE) << last_message();
  ASSERT_EQ(vrcWriteImage(png.c_str(), rgb.data(), 2, 1), VRC_ERROR_NONE);
  EXPECT_TRUE(fs::file_size(png) > 0);
  int w = 0, h = 0;
  ASSERT_EQ(vrcReadImage(exr.c_str(), nullptr, 0, &w, &h), VRC_ERROR_NONE);
  EXPECT_EQ(w, 2);
  EXPECT_EQ(h, 1);
  std::vector<float> back(6, -1.0f);
  EXPECT_TRUE(is_error(vrcReadImage(exr.c_str(), back.data(), 5, &w, &h), VRC_ERROR_INVALID_ARGUMENT, "needs 6"));
  ASSERT_EQ(vrcReadImage(exr.c_str(), back.data(), back.size(), &w, &h), VRC_ERROR_NONE);
  EXPECT_EQ(back, rgb);

  const VRCError E = VRC_ERROR_INVALID_ARGUMENT;
  EXPECT_TRUE(is_error(vrcWriteImage((dir / "img.tiff").string().c_str(), rgb.data(), 2, 1), E, ".tiff"));
  EXPECT_TRUE(is_error(vrcWriteImage(exr.c_str(), nullptr, 2, 1), E, "rgb is NULL"));
  EXPECT_TRUE(is_error(vrcWriteImage(exr.c_str(), rgb.data(), 0, 1), E, "size"));
  rgb[3] = std::nanf("");
  const std::string nan_exr = (dir / "nan.exr").string();
  EXPECT_TRUE(is_error(vrcWriteImage(nan_exr.c_str(), rgb.data(), 2, 1), E, "non-finite"));
  EXPECT_FALSE(fs::exists(nan_exr));
  EXPECT_TRUE(is_error(vrcReadImage((dir / "missing.exr").string().c_str(), nullptr, 0, &w, &h), VRC_ERROR_IO, ""));
  fs::remove_all(dir);
}

TEST_F(Api, SceneCameraReadsBackWhatWasSet) {
  // vrcGetSceneCamera (vrc-render --size keeps a file's camera and changes its resolution).
  VRCScene scene = make_tiny_scene(device, 24, 12);
  float origin[3], target[3], up[3], fov = 0.0f;
  int w = 0, h = 0;
  ASSERT_EQ(vrcGetSceneCamera(scene, origin, target, up, &fov, &w, &h), VRC_ERROR_NONE);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(origin[k], kOrigin[k]);
    EXPECT_EQ(target[k], kTarget[k]);
    EXPECT_EQ(up[k], kUp[k]);
  }
  EXPECT_EQ(fov, 50.0f);
  EXPECT_EQ(w, 24);
  EXPECT_EQ(h, 12);
  EXPECT_EQ(vrcGetSceneCamera(scene, nullptr, nullptr, nullptr, nullptr, &w, nullptr), VRC_ERROR_NONE);  // any may be NULL
  EXPECT_EQ(w, 24);
  EXPECT_NE(vrcGetSceneCamera(nullptr, origin, target, up, &fov, &w, &h), VRC_ERROR_NONE);
  vrcGetError(nullptr, nullptr);
  vrcReleaseScene(scene);
}
