// The three scenes written by hand in Mitsuba 3's XML (examples/mitsuba/: a fog box under a spot
// light, a .vol smoke, a closed box with an area light and g = 0.6), read by vrc's Mitsuba loader
// and rendered by pt and rc, against Mitsuba 3's renders of the same files
// (tests/data/mitsuba_xml/, made by scripts/mitsuba_xml_references.py at 4096 spp).
//
// Means per channel within 1.5 % (issue 28). The noise of a mean is far below that: pt's two
// halves here and the reference's halves (its JSON) differ by a few 0.1 %, which the test prints;
// pt's relMSE against the reference is held like tests/test_mitsuba_agreement.cpp's: 1.5 x the two
// variances plus 1e-5, with the reference's (at 32 x pt's samples) bounded by pt's own; rc (biased
// by its caches) by its means only.
#include <gtest/gtest.h>

#include <fstream>
#include <iostream>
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
  int pt_spp;
};

class MitsubaXmlScene : public ::testing::TestWithParam<Case> {};

std::vector<double> channel_means(const std::vector<float>& rgb) {
  std::vector<double> m(3, 0.0);
  for (size_t i = 0; i < rgb.size(); ++i) m[i % 3] += rgb[i];
  for (double& x : m) x /= double(rgb.size() / 3);
  return m;
}

TEST_P(MitsubaXmlScene, MeansWithinOnePointFivePercentOfMitsuba) {
  const Case c = GetParam();
  const std::string root = VRC_SOURCE_DIR;
  int w = 0, h = 0;
  std::vector<float> ref;
  read_exr(root + "/tests/data/mitsuba_xml/" + c.scene + ".exr", w, h, ref);
  std::ifstream meta_file(root + "/tests/data/mitsuba_xml/" + std::string(c.scene) + "_reference.json");
  ASSERT_TRUE(meta_file.good());
  const nlohmann::json meta = nlohmann::json::parse(meta_file);
  const std::vector<double> ref_mean = channel_means(ref);

  static std::shared_ptr<Device> device = Device::create("");
  Scene s;
  load_scene_file(s, root + "/examples/mitsuba/" + c.scene + ".xml");
  auto scene = std::make_shared<DeviceScene>(device, s);
  ASSERT_EQ(scene->info().width, w);
  ASSERT_EQ(scene->info().height, h);

  const auto half = test::pt_halves(device, scene, c.pt_spp, 2000);
  std::vector<float> pt(ref.size());
  for (size_t i = 0; i < pt.size(); ++i) pt[i] = 0.5f * (half[0][i] + half[1][i]);
  Renderer rc(device, "rc");
  rc.set_scene(scene);
  rc.render();
  const std::vector<double> pt_mean = channel_means(pt), rc_mean = channel_means(rc.framebuffer()),
                            h0 = channel_means(half[0]), h1 = channel_means(half[1]);
  const double var_pt = rel_mse(half[0], half[1]) / 4.0, e = rel_mse(pt, ref);
  std::cout << "[ mitsuba xml ] " << c.scene << " (Mitsuba " << meta.at("spp").get<int>() << " spp, pt " << c.pt_spp
            << " spp, rc defaults): relMSE pt " << e << " (var " << var_pt << ")\n";
  for (int ch = 0; ch < 3; ++ch) {
    const double ref_halves = meta.at("mean_rgb_half0")[ch].get<double>() / meta.at("mean_rgb_half1")[ch].get<double>();
    std::cout << "    channel " << ch << ": Mitsuba " << ref_mean[ch] << " (halves ratio " << ref_halves
              << "), pt / Mitsuba " << pt_mean[ch] / ref_mean[ch] << " (halves ratio " << h0[ch] / h1[ch]
              << "), rc / Mitsuba " << rc_mean[ch] / ref_mean[ch] << "\n";
    EXPECT_NEAR(pt_mean[ch] / ref_mean[ch], 1.0, 0.015) << "pt, channel " << ch;
    EXPECT_NEAR(rc_mean[ch] / ref_mean[ch], 1.0, 0.015) << "rc, channel " << ch;
  }
  EXPECT_LT(e, 1.5 * (2.0 * var_pt) + 1e-5) << "pt's relMSE against Mitsuba's render";
}

INSTANTIATE_TEST_SUITE_P(Scenes, MitsubaXmlScene,
                         ::testing::Values(Case{"spot_fog_box", 512}, Case{"smoke_vol", 128}, Case{"cornell_haze", 128}),
                         [](const ::testing::TestParamInfo<Case>& info) { return std::string(info.param.scene); });

}  // namespace
