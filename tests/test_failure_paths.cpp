// Failure paths (docs/robustness.md): a kernel that does not build, an allocation the device
// refuses and a cancelled render each end in an error code, leave the device, scene and renderer
// usable, and leak nothing: the live heap stays flat over many failures (after a warm-up).
#include <gtest/gtest.h>

#include <malloc.h>
#include <unistd.h>
#include <cstdio>
#include <string>
#include "core/error.h"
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

// Bytes the host heap holds for live allocations (PoCL's CPU buffers included): what a leak grows.
// Resident memory also counts the freed pages glibc keeps for reuse, and how many it keeps after a
// pm render (whose photon arrays are tens of MiB) depends on which thread freed what: over 20
// cancelled pm renders it went from -3 to +17 MiB between runs with the live heap flat.
double heap_mib() {
  const struct mallinfo2 m = mallinfo2();
  return double(m.uordblks + m.hblkhd) / (1 << 20);
}

// Memory at a warm-up point; grown() checks what came after it. The live heap is the leak check;
// resident memory only catches what bypasses malloc (a driver's own mappings), with room for the
// allocator's retained pages.
struct Footprint {
  double heap = heap_mib(), resident = resident_mib();
  void expect_flat_since(const std::string& what, double heap_slack_mib) const {
    const double dheap = heap_mib() - heap, dresident = resident_mib() - resident;
    std::printf("[ failures ] %s: live heap %+.3f MiB, resident %+.2f MiB\n", what.c_str(), dheap, dresident);
    EXPECT_LT(dheap, heap_slack_mib + kSlackMiB) << what << ": the live heap grew";
    EXPECT_LT(dresident, 64.0 + kSlackMiB) << what << ": resident memory grew";
  }
};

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
  Footprint warm;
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
    if (i == 9) warm = Footprint();
  }
  warm.expect_flat_since("30 failed builds", 1.0);
  EXPECT_EQ(render(scene, "pt"), before);
}

TEST(FailurePaths, AnAllocationTheDeviceRefusesIsOutOfMemoryAndNothingLeaks) {
  Device& d = *shared_device();
  const unsigned long long largest = d.max_allocation();
  ASSERT_GT(largest, 0ull);
  auto scene = fog_scene();
  const std::vector<float> before = render(scene, "rc");
  Footprint warm;
  for (int i = 0; i < 200; ++i) {
    EXPECT_EQ(code_of([&] { Buffer b(d, size_t(largest) * 2 + 4096); }), VRC_ERROR_OUT_OF_MEMORY);
    if (i == 19) warm = Footprint();
  }
  warm.expect_flat_since("180 refused allocations", 0.25);
  EXPECT_EQ(render(scene, "rc"), before);
}

TEST(FailurePaths, ACancelledRenderLeavesTheRendererUsableAndLeaksNothing) {
  auto scene = fog_scene();
  for (const char* integrator : {"pt", "rc", "pm"}) {
    const std::vector<float> fresh = render(scene, integrator);
    Renderer r(shared_device(), integrator);
    r.set_int("spp", 2);
    r.set_scene(scene);
    Footprint warm;
    for (int i = 0; i < 30; ++i) {
      // Cancelled at the first progress report, or later: every stage's exit is taken.
      int calls = 0;
      const int stop_at = i % 4;
      r.set_progress([&](double) { return calls++ < stop_at; });
      const VRCError code = code_of([&] { r.render(); });
      EXPECT_TRUE(code == VRC_ERROR_CANCELLED || code == VRC_ERROR_NONE) << integrator << " " << code;
      if (i == 9) warm = Footprint();
    }
    warm.expect_flat_since(std::string(integrator) + ", 20 cancelled renders", 1.0);
    r.set_progress(nullptr);
    r.render();
    EXPECT_EQ(r.framebuffer(), fresh) << integrator << ": a render after the cancellations";
  }
}
