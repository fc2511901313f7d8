// The path tracer against closed forms and exact quadrature: attenuation, single scattering from a
// point light (equiangular + distance sampling MIS, the max_scatter path filter), and a furnace in
// which multiple scattering must conserve radiance exactly.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include "device/device.h"
#include "render/path_tracer.h"
#include "render/renderer.h"
#include "render/single_scatter.h"
#include "scene/device_scene.h"
#include "scene/scene.h"
#include "scene_builders.h"

using namespace vrc;
using namespace vrc::test;

namespace {

std::vector<float> render(const Scene& s, int spp, int max_scatter, int seed = 0) {
  auto scene = std::make_shared<DeviceScene>(shared_device(), s);
  Renderer r(shared_device(), "pt");
  r.set_int("spp", spp);
  r.set_int("max_scatter", max_scatter);
  r.set_int("seed", seed);
  r.set_scene(scene);
  r.render();
  return r.framebuffer();
}



double hg(double cos_theta, double g) {
  double d = 1 + g * g - 2 * g * cos_theta;
  return (1 - g * g) / (4 * M_PI * d * std::sqrt(d));
}

}  // namespace

TEST(PathTracerAnalytic, AttenuationOnlyIsBeerLambert) {
  // An emitter (radiance 1, black) seen through 1.5 m of fog with sigma_t = (0.5, 1, 2):
  // with max_scatter = 0 the pixel is exactly exp(-sigma_t * 1.5).
  Scene s;
  s.camera = single_ray_camera(vec3(0, 0, 0), vec3(0, 0, 5));
  add_surface(s, make_rectangle(vec3(0, 0, 5), vec3(1, 0, 0), vec3(0, -1, 0)), vec3(0), vec3(1));
  add_medium(s, make_box(vec3(-1, -1, 2), vec3(1, 1, 3.5f)), vec3(0.5f, 1, 2), vec3(0.9f), 0.3f);
  auto img = render(s, 16, 0);
  EXPECT_NEAR(img[0], std::exp(-0.75), 1e-5);
  EXPECT_NEAR(img[1], std::exp(-1.5), 1e-5);
  EXPECT_NEAR(img[2], std::exp(-3.0), 1e-5);
}

// Distance from p (inside the box) to its boundary along unit d.
double exit_distance(const dvec3& p, const dvec3& d, const dvec3& lo, const dvec3& hi) {
  double t = 1e30;
  for (int k = 0; k < 3; ++k) {
    if (d[k] > 0) t = std::min(t, (hi[k] - p[k]) / d[k]);
    if (d[k] < 0) t = std::min(t, (lo[k] - p[k]) / d[k]);
  }
  return t;
}

TEST(PathTracerAnalytic, SingleScatteringFromEveryDeltaLightMatchesQuadrature) {
  // Camera inside a fog box looking down +z, one light off the ray. With max_scatter = 1 the pixel
  // is the single-scattering integral along the ray, computed here in double by Simpson's rule.
  const double sigma_t = 0.6, albedo = 0.7, I = 3.0;
  const dvec3 lo(-3, -3, -1), hi(3, 3, 4), lp(0.0, 0.5, 1.5);
  const dvec3 axis = normalize(dvec3(0.3, -1.0, 0.4));  // cosine / spot axis, directional travel
  const double cutoff = 50 * M_PI / 180, beam = 30 * M_PI / 180;
  const LightType kinds[] = {LightType::Point, LightType::Cosine, LightType::Spot, LightType::Directional};
  const char* names[] = {"point", "cosine", "spot", "directional"};
  for (int k = 0; k < 4; ++k) {
    for (float g : {0.0f, 0.7f}) {
      Scene s;
      s.camera = single_ray_camera(vec3(0, 0, 0), vec3(0, 0, 1));
      add_medium(s, make_box(vec3(lo), vec3(hi)), vec3(float(sigma_t)), vec3(float(albedo)), g);
      Light l;
      l.type = kinds[k];
      l.position = vec3(lp);
      l.direction = vec3(axis);
      l.intensity = vec3(float(I));
      l.cutoff_angle = float(cutoff * 180 / M_PI);
      l.beam_width = float(beam * 180 / M_PI);
      s.lights.push_back(l);
      auto f = [&](double t) {
        dvec3 x(0, 0, t);
        if (l.type == LightType::Directional) {
          dvec3 wi = -axis;
          return std::exp(-sigma_t * t) * sigma_t * albedo * hg(wi.z, g) * I *
                 std::exp(-sigma_t * exit_distance(x, wi, lo, hi));
        }
        dvec3 v = lp - x;
        double r = length(v);
        dvec3 wi = v / r;
        double c = dot(axis, -wi), falloff = 1.0;
        if (l.type == LightType::Cosine) falloff = std::max(0.0, c);
        if (l.type == LightType::Spot)
          falloff = c <= std::cos(cutoff) ? 0.0 : (c >= std::cos(beam) ? 1.0 : (cutoff - std::acos(c)) / (cutoff - beam));
        return std::exp(-sigma_t * t) * sigma_t * albedo * hg(wi.z, g) * I * falloff * std::exp(-sigma_t * r) / (r * r);
      };
      double exact = simpson(f, 0.0, hi.z, 20000);
      ASSERT_GT(exact, 0.0);
      auto img = render(s, 40000, 1);
      // Equiangular sampling keeps the per-sample relative std. deviation of this estimator of
      // order 1 (directional: distance sampling alone, up to ~2), so at 40000 samples 1.5% is
      // beyond 3 standard errors.
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(img[c], exact, 0.015 * exact) << names[k] << " light, g = " << g << ", channel " << c;
    }
  }
}

