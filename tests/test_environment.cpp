// The test binary's global environment. Kernel warnings are errors (VRC_KERNEL_WERROR=1, unless
// the caller set it), so every kernel stays warning-free on every implementation the tests run on.
// With $VRC_TEST_PLATFORM set (the ctest label opencl-impls), every test runs on that OpenCL
// platform; when no installed platform has that name, all of them are skipped, with the reason,
// instead of failing on a missing runtime.
#include <gtest/gtest.h>

#include <stdlib.h>

#include <cstdlib>
#include <string>
#include "scene_builders.h"

namespace {

class PlatformEnvironment : public ::testing::Environment {
 public:
  void SetUp() override {
    setenv("VRC_KERNEL_WERROR", "1", 0);
    const char* platform = std::getenv("VRC_TEST_PLATFORM");
    if (!platform || !*platform) return;
    if (vrc::test::device_of_platform(platform).empty())
      GTEST_SKIP() << "no OpenCL platform named '" << platform
                   << "' is installed (Intel's CPU runtime: scripts/install-deps.sh puts it in a venv; "
                      "docs/opencl-implementations.md)";
    std::printf("VRC_TEST_PLATFORM=%s: the tests run on %s / %s\n", platform,
                vrc::test::shared_device()->platform().c_str(), vrc::test::shared_device()->name().c_str());
  }
};

const ::testing::Environment* const kEnvironment = ::testing::AddGlobalTestEnvironment(new PlatformEnvironment);

}  // namespace
