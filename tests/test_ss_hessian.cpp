// The Hessian the single-scattering kernel returns for the second-order radius metric.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include "device/device.h"
#include "reference/single_scatter_fp64.h"
#include "scene/device_scene.h"
#include "scene/scene.h"
#include "scene_builders.h"

using namespace vrc;
using namespace vrc::test;

TEST(SingleScatterHessian, MatchesFiniteDifferencesOfTheGradient) {
  // In an unbounded homogeneous medium the metric Hessian (luminance) is exact; check it against
  // central differences of the FP64 analytic gradient (h = 1e-4: truncation ~h^2 |L''''| ~ 1e-7 rel).
  Scene s;
  add_medium(s, make_box(vec3(-500), vec3(500)), vec3(0.3f), vec3(0.9f), 0.6f);
  Light l;
  l.type = LightType::Spot;
  l.position = vec3(0.2f, 1.0f, 0.1f);
  l.direction = normalize(vec3(0.1f, -1, 0.2f));
  l.cutoff_angle = 60;
  l.beam_width = 20;
  l.intensity = vec3(4);
  s.lights.push_back(l);
  auto scene = std::make_shared<DeviceScene>(shared_device(), s);
  const double x0[3] = {0.4, -0.3, 0.5}, h = 1e-4;
  const float dir[3] = {0.3f, 0.2f, 0.9f};
  auto eval = [&](const double* x, double* value, double* grad, double* metric) {
    float p[3] = {float(x[0]), float(x[1]), float(x[2])};
    InScatterBatch b;
    b.points = p;
    b.directions = dir;
    b.count = 1;
    b.samples = 1;
    single_scatter_fp64(*scene, b, value, grad, metric);
  };
  double v[3], g[9], m[kMetricFloats];
  eval(x0, v, g, m);
  const double lum[3] = {0.2126, 0.7152, 0.0722};
  double H[3][3];
  for (int k = 0; k < 3; ++k) {
    double xp[3] = {x0[0], x0[1], x0[2]}, xm[3] = {x0[0], x0[1], x0[2]};
    xp[k] += h;
    xm[k] -= h;
    double vp[3], gp[9], vm[3], gm[9];
    eval(xp, vp, gp, nullptr);
    eval(xm, vm, gm, nullptr);
    for (int j = 0; j < 3; ++j) {
      H[k][j] = 0;
      for (int c = 0; c < 3; ++c) H[k][j] += lum[c] * (gp[3 * c + j] - gm[3 * c + j]) / (2 * h);
    }
  }
  // Points are passed to the reference as float: the FD step is exact only to float rounding of x
  // (~3e-8 / 1e-4 relative), hence 1e-3 relative to the largest entry.
  double scale = std::max({std::fabs(H[0][0]), std::fabs(H[1][1]), std::fabs(H[2][2])});
  EXPECT_NEAR(m[1], H[0][0], 1e-3 * scale);
  EXPECT_NEAR(m[2], H[1][1], 1e-3 * scale);
  EXPECT_NEAR(m[3], H[2][2], 1e-3 * scale);
  EXPECT_NEAR(m[4], 0.5 * (H[0][1] + H[1][0]), 1e-3 * scale);
  EXPECT_NEAR(m[5], 0.5 * (H[0][2] + H[2][0]), 1e-3 * scale);
  EXPECT_NEAR(m[6], 0.5 * (H[1][2] + H[2][1]), 1e-3 * scale);
  // The kernel's FP32 Hessian agrees with the FP64 one.
  float pf[3] = {float(x0[0]), float(x0[1]), float(x0[2])}, vf[3], gf[9], mf[kMetricFloats];
  InScatterBatch b;
  b.points = pf;
  b.directions = dir;
  b.count = 1;
  b.samples = 1;
  single_scatter_device(*scene, b, vf, gf, mf);
  for (int k = 0; k < kMetricFloats; ++k) EXPECT_NEAR(mf[k], m[k], 1e-4 * std::max(scale, std::fabs(m[0]))) << k;
}

TEST(SingleScatterEyeDirection, GradientFollowsTheCameraRayDirection) {
  // With eye distances the direction at x is omega(x) = (x - eye) / |x - eye| and the gradient
  // includes its turn: compare with central differences of the FP64 value where the direction is
  // recomputed at each displaced point (h = 1e-4: truncation ~h^2 times the third derivative, ~1e-8
  // relative; points pass through float, ~1e-7 / h relative). One light per scene: with several,
  // the per-point light selection probabilities move with x, which the estimator's gradient
  // (unbiased for the gradient of the expectation) does not differentiate, so one sample set is not
  // smooth in x.
  for (LightType type : {LightType::Point, LightType::Directional}) {
    Scene s;
    add_medium(s, make_box(vec3(-500), vec3(500)), vec3(0.3f), vec3(0.9f), 0.7f);
    Light l;
    l.type = type;
    l.position = vec3(0.3f, 1.2f, -0.4f);
    l.direction = normalize(vec3(0.2f, -1, 0.3f));
    l.intensity = vec3(4);
    s.lights.push_back(l);
    auto scene = std::make_shared<DeviceScene>(shared_device(), s);
    const dvec3 eye(0.1, 0.4, 3.0), x0(0.2, 0.1, 0.6);
    auto eval = [&](const dvec3& x, double* value, double* grad) {
      dvec3 d = x - eye;
      float p[3] = {float(x.x), float(x.y), float(x.z)};
      float dir[3] = {float(d.x), float(d.y), float(d.z)}, depth = float(length(d));
      InScatterBatch b;
      b.points = p;
      b.directions = dir;
      b.eye_distances = &depth;
      b.count = 1;
      b.samples = 8;
      single_scatter_fp64(*scene, b, value, grad);
    };
    double v[3], g[9];
    eval(x0, v, g);
    const double h = 1e-4;
    for (int k = 0; k < 3; ++k) {
      dvec3 xp = x0, xm = x0;
      xp[k] += h;
      xm[k] -= h;
      double vp[3], vm[3], gp[9], gm[9];
      eval(xp, vp, gp);
      eval(xm, vm, gm);
      double fd = (vp[0] - vm[0]) / (2 * h);
      EXPECT_NEAR(g[k], fd, 2e-3 * std::fabs(v[0]) + 1e-3 * std::fabs(fd))
          << (type == LightType::Point ? "point" : "directional") << " light, axis " << k;
    }
  }
}
