// The complete radiance-cache integrator at its defaults against the Mitsuba 3 references of the
// validation scenes (the first four and five of the kinds users write, tests/data/README.md; env_fog
// under Mitsuba's constant emitter).
//
// Bound, from the sample counts: rc is rendered as two halves with different seeds; their relMSE is
// 4 var(full) (see test_mitsuba_agreement.cpp), the reference's variance comes from its JSON. An
// unbiased renderer would give E[relMSE] = var(rc) + var(ref); rc's caches are biased by design
// (extrapolation within the tolerance), so the bound adds 0.002 (a 4.5 % error per pixel in RMS)
// to 1.5 x the noise. Means: per channel within 2 %, all channels together within 1.5 %.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include "device/device.h"
#include "io/image_io.h"
#include "reference/image_metrics.h"
#include "render/renderer.h"
#include "scene/device_scene.h"
#include "scene/scene.h"

using namespace vrc;

namespace {

class RcMitsubaAgreement : public ::testing::TestWithParam<const char*> {};

// Options a scene needs beyond the defaults. spot_forward_fog (a spot seen through g = 0.8 fog):
// multiple scattering is a third of its image, held by a few hundred records, whose noise at 256
// walks each moved the image mean by +-4 % between seeds (SH order 8: 1024 walks, mean +1.7 %,
// relMSE 0.0071; 2048 walks, +1.0 %, 0.0055).
std::map<std::string, int> scene_options(const std::string& name) {
  if (name == "spot_forward_fog") return {{"record_samples_ms", 2048}};
  return {};
}

TEST_P(RcMitsubaAgreement, CompleteRadianceCacheMatchesMitsubaVolpath) {
  const std::string root = VRC_SOURCE_DIR, name = GetParam();
  int w = 0, h = 0;
  std::vector<float> ref;
  read_exr(root + "/tests/data/" + name + ".exr", w, h, ref);
  std::ifstream meta_file(root + "/tests/data/" + name + "_reference.json");
  ASSERT_TRUE(meta_file.good());
  const double var_ref = nlohmann::json::parse(meta_file).at("relmse_reference").get<double>();

  static std::shared_ptr<Device> device = Device::create("");
  Scene s;
  load_scene_file(s, root + "/tests/scenes/" + name + ".json");
  auto scene = std::make_shared<DeviceScene>(device, s);
  std::vector<float> half[2];
  std::string stats;
  for (int k = 0; k < 2; ++k) {
    Renderer r(device, "rc");
    r.set_int("spp", 8);
    r.set_int("seed", 77 + k);
    for (const auto& [option, value] : scene_options(name)) r.set_int(option, value);
    r.set_scene(scene);
    r.render();
    half[k] = r.framebuffer();
    stats = r.stats_json();
  }
  std::vector<float> full(ref.size());
  for (size_t i = 0; i < full.size(); ++i) full[i] = 0.5f * (half[0][i] + half[1][i]);
  const double var_rc = rel_mse(half[0], half[1]) / 4.0;
  const double e = rel_mse(full, ref), bound = 1.5 * (var_rc + var_ref) + 0.002;
  double mean_rc[3] = {0, 0, 0}, mean_ref[3] = {0, 0, 0};
  for (size_t i = 0; i < full.size(); ++i) {
    ASSERT_TRUE(std::isfinite(full[i]));
    mean_rc[i % 3] += full[i];
    mean_ref[i % 3] += ref[i];
  }
  std::cout << "[ rc/mitsuba ] " << name << ": relMSE " << e << " (bound " << bound << ", var rc " << var_rc
            << "), mean ratio " << mean_rc[0] / mean_ref[0] << " " << mean_rc[1] / mean_ref[1] << " "
            << mean_rc[2] / mean_ref[2] << "\n  stats " << stats << "\n";
  RecordProperty("relMSE", std::to_string(e));
  EXPECT_LT(e, bound);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(mean_rc[c] / mean_ref[c], 1.0, 0.02) << "channel " << c;
  EXPECT_NEAR((mean_rc[0] + mean_rc[1] + mean_rc[2]) / (mean_ref[0] + mean_ref[1] + mean_ref[2]), 1.0, 0.015);
}

INSTANTIATE_TEST_SUITE_P(Scenes, RcMitsubaAgreement, ::testing::Values("fog_point", "spot_sphere", "camera_in_fog", "cornell_aniso",
                                                                             "spot_fog_floor", "dense_block", "many_lights_fog",
                                                                             "cornell_box_g07", "area_outside", "smoke_point",
                                                                             "smoke_box_area", "backscatter_fog", "spot_forward_fog",
                                                                             "env_fog"),
                         [](const ::testing::TestParamInfo<const char*>& info) { return std::string(info.param); });

}  // namespace
