// The hard-case suite (ctest -L hard, issue 14): numerically extreme scenes, each rendered by every
// integrator (pt, rc, pm) at 16x16 and checked for non-finite values (images, dropped samples, kernel outputs)
// and against a reference: a closed form, the FP64 host estimator, an invariance (scale, density,
// an equivalent scene) or a converged pt. Small by design: the whole suite stays far under a
// minute on 2 cores. docs/robustness.md lists the cases.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <vector>
#include <nlohmann/json.hpp>
#include "render/multiple_scatter.h"
#include "reference/single_scatter_fp64.h"
#include "render/renderer.h"
#include "render/single_scatter.h"
#include "scene/device_scene.h"
#include "scene/scene.h"
#include "scene_builders.h"

using namespace vrc;
using namespace vrc::test;

namespace {

const char* const kIntegrators[] = {"pt", "rc", "pm"};

struct Image {
  std::vector<float> rgb;
  nlohmann::json stats;
  double mean() const {
    double sum = 0;
    for (float v : rgb) sum += v;
    return rgb.empty() ? 0.0 : sum / rgb.size();
  }
};

// Renders and asserts what every case needs: no dropped sample, every pixel finite (the renderer
// refuses otherwise; checked again here so that a failure names the case).
Image render(const Scene& s, const std::string& integrator, int spp, std::map<std::string, double> options = {},
             int seed = 7) {
  Renderer r(shared_device(), integrator);
  r.set_int("spp", spp);
  r.set_int("seed", seed);
  for (const auto& [k, v] : options) {
    if (r.is_int_option(k)) r.set_int(k, int(v));
    else r.set_float(k, float(v));
  }
  r.set_scene(std::make_shared<DeviceScene>(shared_device(), s));
  r.render();
  Image out{r.framebuffer(), nlohmann::json::parse(r.stats_json())};
  EXPECT_EQ(out.stats["invalid_samples"], 0) << integrator;
  for (float v : out.rgb) {
    EXPECT_TRUE(std::isfinite(v)) << integrator;
    if (!std::isfinite(v)) break;
  }
  return out;
}

Camera small_camera(vec3 origin, vec3 target, float fov = 40) {
  Camera c;
  c.origin = origin;
  c.target = target;
  c.fov_degrees = fov;
  c.width = c.height = 16;
  return c;
}

// Fog in a box over a grey floor, lit by `lights`: the shared stage of several cases.
Scene fog_stage(vec3 sigma_t, vec3 albedo, float g, std::vector<Light> lights) {
  Scene s;
  s.camera = small_camera(vec3(0, 1, 4), vec3(0, 0.6f, 0));
  add_surface(s, make_rectangle(vec3(0), vec3(2, 0, 0), vec3(0, 0, -2)), vec3(0.6f), vec3(0));
  add_medium(s, make_box(vec3(-1, 0, -1), vec3(1, 1.5f, 1)), sigma_t, albedo, g);
  s.lights = std::move(lights);
  return s;
}

// A ratio that should be 1 within `tolerance`; printed, so that a run shows how close each case is.
void expect_ratio(double ratio, double tolerance, const std::string& what) {
  std::printf("[ hard ] %s: %.5f (bound 1 +- %g)\n", what.c_str(), ratio, tolerance);
  EXPECT_NEAR(ratio, 1.0, tolerance) << what;
}

// rc's image mean against pt's, converged at `pt_spp` (both unbiased for the whole image).
void expect_rc_matches_pt(const Scene& s, double tolerance, int pt_spp = 64, int rc_spp = 4) {
  const double pt = render(s, "pt", pt_spp).mean(), rc = render(s, "rc", rc_spp).mean();
  ASSERT_GT(pt, 0.0);
  expect_ratio(rc / pt, tolerance, ::testing::UnitTest::GetInstance()->current_test_info()->name() + std::string(": rc / pt"));
}

void expect_all_finite(const std::vector<float>& v, const char* what) {
  size_t bad = 0;
  for (float x : v) bad += !std::isfinite(x);
  EXPECT_EQ(bad, 0u) << what;
}

}  // namespace

