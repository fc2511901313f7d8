// The reference path tracer against Mitsuba 3 (volpath) on the validation scenes (tests/data/README.md
// lists them: the first four, and five of the kinds users write — a floor lit through a fog box, a
// dense block, 16 lights in thin fog around the camera, a closed box with a g = 0.7 medium, an area
// light outside a medium; a fog box and a sphere on a floor under a constant environment, env_fog).
// References: tests/data/<scene>.exr, made by scripts/make_references.py (see tests/data/README.md).
//
// Thresholds, derived from the sample counts. pt renders the scene as two independent halves
// (N/2 spp each, different seeds). For an unbiased estimator the relMSE between the halves is twice
// the variance of one half, i.e. 4 var(full) where full = their average: var(full) = relMSE(h0,h1)/4.
// The reference's own variance comes from its JSON (relmse_reference, measured the same way). With no
// bias, E[relMSE(full, ref)] = var(full) + var(ref); the test allows 1.5x that plus 1e-5 (the
// fluctuation of a mean over 4096 pixels is a few percent of it) so any systematic difference of a
// few percent per pixel fails. Means: per channel within 2 %.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include "device/device.h"
#include "io/image_io.h"
#include "render_image.h"
#include "reference/image_metrics.h"
#include "render/renderer.h"
#include "scene/device_scene.h"
#include "scene/scene.h"

using namespace vrc;

namespace {

struct Case {
  const char* scene;
  int spp;
};

class MitsubaAgreement : public ::testing::TestWithParam<Case> {};

TEST_P(MitsubaAgreement, PathTracerMatchesMitsubaVolpath) {
  const Case c = GetParam();
  const std::string root = VRC_SOURCE_DIR;
  int w = 0, h = 0;
  std::vector<float> ref;
  read_exr(root + "/tests/data/" + c.scene + ".exr", w, h, ref);
  std::ifstream meta_file(root + "/tests/data/" + c.scene + "_reference.json");
  ASSERT_TRUE(meta_file.good());
  nlohmann::json meta = nlohmann::json::parse(meta_file);
  const double var_ref = meta.at("relmse_reference").get<double>();

  static std::shared_ptr<Device> device = Device::create("");
  Scene s;
  load_scene_file(s, root + "/tests/scenes/" + c.scene + ".json");
  auto scene = std::make_shared<DeviceScene>(device, s);
  ASSERT_EQ(scene->info().width, w);
  ASSERT_EQ(scene->info().height, h);
  const auto half = test::pt_halves(device, scene, c.spp, 1000);
  std::vector<float> full(ref.size());
  for (size_t i = 0; i < full.size(); ++i) full[i] = 0.5f * (half[0][i] + half[1][i]);
  const double var_full = rel_mse(half[0], half[1]) / 4.0;
  const double e = rel_mse(full, ref), bound = 1.5 * (var_full + var_ref) + 1e-5;
  double mean_pt[3] = {0, 0, 0}, mean_ref[3] = {0, 0, 0};
  for (size_t i = 0; i < full.size(); ++i) {
    mean_pt[i % 3] += full[i];
    mean_ref[i % 3] += ref[i];
  }
  std::cout << "[ mitsuba ] " << c.scene << ": relMSE " << e << " (bound " << bound << ", var pt " << var_full
            << ", var ref " << var_ref << "), mean ratio " << mean_pt[0] / mean_ref[0] << " "
            << mean_pt[1] / mean_ref[1] << " " << mean_pt[2] / mean_ref[2] << "\n";
  RecordProperty("relMSE", std::to_string(e));
  EXPECT_LT(e, bound);
  for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(mean_pt[ch] / mean_ref[ch], 1.0, 0.02) << "channel " << ch;
}

INSTANTIATE_TEST_SUITE_P(Scenes, MitsubaAgreement,
                         ::testing::Values(Case{"fog_point", 256}, Case{"spot_sphere", 512}, Case{"cornell_aniso", 256},
                                           Case{"camera_in_fog", 256}, Case{"spot_fog_floor", 256},
                                           Case{"dense_block", 128}, Case{"many_lights_fog", 128},
                                           Case{"cornell_box_g07", 128}, Case{"area_outside", 256},
                                           Case{"smoke_point", 256}, Case{"smoke_box_area", 256},
                                           Case{"backscatter_fog", 256}, Case{"spot_forward_fog", 256},
                                           Case{"env_fog", 256}),
                         [](const ::testing::TestParamInfo<Case>& info) { return std::string(info.param.scene); });

}  // namespace
