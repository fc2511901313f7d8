// The constant environment (light "constant"): what a ray that leaves the scene sees, the white
// furnace (a scene that absorbs nothing, under a constant L, is L everywhere), an absorbing slab's
// exact transmittance, single scattering at a fog ball's centre (analytic, FP32 against FP64), pt
// against pm and rc on a fog scene, and the scenes the loader refuses.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include "core/error.h"
#include "reference/single_scatter_fp64.h"
#include "render/single_scatter.h"
#include "render_image.h"
#include "scene/scene.h"

using namespace vrc;

namespace {

// Per-channel mean of rows [r0, r1) and columns [c0, c1) of a square image.
vec3 channel_mean(const test::Image& im, int r0, int r1, int c0, int c1) {
  double sum[3] = {0, 0, 0};
  for (int r = r0; r < r1; ++r)
    for (int c = c0; c < c1; ++c)
      for (int k = 0; k < 3; ++k) sum[k] += im.rgb[3 * (size_t(r) * im.size + c) + k];
  const double n = double(r1 - r0) * (c1 - c0);
  return vec3(float(sum[0] / n), float(sum[1] / n), float(sum[2] / n));
}

const vec3 kSky(0.5f, 1.0f, 2.0f);
const char* kSkyLight = R"("lights": [{"type": "constant", "radiance": [0.5, 1.0, 2.0]}])";

}  // namespace

// Nothing in view: every pixel is exactly the environment's radiance (no MIS weight on a camera ray).
TEST(ConstantEnvironment, AnEmptyViewIsTheRadiance) {
  const test::Image im =
      test::render(test::scene_from(std::string("{") + kSkyLight + "}", 8), "pt", {{"spp", 2}});
  for (size_t i = 0; i < im.rgb.size(); ++i) ASSERT_EQ(im.rgb[i], kSky[int(i % 3)]) << i;
}

// The white furnace: a diffuse albedo-1 sphere and an albedo-1 fog ball side by side (the ball
// anisotropic, so phase sampling and NEE both carry weight) under a constant L: every pixel is L.
// pt is unbiased: its mean per channel within 1 %; pm (photons) and rc (records) within 3 %.
TEST(ConstantEnvironment, WhiteFurnaceIsTheRadianceEverywhere) {
  const std::string json = std::string(R"({"camera": {"origin": [0, 0, 4], "target": [0, 0, 0], "fov": 50},
    "shapes": [{"type": "sphere", "center": [-0.7, 0, 0], "radius": 0.6, "albedo": 1}],
    "media": [{"sigma_t": 3, "albedo": 1, "g": 0.5, "shape": {"type": "sphere", "center": [0.7, 0, 0], "radius": 0.6}}],)") +
                           kSkyLight + "}";
  const int n = 32;
  const test::Image pt =
      test::render(test::scene_from(json, n), "pt", {{"spp", 64}, {"max_depth", 1000}, {"rr_depth", 1000}});
  const test::Image pm = test::render(test::scene_from(json, n), "pm", {{"spp", 4}, {"photons", 200000}});
  const test::Image rc = test::render(test::scene_from(json, n), "rc", {{"spp", 4}});
  // The middle band (rows 10-22) crosses both objects.
  const vec3 m_pt = channel_mean(pt, 10, 22, 0, n), m_pm = channel_mean(pm, 10, 22, 0, n),
             m_rc = channel_mean(rc, 10, 22, 0, n);
  std::cout << "[ furnace ] of L: pt " << m_pt.x / kSky.x << " " << m_pt.y / kSky.y << " " << m_pt.z / kSky.z
            << ", pm " << m_pm.x / kSky.x << " " << m_pm.y / kSky.y << " " << m_pm.z / kSky.z << ", rc "
            << m_rc.x / kSky.x << " " << m_rc.y / kSky.y << " " << m_rc.z / kSky.z << "\n";
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(m_pt[k] / kSky[k], 1.0, 0.01) << "pt channel " << k;
    EXPECT_NEAR(m_pm[k] / kSky[k], 1.0, 0.03) << "pm channel " << k;
    EXPECT_NEAR(m_rc[k] / kSky[k], 1.0, 0.03) << "rc channel " << k;
  }
  // Over each object alone too (left: the diffuse sphere, right: the fog ball).
  for (int side = 0; side < 2; ++side) {
    const vec3 m = channel_mean(pt, 13, 19, side ? 20 : 6, side ? 26 : 12);
    EXPECT_NEAR(m.y / kSky.y, 1.0, 0.02) << (side ? "fog ball" : "diffuse sphere");
  }
}

// A purely absorbing slab (albedo 0, sigma_t 1.5, 0.8 thick) in front of the camera: the environment
// seen through it is L exp(-1.2), the transmittance of the rays that leave the medium.
TEST(ConstantEnvironment, SeenThroughAnAbsorberIsAttenuatedExactly) {
  const std::string json = std::string(R"({"camera": {"origin": [0, 0, 3], "target": [0, 0, 0], "fov": 20},
    "media": [{"sigma_t": 1.5, "albedo": 0, "shape": {"type": "box", "min": [-5, -5, -0.4], "max": [5, 5, 0.4]}}],)") +
                           kSkyLight + "}";
  const test::Image im = test::render(test::scene_from(json, 16), "pt", {{"spp", 4096}});
  // Off-axis pixels cross a longer chord: the central 4 x 4 (within 0.4 degrees of the axis, chord
  // 0.8 / cos < 1.00003 x 0.8). Each sample is 0 or L (a flight either passes or ends in the
  // absorber): over 65536 samples the binomial noise is 0.6 % of the mean; 4 sigma allowed.
  const vec3 m = channel_mean(im, 6, 10, 6, 10);
  const double expected = std::exp(-1.5 * 0.8);
  std::cout << "[ absorber ] " << m.y / kSky.y << " of L, exp(-1.2) = " << expected << "\n";
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(m[k] / kSky[k], expected, 0.025 * expected) << "channel " << k;
}

