// Failure paths (docs/robustness.md): a kernel that does not build, an allocation the device
// refuses and a cancelled render each end in an error code, leave the device, scene and renderer
// usable, and leak nothing: resident memory stays flat over many failures (after a warm-up).
#include <gtest/gtest.h>

#include <unistd.h>
#include <cstdio>
#include <string>
#include "api/error.h"
#include "device/device.h"
#include "render/renderer.h"
#include "scene/device_scene.h"
#include "scene_builders.h"

using namespace vrc;
using namespace vrc::test;

namespace {

// Under AddressSanitizer freed memory stays resident in its quarantine, so resident memory says
// nothing there; LeakSanitizer checks those builds for leaks at exit instead (scripts/sanitize.sh).
#if defined(__SANITIZE_ADDRESS__)
constexpr double kSlackMiB = 1e9;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr double kSlackMiB = 1e9;
#else
constexpr double kSlackMiB = 0.0;
#endif
#else
constexpr double kSlackMiB = 0.0;
#endif

double resident_mib() {
  long pages = 0, resident = 0;
  FILE* f = std::fopen("/proc/self/statm", "r");
  if (!f) return 0.0;
  if (std::fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
  std::fclose(f);
  return double(resident) * double(sysconf(_SC_PAGESIZE)) / (1 << 20);
}

VRCError code_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.code;
  }
  return VRC_ERROR_NONE;
}

std::shared_ptr<DeviceScene> fog_scene() {
  Scene s;
  s.camera.width = s.camera.height = 8;
  add_medium(s, make_box(vec3(-1.0f), vec3(1.0f)), vec3(0.5f), vec3(0.9f), 0.0f);
  Light l;
  l.position = vec3(0.2f, 0.5f, 0.1f);
  l.intensity = vec3(2.0f);
  s.lights.push_back(l);
  return std::make_shared<DeviceScene>(shared_device(), s);
}

std::vector<float> render(const std::shared_ptr<DeviceScene>& scene, const char* integrator) {
  Renderer r(shared_device(), integrator);
  r.set_int("spp", 2);
  r.set_scene(scene);
  r.render();
  return r.framebuffer();
}

}  // namespace

TEST(FailurePaths, AKernelThatDoesNotBuildIsAnErrorAndTheDeviceStaysUsable) {
  Device& d = *shared_device();
  auto scene = fog_scene();
  const std::vector<float> before = render(scene, "pt");
  double warm = 0.0;
  for (int i = 0; i < 40; ++i) {
    // A different source each time: no cache can answer it.
    const std::string source = "__kernel void broken_" + std::to_string(i) + "(__global float* x) { x[0] = ; }";
    std::string message;
    try {
      d.program_from_source(source, "", "broken kernel");
      ADD_FAILURE() << "a kernel with a syntax error built";
    } catch (const Error& e) {
      message = e.what();
      EXPECT_NE(e.code, VRC_ERROR_NONE);
    }
    EXPECT_NE(message.find("broken kernel"), std::string::npos) << message;
    if (i == 9) warm = resident_mib();
  }
  std::printf("[ failures ] 30 failed builds: resident %+.2f MiB\n", resident_mib() - warm);
  EXPECT_LT(resident_mib() - warm, 16.0 + kSlackMiB) << "30 failed builds";
  EXPECT_EQ(render(scene, "pt"), before);
}

TEST(FailurePaths, AnAllocationTheDeviceRefusesIsOutOfMemoryAndNothingLeaks) {
  Device& d = *shared_device();
  const unsigned long long largest = d.max_allocation();
  ASSERT_GT(largest, 0ull);
  auto scene = fog_scene();
  const std::vector<float> before = render(scene, "rc");
  double warm = 0.0;
  for (int i = 0; i < 200; ++i) {
    EXPECT_EQ(code_of([&] { Buffer b(d, size_t(largest) * 2 + 4096); }), VRC_ERROR_OUT_OF_MEMORY);
    if (i == 19) warm = resident_mib();
  }
  std::printf("[ failures ] 180 refused allocations: resident %+.2f MiB\n", resident_mib() - warm);
  EXPECT_LT(resident_mib() - warm, 4.0 + kSlackMiB) << "180 refused allocations";
  EXPECT_EQ(render(scene, "rc"), before);
}

TEST(FailurePaths, ACancelledRenderLeavesTheRendererUsableAndLeaksNothing) {
  auto scene = fog_scene();
  for (const char* integrator : {"pt", "rc", "pm"}) {
    const std::vector<float> fresh = render(scene, integrator);
    Renderer r(shared_device(), integrator);
    r.set_int("spp", 2);
    r.set_scene(scene);
    double warm = 0.0;
    for (int i = 0; i < 30; ++i) {
      // Cancelled at the first progress report, or later: every stage's exit is taken.
      int calls = 0;
      const int stop_at = i % 4;
      r.set_progress([&](double) { return calls++ < stop_at; });
      const VRCError code = code_of([&] { r.render(); });
      EXPECT_TRUE(code == VRC_ERROR_CANCELLED || code == VRC_ERROR_NONE) << integrator << " " << code;
      if (i == 9) warm = resident_mib();
    }
    std::printf("[ failures ] %s, 20 cancelled renders: resident %+.2f MiB\n", integrator, resident_mib() - warm);
    EXPECT_LT(resident_mib() - warm, 16.0 + kSlackMiB) << integrator << ": 20 cancelled renders";
    r.set_progress(nullptr);
    r.render();
    EXPECT_EQ(r.framebuffer(), fresh) << integrator << ": a render after the cancellations";
  }
}