TEST(HardCases, SaddleBetweenTwoLights) {
  // Two lights of different power: between them the gradient of single scattering vanishes, where
  // a first-order radius would explode.
  const Scene s = fog_stage(vec3(0.6f), vec3(0.9f), 0.0f,
                            {point_light(vec3(-0.7f, 0.8f, 0), vec3(4)), point_light(vec3(0.7f, 0.8f, 0), vec3(1))});
  expect_rc_matches_pt(s, 0.05);
}

TEST(HardCases, NearlyVacuumMediumIsTheSceneWithoutIt) {
  // sigma_t = 1e-6: transmittance 1 - 1e-6, scattering 1e-6; the image is the one without fog.
  for (const char* integrator : kIntegrators) {
    const Scene thin = fog_stage(vec3(1e-6f), vec3(0.999f), 0.0f, {point_light(vec3(0, 1.2f, 0), vec3(4))});
    Scene none = thin;
    none.media.clear();
    none.meshes.pop_back();
    const double with = render(thin, integrator, 16).mean(), without = render(none, integrator, 16).mean();
    ASSERT_GT(without, 0.0);
    expect_ratio(with / without, 0.01, std::string(integrator) + ": sigma_t 1e-6 / no medium");
  }
}

TEST(HardCases, DenseHighAlbedoMediumIsDensityIndependent) {
  // sigma_t = 1e4 at albedo 0.999: transmittance underflows within a millimetre and walks take
  // thousands of steps. Optically semi-infinite: it looks as it does at 1e3 (same albedo). pm's
  // image is finite but not density independent: its photons fill a skin one mean free path deep
  // and its radii are set from the map's mean density over the whole medium, so each estimate
  // averages the skin with the dark interior (0.175 / 0.117 / 0.084 against pt's 0.226 / 0.218 /
  // 0.217 at sigma_t 1e2 / 1e3 / 1e4; docs/robustness.md, "Not guaranteed").
  for (const char* integrator : kIntegrators) {
    const Light l = point_light(vec3(0, 2.5f, 1.5f), vec3(8));
    const double dense = render(fog_stage(vec3(1e4f), vec3(0.999f), 0.0f, {l}), integrator, 8).mean();
    const double less = render(fog_stage(vec3(1e3f), vec3(0.999f), 0.0f, {l}), integrator, 8).mean();
    ASSERT_GT(less, 0.0);
    if (std::string(integrator) == "pm") continue;  // finite (render() checked it), not density independent
    expect_ratio(dense / less, 0.08, std::string(integrator) + ": sigma_t 1e4 / 1e3 at albedo 0.999");
  }
}

TEST(HardCases, StrongForwardAndBackwardScattering) {
  // g = +-0.99: the phase function peaks at (1 + |g|) / (4 pi (1 - |g|)^2) = 1.6e3. rc path-traces
  // media with |g| above cache_max_g, so its image is pt's at 16 x spp bit for bit. Backward (the
  // light just behind the camera, a smooth glow) pt converges: two seeds agree within 10 %.
  // Forward with the light off to the side it does not, measurably: next-event estimation weighs
  // each vertex by the phase toward the light, and a walk whose direction drifts onto the light's
  // gets 1.6e3 - heavy tails, 2048 spp of two seeds 30 % apart (docs/robustness.md). Finite and
  // identical to pt is what is asserted there.
  struct Case {
    float g;
    vec3 light;
    bool converges;
  };
  for (const Case& c : {Case{0.99f, vec3(3, 1, -3), false}, Case{-0.99f, vec3(0.3f, 1.3f, 4.5f), true}}) {
    Scene s;
    s.camera = small_camera(vec3(0, 1, 4), vec3(0, 0.6f, 0), 30);
    add_medium(s, make_box(vec3(-1, 0, -1), vec3(1, 1.5f, 1)), vec3(0.8f), vec3(0.9f), c.g);
    s.lights.push_back(point_light(c.light, vec3(4)));
    const Image rc = render(s, "rc", 4), pt = render(s, "pt", 64);
    ASSERT_EQ(rc.rgb.size(), pt.rgb.size());
    EXPECT_EQ(std::memcmp(rc.rgb.data(), pt.rgb.data(), rc.rgb.size() * sizeof(float)), 0) << "g " << c.g;
    ASSERT_GT(pt.mean(), 0.0);
    if (c.converges) {
      expect_ratio(render(s, "pt", 64, {}, 8).mean() / pt.mean(), 0.1, "g -0.99: pt seed 8 / seed 7");
    }
  }
}