// Single scattering from the environment at the centre of a fog ball of radius R (ss.cl, the
// ss_lights records' estimator): every direction leaves through R of fog, so
//   Ls = integral of p(omega . wi) L exp(-sigma_t d(x, wi)) dwi = L exp(-sigma_t R)
// (any phase function), and as the exit distance changes by grad d = -wi there, its gradient is
// sigma_t Ls times the phase function's mean direction, g omega. FP32 against the FP64 host twin on
// the same samples, and against those values (the 96-segment sphere's faces lie within 0.05 % of R).
TEST(ConstantEnvironment, SingleScatteringAtAFogBallsCentreIsExact) {
  const std::string json = std::string(R"({"media": [{"sigma_t": 1.5, "albedo": 0.8, "g": 0.4,
    "shape": {"type": "sphere", "center": [0.3, 0.2, 0.1], "radius": 0.7, "segments": 96}}],)") + kSkyLight + "}";
  auto scene = test::scene_from(json, 8);
  const float x[3] = {0.3f, 0.2f, 0.1f}, d[3] = {0.0f, 0.0f, -1.0f};
  InScatterBatch b;
  b.points = x;
  b.directions = d;
  b.count = 1;
  b.samples = 4096;
  b.seed = 11;
  float value[3], gradient[9];
  double value64[3], gradient64[9];
  single_scatter_device(*scene, b, value, gradient);
  single_scatter_fp64(*scene, b, value64, gradient64);
  const double expected = std::exp(-1.5 * 0.7);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(value[k], value64[k], 1e-4 * value64[k]) << "channel " << k;
    EXPECT_NEAR(value[k] / kSky[k], expected, 0.002) << "channel " << k;
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(gradient[3 * k + a], gradient64[3 * k + a], 1e-3 * kSky[k]);
  }
  for (int k = 0; k < 3; ++k)
    for (int a = 0; a < 3; ++a)
      EXPECT_NEAR(gradient[3 * k + a], 1.5 * 0.4 * d[a] * value[k], 0.03 * value[k]) << "channel " << k << " axis " << a;
}

// pt, pm and rc agree on a fog box and a sphere on a floor under the environment
// (tests/scenes/env_fog.json, the scene of the Mitsuba reference): image means per channel within
// 3 %, the fog box alone within 5 % (pm's density estimation bias, rc's interpolation).
TEST(ConstantEnvironment, PathTracerPhotonMapperAndRadianceCacheAgreeOnFog) {
  Scene s;
  load_scene_file(s, std::string(VRC_SOURCE_DIR) + "/tests/scenes/env_fog.json");
  s.camera.width = s.camera.height = 32;
  auto scene = std::make_shared<DeviceScene>(test::shared_device(), s);
  const test::Image pt = test::render(scene, "pt", {{"spp", 64}});
  const test::Image pm = test::render(scene, "pm", {{"spp", 8}, {"photons", 400000}});
  const test::Image rc = test::render(scene, "rc", {{"spp", 4}});
  const vec3 a = channel_mean(pt, 0, 32, 0, 32), b = channel_mean(pm, 0, 32, 0, 32), c = channel_mean(rc, 0, 32, 0, 32);
  std::cout << "[ env_fog ] pm / pt " << b.x / a.x << " " << b.y / a.y << " " << b.z / a.z << ", rc / pt " << c.x / a.x
            << " " << c.y / a.y << " " << c.z / a.z << "\n";
  // The fog box alone (rows 8-24, columns 4-16 of the 32 x 32 view): the light that scattered there.
  const vec3 fa = channel_mean(pt, 8, 24, 4, 16), fb = channel_mean(pm, 8, 24, 4, 16), fc = channel_mean(rc, 8, 24, 4, 16);
  std::cout << "[ env_fog ] fog box: pm / pt " << fb.y / fa.y << ", rc / pt " << fc.y / fa.y << " (green)\n";
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(b[k] / a[k], 1.0, 0.03) << "pm, channel " << k;
    EXPECT_NEAR(c[k] / a[k], 1.0, 0.03) << "rc, channel " << k;
    EXPECT_NEAR(fb[k] / fa[k], 1.0, 0.05) << "pm fog, channel " << k;
    EXPECT_NEAR(fc[k] / fa[k], 1.0, 0.05) << "rc fog, channel " << k;
  }
}

TEST(ConstantEnvironment, BadEnvironmentsAreRefused) {
  auto error = [](const std::string& json) {
    Scene s;
    try {
      load_scene_json(s, json, ".");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error(R"({"lights": [{"type": "constant", "radiance": 1}, {"type": "constant", "radiance": 2}]})"),
            "lights[1]: a scene has at most one constant environment (add their radiances into one)");
  EXPECT_EQ(error(R"({"lights": [{"type": "constant", "radiance": 1, "position": [0, 0, 0]}]})"),
            "unknown key 'position' in lights[0] (allowed: type, radiance)");
  EXPECT_NE(error(R"({"lights": [{"type": "constant", "radiance": -1}]})").find("lights[0]: radiance"), std::string::npos)
      << error(R"({"lights": [{"type": "constant", "radiance": -1}]})");
  EXPECT_NE(error(R"({"lights": [{"type": "sky"}]})").find("(allowed: point, cosine, spot, directional, constant)"),
            std::string::npos);
}