TEST(PathTracerAnalytic, FurnaceConservesRadiance) {
  // A closed box whose walls emit radiance 1 inward, filled (almost) with a non-absorbing medium:
  // every camera ray must see exactly 1 however often light scatters (albedo 1, any g).
  Scene s;
  s.camera.origin = vec3(0.1f, -0.2f, 0.3f);
  s.camera.target = vec3(0.5f, 0.2f, -1.0f);
  s.camera.fov_degrees = 70;
  s.camera.width = s.camera.height = 8;
  add_furnace_walls(s);
  add_medium(s, make_box(vec3(-0.95f), vec3(0.95f)), vec3(2.0f, 3.0f, 4.0f), vec3(1.0f), 0.5f);
  // Chromatic sigma_t makes per-channel path weights vary: 256 spp keeps 2% beyond 3 std. errors.
  auto img = render(s, 256, -1);
  double mean[3] = {0, 0, 0};
  for (size_t i = 0; i < img.size(); ++i) mean[i % 3] += img[i] / (img.size() / 3);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(mean[c], 1.0, 0.02) << "channel " << c;
}

TEST(PathTracerAnalytic, SameSeedSameBitsDifferentSeedDifferentNoise) {
  Scene s;
  s.camera.width = s.camera.height = 8;
  add_surface(s, make_rectangle(vec3(0, -1, 0), vec3(3, 0, 0), vec3(0, 0, -3)), vec3(0.5f), vec3(0));
  add_medium(s, make_box(vec3(-2, -0.9f, -2), vec3(2, 1, 2)), vec3(1), vec3(0.8f), 0.2f);
  Light l;
  l.position = vec3(0, 0.5f, 0);
  l.intensity = vec3(2);
  s.lights.push_back(l);
  auto a = render(s, 8, -1, 7), b = render(s, 8, -1, 7), c = render(s, 8, -1, 8);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(PathTracerAnalytic, InScatteringReferenceCompletesSingleScatteringInAFurnace) {
  // Inside a closed box of inward emitters of radiance 1 filled with an albedo-1 medium, the
  // radiance is 1 in every direction, so the in-scattered radiance Li(x, omega) = 1 for any phase
  // function. Li = single scattering from lights (ss.cl) + the reference's "everything else"
  // (vrc_pt_inscatter, emitters on the first segment excluded): their sum must be 1.
  Scene s;
  add_furnace_walls(s);
  add_medium(s, make_box(vec3(-0.95f), vec3(0.95f)), vec3(1.5f), vec3(1.0f), 0.6f);
  auto scene = std::make_shared<DeviceScene>(shared_device(), s);
  std::vector<float> pts = {0, 0, 0, 0.5f, -0.3f, 0.2f, -0.7f, 0.6f, -0.1f};
  std::vector<float> dirs = {0, 0, 1, 0.3f, 0.9f, -0.1f, -1, 0.2f, 0.2f};
  InScatterBatch b;
  b.points = pts.data();
  b.directions = dirs.data();
  b.count = 3;
  // Area sampling of walls this close (0.3 m at the third point) is noisy: ~6% relative std. error
  // at 4096 samples, so 2^18 samples (~0.75%) for the single-scattering part; the path-traced part
  // has < 0.5% at 20000 samples. 2% is then beyond 2.5 combined standard errors.
  b.samples = 1 << 18;
  std::vector<float> ss(9), rest(9);
  single_scatter_device(*scene, b, ss.data(), nullptr);
  b.samples = 20000;
  inscatter_reference_device(*scene, b, 1024, false, rest.data());
  for (int i = 0; i < 9; ++i)
    EXPECT_NEAR(ss[i] + rest[i], 1.0, 0.02) << "point " << i / 3 << " ss " << ss[i] << " rest " << rest[i];
  // With no surfaces to reflect (black emitters), single scattering from surfaces is exactly 0.
  std::vector<float> surf(9);
  b.samples = 256;
  inscatter_reference_device(*scene, b, 1, true, surf.data());
  for (float v : surf) EXPECT_EQ(v, 0.0f);
}