TEST(HardCases, CameraInsideAndOnTheBoundaryOfAMedium) {
  // A camera exactly on the box face is inside or outside by rounding; either way the image is
  // continuous with the camera just inside and just outside.
  for (const char* integrator : kIntegrators) {
    std::vector<double> means;
    for (float z : {0.9999f, 1.0f, 1.0001f}) {
      Scene s = fog_stage(vec3(0.8f), vec3(0.9f), 0.0f, {point_light(vec3(0, 1.2f, -0.3f), vec3(4))});
      s.camera = small_camera(vec3(0, 0.7f, z), vec3(0, 0.6f, 0), 70);
      means.push_back(render(s, integrator, 16).mean());
    }
    ASSERT_GT(means[0], 0.0);
    expect_ratio(means[1] / means[0], 0.05, std::string(integrator) + ": camera on the boundary / 1e-4 inside");
    expect_ratio(means[2] / means[0], 0.05, std::string(integrator) + ": camera 1e-4 outside / inside");
  }
}

TEST(HardCases, LightInsideOnTheBoundaryOfAndOutsideAMedium) {
  for (const char* integrator : kIntegrators) {
    std::vector<double> means;
    for (float y : {1.4999f, 1.5f, 1.5001f}) {
      const Scene s = fog_stage(vec3(0.8f), vec3(0.9f), 0.0f, {point_light(vec3(0.2f, y, 0.1f), vec3(4))});
      means.push_back(render(s, integrator, 16).mean());
    }
    ASSERT_GT(means[0], 0.0);
    expect_ratio(means[1] / means[0], 0.05, std::string(integrator) + ": light on the boundary / 1e-4 inside");
    expect_ratio(means[2] / means[0], 0.05, std::string(integrator) + ": light 1e-4 outside / inside");
  }
}

namespace {

// fog_stage scaled by k in space: sigma_t / k and intensity k^2 keep every image the same.
Scene scaled_stage(float k) {
  Scene s = fog_stage(vec3(0.8f / k), vec3(0.9f), 0.3f, {point_light(vec3(0.3f, 1.2f, 0.2f) * k, vec3(4 * k * k))});
  for (Mesh& m : s.meshes)
    for (vec3& p : m.positions) p *= k;
  s.camera.origin *= k;
  s.camera.target *= k;
  return s;
}

}  // namespace

TEST(HardCases, ScenesScaledTo1mmAnd10kmRenderTheSameImage) {
  for (const char* integrator : kIntegrators) {
    const double base = render(scaled_stage(1), integrator, 16).mean();
    ASSERT_GT(base, 0.0);
    for (float k : {1e-3f, 1e4f})
      expect_ratio(render(scaled_stage(k), integrator, 16).mean() / base, 0.03,
                   std::string(integrator) + ": scaled by " + std::to_string(k) + " / unscaled");
  }
}

TEST(HardCases, DegenerateAndSliverTriangles) {
  // Zero-area triangles (a repeated vertex; three collinear vertices) and a sliver 1e-7 m wide
  // added to the floor: the same image as the floor alone.
  Scene base = fog_stage(vec3(0.5f), vec3(0.9f), 0.0f, {point_light(vec3(0, 1.2f, 0), vec3(4))});
  Scene odd = base;
  Mesh& floor = odd.meshes[0];
  const uint32_t n = uint32_t(floor.positions.size());
  for (vec3 p : {vec3(0.5f, 0, 0.5f), vec3(1.0f, 0, 1.0f), vec3(1.5f, 0, 1.5f), vec3(-1.5f, 0, 0.3f),
                 vec3(1.5f, 0, 0.3f), vec3(0, 0, 0.3f + 1e-7f)})
    floor.positions.push_back(p);
  floor.indices.insert(floor.indices.end(), {n, n, n, n, n + 1, n + 2, n + 3, n + 4, n + 5});
  for (const char* integrator : kIntegrators) {
    const double a = render(base, integrator, 16).mean(), b = render(odd, integrator, 16).mean();
    ASSERT_GT(a, 0.0);
    expect_ratio(b / a, 0.02, std::string(integrator) + ": with degenerate triangles / without");
  }
}

