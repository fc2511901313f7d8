// The same kernels on two OpenCL implementations: pt, rc and pm images of test scenes rendered on
// PoCL and on Intel's CPU runtime in one process must agree within seed-to-seed noise (image means
// within 1 %, every pixel finite). The runtimes round differently (fused multiply-adds, their
// math libraries), so the paths diverge after a while and only the estimates agree, not the bits.
// Skipped unless both platforms are installed (the ctest label opencl-impls makes Intel's visible:
// tests/opencl_impls.sh).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>
#include "render/renderer.h"
#include "scene/device_scene.h"
#include "scene/scene.h"
#include "scene_builders.h"

using namespace vrc;
using namespace vrc::test;

namespace {

constexpr const char* kPocl = "Portable Computing Language";
constexpr const char* kIntel = "Intel";

struct Render {
  double mean = 0;
  bool finite = true;
  double seconds = 0;
};

Render render_on(const std::shared_ptr<Device>& device, const std::string& scene_file, const std::string& integrator,
                 int size, int spp, int seed) {
  Scene s;
  load_scene_file(s, std::string(VRC_SOURCE_DIR) + "/tests/scenes/" + scene_file);
  s.camera.width = s.camera.height = size;
  auto scene = std::make_shared<DeviceScene>(device, s);
  Renderer r(device, integrator);
  r.set_int("spp", spp);
  r.set_int("seed", seed);
  r.set_scene(scene);
  const auto start = std::chrono::steady_clock::now();
  r.render();
  Render out;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  double sum = 0;
  for (float v : r.framebuffer()) {
    out.finite = out.finite && std::isfinite(v);
    sum += v;
  }
  out.mean = sum / double(r.framebuffer().size());
  return out;
}

class OpenclImpls : public ::testing::TestWithParam<std::tuple<const char*, const char*>> {};

TEST_P(OpenclImpls, ImageMeansAgreeWithinNoise) {
  const std::string pocl_spec = device_of_platform(kPocl), intel_spec = device_of_platform(kIntel);
  if (pocl_spec.empty() || intel_spec.empty())
    GTEST_SKIP() << "needs PoCL and Intel's OpenCL CPU runtime in one process (found: PoCL "
                 << (pocl_spec.empty() ? "no" : pocl_spec) << ", Intel " << (intel_spec.empty() ? "no" : intel_spec)
                 << "); ctest -L opencl-impls runs it with Intel's runtime (docs/opencl-implementations.md)";
  static auto pocl = Device::create(pocl_spec), intel = Device::create(intel_spec);
  const auto [scene, integrator] = GetParam();
  // The same seed on both: the estimates follow the same random numbers and part only where the
  // rounding sends a path another way, so they agree far closer than the seed-to-seed noise that
  // seed 2 shows beside them (up to 7 % for spot_fog_floor's pt at this size).
  const int size = 24, spp = std::string(integrator) == "pt" ? 64 : 16;
  const Render p = render_on(pocl, scene, integrator, size, spp, 1);
  const Render q = render_on(intel, scene, integrator, size, spp, 1);
  const Render p2 = render_on(pocl, scene, integrator, size, spp, 2);  // the noise to compare against
  std::printf("%s %s: mean PoCL %.6g (seed 2: %.6g, ratio %.4f), Intel %.6g, Intel/PoCL %.4f; %.2f s vs %.2f s\n",
              scene, integrator, p.mean, p2.mean, p2.mean / p.mean, q.mean, q.mean / p.mean, p.seconds, q.seconds);
  EXPECT_TRUE(p.finite && q.finite);
  ASSERT_GT(p.mean, 0.0);
  EXPECT_NEAR(q.mean / p.mean, 1.0, 0.01);
}

INSTANTIATE_TEST_SUITE_P(Scenes, OpenclImpls,
                         ::testing::Combine(::testing::Values("fog_point.json", "smoke_point.json",
                                                              "spot_fog_floor.json"),
                                            ::testing::Values("pt", "rc", "pm")),
                         [](const auto& info) {
                           std::string name = std::string(std::get<0>(info.param)) + "_" + std::get<1>(info.param);
                           for (char& c : name)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return name;
                         });

}  // namespace