TEST(HardCases, SpotWithA0Point01DegreeCone) {
  // Closed form below the spot: radiance albedo / pi * I / h^2 at the centre of the lit disc.
  Scene s;
  s.camera = small_camera(vec3(0, 1, 0), vec3(0, 0, 0), 0.04f);
  s.camera.up = vec3(0, 0, -1);
  add_surface(s, make_rectangle(vec3(0), vec3(10, 0, 0), vec3(0, 0, -10)), vec3(0.5f), vec3(0));
  s.lights.push_back(spot_light(vec3(0, 1, 0), vec3(0, -1, 0), vec3(1), 0.01f, 0.0075f));
  for (const char* integrator : kIntegrators) {
    const Image img = render(s, integrator, 4);
    expect_ratio(img.rgb[3 * (8 * 16 + 8)] / (0.5 / M_PI), 0.02, std::string(integrator) + ": 0.01 deg spot / closed form");
    EXPECT_EQ(img.rgb[0], 0.0f) << integrator << ": the corner is outside the cone";
  }
}

TEST(HardCases, SixtyFourLights) {
  std::vector<Light> lights;
  for (int i = 0; i < 64; ++i)
    lights.push_back(point_light(vec3(-0.875f + 0.25f * (i % 8), 1.3f, -0.875f + 0.25f * (i / 8)),
                                 vec3(0.1f + 0.01f * i, 0.1f, 0.2f)));
  expect_rc_matches_pt(fog_stage(vec3(0.6f), vec3(0.9f), 0.0f, lights), 0.05);
}

TEST(HardCases, TheEmptySceneIsBlack) {
  Scene s;
  s.camera = small_camera(vec3(0, 0, 5), vec3(0, 0, 0));
  for (const char* integrator : kIntegrators) {
    const Image img = render(s, integrator, 2);
    EXPECT_EQ(img.mean(), 0.0) << integrator;
  }
}

TEST(HardCases, QueriesAtAndNearAPointLightAndASurface) {
  // The record estimators' kernels at the light itself, 1e-6 m from it, on the floor and 1e-6 m
  // above it: finite values and gradients, and within 1 % of the FP64 host estimator.
  const Scene s = fog_stage(vec3(0.6f), vec3(0.9f), 0.0f, {point_light(vec3(0, 0.8f, 0), vec3(4))});
  const DeviceScene scene(shared_device(), s);
  const std::vector<float> pts = {0, 0.8f, 0, 0, 0.800001f, 0, 0.3f, 0, 0.2f, 0.3f, 1e-6f, 0.2f, 0.5f, 0.5f, 0.5f};
  const size_t n = pts.size() / 3;
  const InScatterBatch batch = make_batch(pts, nullptr, 64, 3);
  std::vector<float> value(3 * n), gradient(9 * n), ms(3 * n), ms_gradient(9 * n);
  std::vector<double> value64(3 * n), gradient64(9 * n);
  single_scatter_device(scene, batch, value.data(), gradient.data());
  single_scatter_fp64(scene, batch, value64.data(), gradient64.data());
  multiple_scatter_device(scene, batch, ms.data(), ms_gradient.data());
  expect_all_finite(value, "single scattering");
  expect_all_finite(gradient, "its gradient");
  expect_all_finite(ms, "multiple scattering");
  expect_all_finite(ms_gradient, "its gradient");
  for (size_t i = 1; i < n; ++i)  // at the light itself r is clamped: finite is what is asked
    expect_ratio(value[3 * i] / value64[3 * i], 0.01, "single scattering at query " + std::to_string(i) + ", FP32 / FP64");
}

TEST(HardCases, OneMillionQueryPointsInOneBatch) {
  const Scene s = fog_stage(vec3(0.6f), vec3(0.9f), 0.0f, {point_light(vec3(0, 1.2f, 0), vec3(4))});
  const DeviceScene scene(shared_device(), s);
  const size_t n = 1000000;
  std::vector<float> pts(3 * n);
  for (size_t i = 0; i < n; ++i) {
    pts[3 * i + 0] = -0.99f + 1.98f * float(i % 100) / 99;
    pts[3 * i + 1] = 0.01f + 1.48f * float(i / 100 % 100) / 99;
    pts[3 * i + 2] = -0.99f + 1.98f * float(i / 10000) / 99;
  }
  std::vector<float> value(3 * n);
  single_scatter_device(scene, make_batch(pts, nullptr, 1, 5), value.data(), nullptr);
  expect_all_finite(value, "one million single-scattering values");
  double sum = 0;
  for (float v : value) sum += v;
  EXPECT_GT(sum, 0.0);
}

TEST(HardCases, TheSameSeedGivesTheSameBits) {
  // Determinism on one device: a render depends on the seed and nothing else (thread timing, the
  // order waves complete, allocation addresses).
  const Scene s = fog_stage(vec3(0.6f), vec3(0.9f), 0.3f, {point_light(vec3(0.3f, 1.2f, 0), vec3(4))});
  for (const char* integrator : kIntegrators) {
    const Image a = render(s, integrator, 4, {}, 11), b = render(s, integrator, 4, {}, 11);
    ASSERT_EQ(a.rgb.size(), b.rgb.size());
    EXPECT_EQ(std::memcmp(a.rgb.data(), b.rgb.data(), a.rgb.size() * sizeof(float)), 0) << integrator;
    const Image c = render(s, integrator, 4, {}, 12);
    EXPECT_NE(std::memcmp(a.rgb.data(), c.rgb.data(), a.rgb.size() * sizeof(float)), 0)
        << integrator << ": another seed draws other samples";
  }
}

TEST(HardCases, SphericalHarmonicsOfOrderEightAtTheirLimit) {
  // The SH records' extreme: order 8 (81 coefficients per channel) at g = 0.8, the most anisotropic
  // medium order-8 records resolve within the default tolerance (cache/sh_convolution.h,
  // cacheable_max_g). Band energies of the HG kernel fall as g^l, so the truncation and the window
  // carry most of the work here: finite, and within 10 % of pt.
  const Light light = point_light(vec3(0.4f, 1.2f, -0.6f), vec3(4));
  const Scene s = fog_stage(vec3(0.6f), vec3(0.9f), 0.8f, {light});
  const Image rc = render(s, "rc", 4, {{"sh_order", 8}});
  EXPECT_EQ(rc.stats["cache"]["sh_order"], 8);  // the order used ("sh_order" echoes the option)
  const double pt = render(s, "pt", 256).mean();
  ASSERT_GT(pt, 0.0);
  expect_ratio(rc.mean() / pt, 0.1, "sh order 8, g 0.8: rc / pt");
  // g = 0.95 with cache_max_g raised to 0.99: cached at order 8 it read +4.6 % (at orders 1 and 3
  // -9 %); beyond what the records resolve, it is path traced whatever cache_max_g asks.
  const Scene f = fog_stage(vec3(0.6f), vec3(0.9f), 0.95f, {light});
  const Image rcf = render(f, "rc", 4, {{"sh_order", 8}, {"cache_max_g", 0.99}});
  EXPECT_EQ(rcf.stats["cache"]["sh_order"], 0);
  const double ptf = render(f, "pt", 256).mean();
  ASSERT_GT(ptf, 0.0);
  expect_ratio(rcf.mean() / ptf, 0.08, "g 0.95 asked cached, path traced: rc / pt");
}
