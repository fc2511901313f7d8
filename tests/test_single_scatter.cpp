// Single scattering from lights at batches of points (kernels/ss.cl): closed forms, gradients against
// finite differences, the FP64 host reference with the same samples, behaviour at singular points,
// the C query, the stratified sample sequence and the light selection.
#include <gtest/gtest.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <set>
#include <string>
#include "device/device.h"
#include "math/fp64.h"
#include "render/multiple_scatter.h"
#include "reference/single_scatter_fp64.h"
#include "render/surface_scatter.h"
#include "scene/device_scene.h"
#include "scene/scene.h"
#include "vrc.h"
#include "scene_builders.h"

using namespace vrc;
using namespace vrc::test;

namespace {

double hg(double c, double g) {
  double d = 1 + g * g - 2 * g * c;
  return (1 - g * g) / (4 * M_PI * d * std::sqrt(d));
}

}  // namespace

TEST(SingleScatter, PointLightInUnboundedMediumMatchesClosedForm) {
  // Ls = I p(omega.wi) exp(-sigma_t r) / r^2 and, for g = 0, grad Ls = Ls (2/r + sigma_t) wi.
  // The box is far enough (500 m) that its walls never enter the light connections.
  const float sigma_t = 0.4f, I = 5.0f;
  const vec3 light(0.3f, 0.2f, -0.1f);
  for (float g : {0.0f, 0.7f}) {
    Scene s;
    add_medium(s, make_box(vec3(-500), vec3(500)), vec3(sigma_t), vec3(0.9f), g);
    Light l;
    l.position = light;
    l.intensity = vec3(I);
    s.lights.push_back(l);
    auto scene = std::make_shared<DeviceScene>(shared_device(), s);
    std::vector<float> pts = {1, 0, 0, -0.5f, 1.5f, 2.0f, 0.3f, 0.2f, 3.1f}, dirs = {0, 0, 1, 1, 0, 0, 0.6f, 0.8f, 0};
    InScatterBatch b;
    b.points = pts.data();
    b.directions = dirs.data();
    b.count = 3;
    b.samples = 4;
    std::vector<float> v(9), gr(27);
    single_scatter_device(*scene, b, v.data(), gr.data());
    for (int i = 0; i < 3; ++i) {
      dvec3 x(pts[3 * i], pts[3 * i + 1], pts[3 * i + 2]), om = normalize(dvec3(dirs[3 * i], dirs[3 * i + 1], dirs[3 * i + 2]));
      dvec3 d = dvec3(light) - x;
      double r = length(d);
      dvec3 wi = d / r;
      double exact = I * hg(dot(om, wi), g) * std::exp(-sigma_t * r) / (r * r);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(v[3 * i + c], exact, 1e-5 * exact) << "point " << i << " g " << g;
      if (g == 0.0f) {
        for (int k = 0; k < 3; ++k)
          EXPECT_NEAR(gr[9 * i + k], exact * (2 / r + sigma_t) * wi[k], 1e-4 * exact * (2 / r + sigma_t))
              << "point " << i << " axis " << k;
      }
    }
  }
}

// ==== Gradients against finite differences, kernel against the FP64 reference, singular points,
// ==== the C API, stratification and light selection.

namespace {

// The fog of the gradient tests: a 2 m box, a different extinction per channel (so each channel's
// transmittance gradient is checked separately); the camera inside so it does not stretch the
// scene bounds (and with them ray_epsilon).
const vec3 kFogSigma(0.5f, 0.8f, 1.1f);

Scene fog_box_scene(float g) {
  Scene s;
  s.camera.origin = vec3(0, 0, 0.9f);
  s.camera.target = vec3(0, 0, 0);
  add_medium(s, make_box(vec3(-1), vec3(1)), kFogSigma, vec3(0.8f), g);
  return s;
}

// Results in double: v 3 per point, g 9 per point (layout of InScatterBatch).
struct Eval {
  std::vector<double> v, g;
};

Eval evaluate(const DeviceScene& ds, bool fp64, const std::vector<float>& pts, const std::vector<float>* dirs,
              int samples, uint32_t seed) {
  InScatterBatch b = make_batch(pts, dirs, samples, seed);
  Eval e;
  e.v.resize(3 * b.count);
  e.g.resize(9 * b.count);
  if (fp64) {
    single_scatter_fp64(ds, b, e.v.data(), e.g.data());
  } else {
    std::vector<float> v(3 * b.count), g(9 * b.count);
    single_scatter_device(ds, b, v.data(), g.data());
    e.v.assign(v.begin(), v.end());
    e.g.assign(g.begin(), g.end());
  }
  return e;
}

// Central differences along each axis with common random numbers: a displaced point keeps the
// index of the point it displaces, so it draws the same samples (and the same points on area
// lights). The step actually taken is float(x + h) - float(x - h), exact in double, so the FD is
// not spoiled by rounding the displaced coordinates to float.
struct FiniteDifferences {
  std::vector<double> d;     // 9 per point, layout of Eval::g
  std::vector<double> vmax;  // 3 per point: max |L| over the displaced evaluations
};

FiniteDifferences central_differences(const DeviceScene& ds, bool fp64, const std::vector<float>& pts,
                                      const std::vector<float>* dirs, int samples, uint32_t seed, double h) {
  const size_t n = pts.size() / 3;
  FiniteDifferences fd;
  fd.d.assign(9 * n, 0.0);
  fd.vmax.assign(3 * n, 0.0);
  for (int k = 0; k < 3; ++k) {
    std::vector<float> plus = pts, minus = pts;
    for (size_t i = 0; i < n; ++i) {
      plus[3 * i + k] = float(double(pts[3 * i + k]) + h);
      minus[3 * i + k] = float(double(pts[3 * i + k]) - h);
    }
    Eval ep = evaluate(ds, fp64, plus, dirs, samples, seed), em = evaluate(ds, fp64, minus, dirs, samples, seed);
    for (size_t i = 0; i < n; ++i) {
      double step = double(plus[3 * i + k]) - double(minus[3 * i + k]);
      for (int c = 0; c < 3; ++c) {
        fd.d[9 * i + 3 * c + k] = (ep.v[3 * i + c] - em.v[3 * i + c]) / step;
        fd.vmax[3 * i + c] = std::max({fd.vmax[3 * i + c], std::fabs(ep.v[3 * i + c]), std::fabs(em.v[3 * i + c])});
      }
    }
  }
  return fd;
}

// |d^3 L / dx_k^3| from the FP64 reference's analytic gradient, by a second difference with step H:
// the truncation error of a central difference with step h is h^2 / 6 times it.
std::vector<double> third_derivatives(const DeviceScene& ds, const std::vector<float>& pts,
                                      const std::vector<float>* dirs, int samples, uint32_t seed, const Eval& at,
                                      double H) {
  const size_t n = pts.size() / 3;
  std::vector<double> d3(9 * n, 0.0);
  for (int k = 0; k < 3; ++k) {
    std::vector<float> plus = pts, minus = pts;
    for (size_t i = 0; i < n; ++i) {
      plus[3 * i + k] = float(double(pts[3 * i + k]) + H);
      minus[3 * i + k] = float(double(pts[3 * i + k]) - H);
    }
    Eval ep = evaluate(ds, true, plus, dirs, samples, seed), em = evaluate(ds, true, minus, dirs, samples, seed);
    for (size_t i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) {
        size_t j = 9 * i + 3 * c + k;
        d3[j] = std::fabs(ep.g[j] - 2 * at.g[j] + em.g[j]) / (H * H);
      }
  }
  return d3;
}

double norm3(const double* g) { return std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]); }

struct GradientCase {
  std::string name;
  Scene scene;
  std::vector<float> points;
  std::vector<float> directions;  // empty: direction-free query
};

// Step of the FP32 finite differences: ~1e-3 of the scene (2 m box, lights 0.3..2.5 m away).
constexpr double kH32 = 2e-3;
// Step of the FP64 finite differences (cancellation eps64 |L| / h ~ 1e-11 |L|, truncation
// h^2 |L'''| / 6 ~ 1e-10 |L'|: both far below every tolerance below).
constexpr double kH64 = 1e-5;

// Every point of the case must be lit (checked), the light alone in the scene (selection pdf 1).
void check_gradient_case(const GradientCase& gc) {
  SCOPED_TRACE(gc.name);
  DeviceScene ds(shared_device(), gc.scene);
  ASSERT_EQ(ds.lights.size(), 1u) << "one light per scene: its selection probability is then 1";
  const int samples = 16;
  const uint32_t seed = 11;
  const std::vector<float>* dirs = gc.directions.empty() ? nullptr : &gc.directions;
  const size_t n = gc.points.size() / 3;
  Eval ker = evaluate(ds, false, gc.points, dirs, samples, seed), ref = evaluate(ds, true, gc.points, dirs, samples, seed);
  FiniteDifferences fd64 = central_differences(ds, true, gc.points, dirs, samples, seed, kH64);
  FiniteDifferences fd32 = central_differences(ds, false, gc.points, dirs, samples, seed, kH32);
  std::vector<double> d3 = third_derivatives(ds, gc.points, dirs, samples, seed, ref, 0.02);
  double worst_ref = 0, worst_a = 0, worst_b = 0, worst_value = 0;
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      SCOPED_TRACE("point " + std::to_string(i) + " channel " + std::to_string(c));
      const double L = ref.v[3 * i + c], gnorm = norm3(&ref.g[9 * i + 3 * c]);
      ASSERT_GT(L, 0.0) << "the case's points are meant to be lit";
      ASSERT_GT(gnorm, 0.0);
      // Kernel value vs the FP64 reference: FP32 rounding through r, exp(-tau), the phase and the
      // 16-sample sum stays ~1e-6 relative; 1e-4 as in the kernel-vs-reference test.
      double ev = std::fabs(ker.v[3 * i + c] - L) / L;
      worst_value = std::max(worst_value, ev);
      EXPECT_LE(ev, 1e-4);
      for (int k = 0; k < 3; ++k) {
        const size_t j = 9 * i + 3 * c + k;
        // (0) The FP64 analytic gradient is the derivative of the FP64 estimator: the FD's own error is
        // ~1e-10 of |grad| (see kH64), so 1e-6 of |grad| leaves margin and still catches a wrong or
        // missing term (checked by mutation: dropping the crossing terms, their (1 - t_b) factor,
        // flipping their normal, 2 -> 1.99 in grad 1/r^2 or the spot's 1/sin each fail this test).
        double e0 = std::fabs(ref.g[j] - fd64.d[j]) / gnorm;
        worst_ref = std::max(worst_ref, e0);
        EXPECT_LE(e0, 1e-6) << "FP64 analytic " << ref.g[j] << " vs FP64 FD " << fd64.d[j] << " axis " << k;
        // (a) Kernel gradient vs FD of the FP64 reference: only the kernel's FP32 evaluation of the
        // same formulas differs (~1e-6 of |grad|); 1e-4 of |grad| per component.
        double ea = std::fabs(ker.g[j] - fd64.d[j]) / gnorm;
        worst_a = std::max(worst_a, ea);
        EXPECT_LE(ea, 1e-4) << "kernel " << ker.g[j] << " vs FP64 FD " << fd64.d[j] << " axis " << k;
        // (b) Kernel gradient vs FD of the kernel itself, step kH32:
        //   cancellation: each FP32 evaluation of L carries up to ~16 ulp relative error (r, exp, the
        //     sample sum), so the difference quotient is off by 2 * 16 eps32 |L| / (2h);
        //   truncation: h^2 |L'''| / 6, |L'''| measured on the reference (x2 for its own error);
        //   plus the kernel's own 1e-4 of |grad| from (a).
        double tol_b = 16 * FLT_EPSILON * fd32.vmax[3 * i + c] / kH32 + kH32 * kH32 / 6 * 2 * d3[j] + 1e-4 * gnorm;
        double eb = std::fabs(ker.g[j] - fd32.d[j]);
        worst_b = std::max(worst_b, eb / tol_b);
        EXPECT_LE(eb, tol_b) << "kernel " << ker.g[j] << " vs kernel FD " << fd32.d[j] << " axis " << k;
      }
    }
  std::printf("[ gradient ] %-34s value %.1e  FP64: analytic-FD %.1e  kernel-FD64 %.1e  kernel-FD32 %.2f of tol\n",
              gc.name.c_str(), worst_value, worst_ref, worst_a, worst_b);
}

// Points well inside the fog box, away from the lights of the gradient cases, and directions for
// g != 0 (not normalized: the API normalizes).
const std::vector<float> kLitPoints = {0.0f, -0.2f, 0.0f, 0.3f, -0.5f, 0.2f, -0.4f, 0.1f, -0.3f,
                                       0.5f, -0.1f, -0.5f, -0.2f, -0.6f, 0.4f, 0.1f, 0.0f, 0.6f};
const std::vector<float> kLitDirections = {0, 0, 1, 1, 0.2f, 0, 0.3f, -0.8f, 0.5f, -0.6f, 0.6f, 0.2f, 0.1f, 1, 0.1f,
                                           -0.5f, -0.5f, -0.7f};

// A downward-facing emissive triangle (normal -y) at height y.
Mesh emitter_triangle(float y) {
  return make_triangle(vec3(-0.3f, y, -0.3f), vec3(0.3f, y, -0.3f), vec3(0.0f, y, 0.3f));
}

std::vector<GradientCase> gradient_cases(float g, bool with_directions, bool occluder) {
  struct LightCase {
    std::string name;
    std::function<void(Scene&)> add;
    std::vector<float> points;
  };
  const vec3 I(3.0f, 2.5f, 2.0f);
  // The spot's points: inside the beam (2.8 deg off axis) and in the fall-off (~24 and ~30 deg;
  // beam 20, cutoff 40), none within 3 deg of an edge.
  const std::vector<float> spot_points = {0.05f, -0.3f, 0.1f, 0.6f, 0.5f, 0.62f, -0.5f, 0.3f, 0.55f};
  const std::vector<float> cosine_points = {0.0f, -0.2f, 0.0f, 0.3f, -0.5f, 0.2f, -0.4f, 0.1f, -0.3f, 0.5f, -0.1f, -0.5f};
  std::vector<LightCase> lights = {
      {"point in fog", [&](Scene& s) { s.lights.push_back(point_light(vec3(0.25f, 0.6f, -0.15f), I)); }, kLitPoints},
      {"point outside fog", [&](Scene& s) { s.lights.push_back(point_light(vec3(0.4f, 2.2f, 0.3f), I)); }, kLitPoints},
      {"cosine in fog",
       [&](Scene& s) { s.lights.push_back(cosine_light(vec3(0.1f, 0.85f, 0.05f), vec3(0.2f, -1, 0.1f), I)); },
       cosine_points},
      {"cosine outside fog",
       [&](Scene& s) { s.lights.push_back(cosine_light(vec3(0.2f, 2.0f, -0.1f), vec3(0, -1, 0), I)); }, cosine_points},
      {"spot outside fog",
       [&](Scene& s) { s.lights.push_back(spot_light(vec3(0, 2.0f, 0), vec3(0, -1, 0), I * 2.0f, 40, 20)); },
       spot_points},
      // Area lights: one emissive triangle facing the points. An emissive rectangle is two area lights
      // whose selection probabilities (importance at their centroids) depend on x; the estimator's
      // gradient grad f / pdf leaves out d pdf / dx by design (unbiased for grad E, not the derivative
      // of one sample), so CRN FD of a rectangle differs from it by 0.05..1.8% at these points
      // (measured). A single triangle has pdf 1, and its 16 sample points are fixed on its area.
      {"area in fog", [&](Scene& s) { add_surface(s, emitter_triangle(0.8f), vec3(0.5f), I); }, kLitPoints},
      {"area outside fog", [&](Scene& s) { add_surface(s, emitter_triangle(1.6f), vec3(0.5f), I); }, kLitPoints},
      {"directional", [&](Scene& s) { s.lights.push_back(directional_light(vec3(0.3f, -1, 0.2f), I)); }, kLitPoints},
  };
  std::vector<GradientCase> cases;
  for (const LightCase& lc : lights) {
    GradientCase c;
    c.name = lc.name + (g == 0.0f ? ", g=0" : ", g=0.7") + (with_directions ? "" : ", no directions");
    c.scene = fog_box_scene(g);
    lc.add(c.scene);
    c.points = lc.points;
    if (with_directions) c.directions.assign(kLitDirections.begin(), kLitDirections.begin() + c.points.size());
    if (occluder) {
      // A slab (a blocking surface) between every light above and the points below it.
      add_surface(c.scene, make_box(vec3(-0.35f, 0.05f, -0.35f), vec3(0.35f, 0.15f, 0.35f)), vec3(0.5f), vec3(0));
      c.name += ", occluded";
    }
    cases.push_back(std::move(c));
  }
  return cases;
}

}  // namespace

TEST(SingleScatter, GradientMatchesFiniteDifferencesIsotropic) {
  for (const GradientCase& c : gradient_cases(0.0f, true, false)) check_gradient_case(c);
  for (const GradientCase& c : gradient_cases(0.0f, false, false)) check_gradient_case(c);
}

TEST(SingleScatter, GradientMatchesFiniteDifferencesForwardScattering) {
  for (const GradientCase& c : gradient_cases(0.7f, true, false)) check_gradient_case(c);
}

TEST(SingleScatter, ShadowedPointsHaveExactlyZeroValueAndGradient) {
  // Points under the slab of gradient_cases(..., occluder = true), in the umbra of every light of
  // those cases (checked by hand with margin >= 0.1 m to the shadow edge): every connection is
  // blocked, so the value, the gradient and their FD must all be exactly 0 (visibility is held
  // constant: a blocked sample adds nothing, not a tiny number). The same points without the slab
  // are lit, so the zeros come from the shadow and not from, e.g., the light's profile.
  const std::vector<float> shadowed = {0.0f, -0.4f, 0.0f, 0.05f, -0.7f, -0.05f, -0.05f, -0.3f, 0.05f};
  for (float g : {0.0f, 0.7f}) {
    std::vector<GradientCase> open = gradient_cases(g, true, false), blocked = gradient_cases(g, true, true);
    for (size_t c = 0; c < blocked.size(); ++c) {
      SCOPED_TRACE(blocked[c].name);
      const std::vector<float> dirs(kLitDirections.begin(), kLitDirections.begin() + shadowed.size());
      DeviceScene lit(shared_device(), open[c].scene), dark(shared_device(), blocked[c].scene);
      Eval lit_ker = evaluate(lit, false, shadowed, &dirs, 16, 3);
      for (size_t i = 0; i < shadowed.size() / 3; ++i) EXPECT_GT(lit_ker.v[3 * i], 0.0) << "point " << i;
      for (bool fp64 : {false, true}) {
        Eval e = evaluate(dark, fp64, shadowed, &dirs, 16, 3);
        for (double v : e.v) EXPECT_EQ(v, 0.0) << (fp64 ? "reference" : "kernel");
        for (double v : e.g) EXPECT_EQ(v, 0.0) << (fp64 ? "reference" : "kernel");
        FiniteDifferences fd = central_differences(dark, fp64, shadowed, &dirs, 16, 3, fp64 ? kH64 : kH32);
        for (double v : fd.d) EXPECT_EQ(v, 0.0) << (fp64 ? "reference FD" : "kernel FD");
      }
    }
  }
}

namespace {

// The 16-light fog scene of the kernel-vs-reference comparison: 4 point, 3 spot, 3 cosine,
// 2 directional lights and two emissive rectangles (4 area-light triangles), inside and outside a
// 4 m fog box. Placed so that no light connection from a point in [-1.8, 1.8]^3 can pass an
// emitter's edge (the emitters are blocking surfaces; their edges would be shadow edges): the
// rectangles sit at y = -1.9 (facing up) and x = -1.9 (facing +x), every point-like light has
// x, y >= -1.5, and both directional lights arrive from +x +y.
Scene many_light_scene(float g) {
  Scene s;
  s.camera.origin = vec3(0, 0, 1.5f);
  s.camera.target = vec3(0, 0, 0);
  add_medium(s, make_box(vec3(-2), vec3(2)), vec3(0.3f, 0.45f, 0.6f), vec3(0.8f), g);
  s.lights.push_back(point_light(vec3(0.5f, 1.2f, -0.3f), vec3(4)));
  s.lights.push_back(point_light(vec3(-1.2f, 0.4f, 0.8f), vec3(2, 3, 1)));
  s.lights.push_back(point_light(vec3(1.5f, -1.0f, 1.1f), vec3(1.5f)));
  s.lights.push_back(point_light(vec3(0.3f, 2.6f, 0.2f), vec3(8)));  // outside the fog
  s.lights.push_back(spot_light(vec3(0, 1.8f, 0), vec3(0, -1, 0), vec3(10), 35, 25));
  s.lights.push_back(spot_light(vec3(1.8f, 0.5f, -1.5f), vec3(-1, -0.2f, 1), vec3(6), 50, 30));
  s.lights.push_back(spot_light(vec3(-0.5f, 2.8f, -0.5f), vec3(0.1f, -1, 0.2f), vec3(20), 30, 10));  // outside
  s.lights.push_back(cosine_light(vec3(-1.5f, 1.5f, -1.5f), vec3(1, -1, 1), vec3(5)));
  s.lights.push_back(cosine_light(vec3(1.0f, -1.5f, 0.0f), vec3(0, 1, 0), vec3(3)));
  s.lights.push_back(cosine_light(vec3(2.6f, 0.0f, 0.3f), vec3(-1, 0, 0), vec3(6)));  // outside
  s.lights.push_back(directional_light(vec3(-0.3f, -1, 0.2f), vec3(1)));
  s.lights.push_back(directional_light(vec3(-0.5f, -0.8f, 0.3f), vec3(0.5f, 0.6f, 0.8f)));
  add_surface(s, make_rectangle(vec3(0, -1.9f, 0), vec3(0, 0, 0.5f), vec3(0.5f, 0, 0)), vec3(0.5f), vec3(3));
  add_surface(s, make_rectangle(vec3(-1.9f, 0, 0), vec3(0, 0.4f, 0), vec3(0, 0, 0.4f)), vec3(0.5f), vec3(2, 1.5f, 1));
  return s;
}

// Uniform points in a cube and unit directions, from the project's own PCG stream (portable).
std::vector<float> random_points(size_t n, float half, uint64_t seed) {
  vrc_rng rng = vrc_rng_seed(0, 0, seed);
  std::vector<float> p(3 * n);
  for (float& v : p) v = (2 * vrc_rng_float(&rng) - 1) * half;
  return p;
}

std::vector<float> random_directions(size_t n, uint64_t seed) {
  vrc_rng rng = vrc_rng_seed(1, 0, seed);
  std::vector<float> d(3 * n);
  for (size_t i = 0; i < n; ++i) {
    double z = 2 * vrc_rng_float(&rng) - 1, phi = 2 * M_PI * vrc_rng_float(&rng), s = std::sqrt(1 - z * z);
    d[3 * i] = float(s * std::cos(phi));
    d[3 * i + 1] = float(s * std::sin(phi));
    d[3 * i + 2] = float(z);
  }
  return d;
}

// The selection importances the reference computes (lib/reference/single_scatter_fp64.cpp,
// HostScene::importance), in double, for the CDF-margin test below.
std::vector<double> host_importances(const DeviceScene& ds, fp64::vrc_real3 x, double sigma) {
  std::vector<double> q;
  const double eps = ds.info().ray_epsilon;
  for (const vrc_light& l : ds.lights) {
    double area = 0;
    fp64::vrc_real3 position = fp64::from_cl(l.position), axis = fp64::from_cl(l.direction), I = fp64::from_cl(l.intensity);
    double lum = 0.2126 * I.x + 0.7152 * I.y + 0.0722 * I.z;
    if (l.type == VRC_LIGHT_AREA) {
      const vrc_triangle& t = ds.triangles[l.triangle];
      fp64::vrc_real3 a = fp64::from_cl(t.e1), b = fp64::from_cl(t.e2), n = fp64::cross(a, b);
      area = 0.5 * fp64::length(n);
      axis = n / (2 * area);
      position = fp64::from_cl(t.v0) + (a + b) * (1.0 / 3.0);
    }
    q.push_back(fp64::vrc_light_importance(l.type, lum, position, axis, l.cos_cutoff, l.cos_beam, l.cutoff,
                                           l.inv_transition, area, x, sigma, eps));
  }
  return q;
}

// Why a point is excluded from the comparison at 1e-4 (empty: well conditioned).
std::string ill_conditioned(const DeviceScene& ds, const float* p, size_t index, int samples, uint32_t seed) {
  const fp64::vrc_real3 x{p[0], p[1], p[2]};
  const vrc_medium& m = ds.media[0];
  const double sigma = (double(m.sigma_t.s[0]) + m.sigma_t.s[1] + m.sigma_t.s[2]) / 3;
  // (1) Light selection. The kernel sums the importances in FP32 (relative error a few ulp per term,
  // <= ~16 * 4 * 6e-8 ~ 4e-6 of the total over 16 lights), so a target u * total within 1e-5 of the
  // total of a CDF step may pick the neighbouring light in one of the two. That is legitimate (a
  // tie at the rounding level between two valid choices) but makes the two estimates differ by
  // O(1); such points are excluded (the sample sequence is replayed here exactly: same rng, same key).
  std::vector<double> q = host_importances(ds, x, sigma);
  double total = 0;
  for (double v : q) total += v;
  const unsigned key = unsigned(vrc_splitmix64((vrc_ulong(seed) << 32) ^ vrc_ulong(index)));
  for (int k = 0; k < samples; ++k) {
    vrc_rng rng = vrc_rng_seed(vrc_ulong(index), vrc_ulong(k), vrc_ulong(seed));
    double target = double(vrc_stratified(k, samples, key, 0, &rng)) * total, acc = 0;
    for (double v : q) {
      acc += v;
      if (std::fabs(target - acc) < 1e-5 * total) return "CDF tie";
    }
  }
  // (2) Kinks of the emission profiles (value continuous, gradient not): a spot's beam and cutoff
  // cones, a cosine light's horizon. The kernel's FP32 cosine is off by ~1e-7, its angle by
  // <= ~1e-6 rad away from the axis, so a band of 0.01 degree (1.7e-4 rad) around each kink, and
  // |cos| < 1e-4 at a horizon, holds every point where the two could fall on different sides.
  for (const vrc_light& l : ds.lights) {
    if (l.type == VRC_LIGHT_SPOT || l.type == VRC_LIGHT_COSINE) {
      fp64::vrc_real3 w = fp64::normalize(x - fp64::from_cl(l.position));
      double c = fp64::dot(w, fp64::from_cl(l.direction));
      if (l.type == VRC_LIGHT_COSINE && std::fabs(c) < 1e-4) return "cosine horizon";
      double angle = std::acos(std::min(1.0, std::max(-1.0, c)));
      double beam = std::acos(double(l.cos_beam)), cut = double(l.cutoff);
      if (l.type == VRC_LIGHT_SPOT && (std::fabs(angle - beam) < 0.01 * M_PI / 180 || std::fabs(angle - cut) < 0.01 * M_PI / 180))
        return "spot cone edge";
    }
  }
  return "";
}

}  // namespace

TEST(SingleScatter, KernelMatchesFp64ReferenceWithSixteenLights) {
  // The kernel (FP32) against the FP64 host reference with the same sample sequence, at random
  // points of a 16-light fog scene: the same light choices, the same area-light points, the same
  // transmittance through boundaries. Tolerance: 1e-4 relative, per channel, on the value and on
  // the gradient vector (|g_kernel - g_ref| <= 1e-4 |g_ref|, the gradient's own scale: a component
  // near 0 is as accurate as the others in absolute terms, not relatively).
  const size_t n = 256;
  const int samples = 8;
  const uint32_t seed = 5;
  const std::vector<float> pts = random_points(n, 1.8f, 77), dirs = random_directions(n, 78);
  for (float g : {0.0f, 0.5f}) {
    SCOPED_TRACE(g);
    DeviceScene ds(shared_device(), many_light_scene(g));
    ASSERT_EQ(ds.lights.size(), 16u);
    const std::vector<float>* d = g != 0.0f ? &dirs : nullptr;
    Eval ker = evaluate(ds, false, pts, d, samples, seed), ref = evaluate(ds, true, pts, d, samples, seed);
    size_t compared = 0, ties = 0, kinks = 0;
    double worst_v = 0, worst_g = 0;
    std::set<int> chosen_kinds;
    for (size_t i = 0; i < n; ++i) {
      std::string why = ill_conditioned(ds, &pts[3 * i], i, samples, seed);
      if (!why.empty()) {
        (why == "CDF tie" ? ties : kinks)++;
        continue;
      }
      ++compared;
      for (int c = 0; c < 3; ++c) {
        const double L = ref.v[3 * i + c], gn = norm3(&ref.g[9 * i + 3 * c]);
        ASSERT_GT(L, 0.0) << "point " << i;
        double ev = std::fabs(ker.v[3 * i + c] - L) / L;
        double dg[3] = {ker.g[9 * i + 3 * c] - ref.g[9 * i + 3 * c], ker.g[9 * i + 3 * c + 1] - ref.g[9 * i + 3 * c + 1],
                        ker.g[9 * i + 3 * c + 2] - ref.g[9 * i + 3 * c + 2]};
        double eg = norm3(dg) / gn;
        worst_v = std::max(worst_v, ev);
        worst_g = std::max(worst_g, eg);
        EXPECT_LE(ev, 1e-4) << "point " << i << " channel " << c << ": " << ker.v[3 * i + c] << " vs " << L;
        EXPECT_LE(eg, 1e-4) << "point " << i << " channel " << c;
      }
    }
    std::printf("[ 16 lights] g=%.1f: %zu of %zu points compared (%zu CDF ties, %zu profile kinks excluded), "
                "worst relative error value %.2e gradient %.2e\n",
                g, compared, n, ties, kinks, worst_v, worst_g);
    // The exclusions must stay rare, or the comparison would say little.
    EXPECT_GE(compared, n * 9 / 10);
  }
}

TEST(SingleScatter, SingularPointsGiveFiniteResults) {
  // Every light kind in one scene with several media, and points where the integrand is singular,
  // clamped or degenerate. Value and gradient must be finite everywhere, in the kernel and in the
  // reference; where nothing can scatter (outside every medium) or nothing gets through (the dense
  // medium) the value is exactly 0.
  Scene s;
  s.camera.origin = vec3(0, 0, 0.9f);
  add_medium(s, make_box(vec3(-1), vec3(1)), kFogSigma, vec3(0.8f), 0.3f);                               // A
  add_medium(s, make_box(vec3(2, -0.5f, -0.5f), vec3(3, 0.5f, 0.5f)), vec3(0), vec3(0.8f), 0.0f);         // B: sigma_t 0
  add_medium(s, make_box(vec3(-3, -0.5f, -0.5f), vec3(-2, 0.5f, 0.5f)), vec3(2000), vec3(0.8f), 0.0f);    // C: tau >= 1000
  add_medium(s, make_box(vec3(-3, 1.5f, -0.5f), vec3(-2, 2.5f, 0.5f)), vec3(200), vec3(0.8f), 0.0f);      // C2: tau >= 100
  add_medium(s, make_box(vec3(-0.5f, -0.5f, -3), vec3(0.5f, 0.5f, -2)), vec3(0.5f), vec3(0.8f), 0.999f);   // D
  add_medium(s, make_box(vec3(-0.5f, -0.5f, 2), vec3(0.5f, 0.5f, 3)), vec3(0.5f), vec3(0.8f), -0.999f);   // E
  const vec3 P(0.2f, 0.3f, -0.1f), S(-0.3f, 0.5f, 0.4f);
  s.lights.push_back(point_light(P, vec3(3)));
  s.lights.push_back(spot_light(S, vec3(0, -1, 0), vec3(5), 60, 40));
  s.lights.push_back(directional_light(vec3(0.2f, -1, 0.1f), vec3(1)));
  add_surface(s, emitter_triangle(0.7f), vec3(0.5f), vec3(2));                                          // area light
  add_surface(s, make_rectangle(vec3(0, -0.6f, 0), vec3(0, 0, 0.8f), vec3(0.8f, 0, 0)), vec3(0.5f), vec3(0));  // floor
  DeviceScene ds(shared_device(), s);

  struct Case {
    const char* what;
    vec3 x, dir;
    enum { kAny, kZero, kPositive } expect;
  };
  const vec3 to_P_from_D = P - vec3(0, 0, -2.5f), to_P_from_E = P - vec3(0, 0, 2.5f);
  const std::vector<Case> cases = {
      {"exactly on the point light", P, vec3(0, 0, 1), Case::kAny},
      {"1e-6 m from the point light", P + vec3(1e-6f, 0, 0), vec3(1, 0, 0), Case::kAny},
      {"exactly on the spot light", S, vec3(0, 1, 0), Case::kAny},
      {"on the area light (its centroid)", vec3(0, 0.7f, -0.1f), vec3(0, -1, 0), Case::kAny},
      {"on the area light (a vertex)", vec3(0.3f, 0.7f, -0.3f), vec3(1, 1, 0), Case::kAny},
      {"on the diffuse floor", vec3(0.1f, -0.6f, 0.2f), vec3(0, 1, 0), Case::kAny},
      {"outside every medium, far", vec3(5, 5, 5), vec3(0, 0, 1), Case::kZero},
      {"outside every medium, between boxes", vec3(1.5f, 0, 0), vec3(-1, 0, 0), Case::kZero},
      {"on a boundary face", vec3(1.0f, 0.1f, 0.2f), vec3(1, 0, 0), Case::kAny},
      {"on the top face", vec3(0.3f, 1.0f, -0.2f), vec3(0, -1, 0), Case::kAny},
      {"on a boundary corner", vec3(1, 1, 1), vec3(1, 1, 1), Case::kAny},
      {"on a boundary edge", vec3(-1, -1, 0.3f), vec3(0, 0, 1), Case::kAny},
      {"on the sigma_t = 0 medium's face", vec3(2, 0, 0), vec3(1, 0, 0), Case::kAny},
      {"inside the sigma_t = 0 medium", vec3(2.5f, 0, 0), vec3(0, 0, 1), Case::kPositive},
      {"in the dense medium (tau >= 1000)", vec3(-2.5f, 0, 0), vec3(0, 0, 1), Case::kZero},
      {"in the dense medium (tau >= 100)", vec3(-2.5f, 2, 0), vec3(0, 0, 1), Case::kAny},
      {"g = 0.999, looking along the light", vec3(0, 0, -2.5f), to_P_from_D, Case::kPositive},
      {"g = 0.999, looking across", vec3(0, 0, -2.5f), vec3(1, 0, 0), Case::kPositive},
      {"g = -0.999, looking against the light", vec3(0, 0, 2.5f), -to_P_from_E, Case::kPositive},
      {"g = -0.999, looking along the light", vec3(0, 0, 2.5f), to_P_from_E, Case::kPositive},
  };
  std::vector<float> pts, dirs;
  for (const Case& c : cases) {
    for (int k = 0; k < 3; ++k) pts.push_back(c.x[k]);
    for (int k = 0; k < 3; ++k) dirs.push_back(c.dir[k]);
  }
  for (bool with_dirs : {true, false})
    for (bool fp64 : {false, true}) {
      Eval e = evaluate(ds, fp64, pts, with_dirs ? &dirs : nullptr, 16, 9);
      for (size_t i = 0; i < cases.size(); ++i) {
        SCOPED_TRACE(std::string(cases[i].what) + (fp64 ? ", reference" : ", kernel") +
                     (with_dirs ? "" : ", no directions"));
        for (int c = 0; c < 3; ++c) {
          const double v = e.v[3 * i + c];
          EXPECT_TRUE(std::isfinite(v)) << v;
          for (int k = 0; k < 3; ++k) EXPECT_TRUE(std::isfinite(e.g[9 * i + 3 * c + k])) << e.g[9 * i + 3 * c + k];
          if (cases[i].expect == Case::kZero) {
            EXPECT_EQ(v, 0.0);
            if (std::string(cases[i].what).find("outside") != std::string::npos) {
              for (int k = 0; k < 3; ++k) EXPECT_EQ(e.g[9 * i + 3 * c + k], 0.0);
            }
          }
          if (cases[i].expect == Case::kPositive) {
            EXPECT_GT(v, 0.0);
          }
        }
      }
      // The HG peaks survive: p(1) = (1 - g^2) / (4 pi (1 - g)^3) ~ 1.6e5 toward the point light vs
      // p(0) ~ 1.6e-4 across. (The peak value itself is ill-conditioned in FP32: 1 + g^2 - 2 g c
      // cancels to ~1e-6 from terms ~2, so the kernel and the reference may differ there by ~10%;
      // such points are not in the 1e-4 comparison.)
      if (with_dirs) {
        for (size_t peak : {16u, 18u}) EXPECT_GT(e.v[3 * peak], 100 * e.v[3 * (peak + 1)]) << cases[peak].what;
      }
      // exp(-100) and beyond: nothing measurable gets through C2 (FP32 underflows to a denormal or 0).
      for (int c = 0; c < 3; ++c) EXPECT_LT(e.v[3 * 15 + c], 1e-30);
    }
}

namespace {

const char* kApiScene = R"({
  "camera": {"origin": [0, 0, 0.9], "target": [0, 0, 0]},
  "shapes": [{"type": "rectangle", "center": [0, 0.8, 0], "u": [0.3, 0, 0], "v": [0, 0, 0.3], "emission": [2, 2, 2]}],
  "media": [{"sigma_t": [0.5, 0.8, 1.1], "albedo": 0.8, "g": 0.5,
             "shape": {"type": "box", "min": [-1, -1, -1], "max": [1, 1, 1]}}],
  "lights": [{"type": "point", "position": [0.2, 0.3, -0.1], "intensity": 3},
             {"type": "spot", "position": [0, 2, 0], "direction": [0, -1, 0], "intensity": 10, "cutoff_angle": 40},
             {"type": "directional", "direction": [0.3, -1, 0.2], "irradiance": 1}]
})";

// The call's return code, the thread's pending error (same code, a message naming the function and
// containing `part`), and the outputs left as they were.
::testing::AssertionResult query_fails(VRCError got, VRCError want, const std::string& part,
                                       const std::vector<float>& radiance, const std::vector<float>& gradient) {
  const char* message = nullptr;
  VRCError pending = vrcGetError(nullptr, &message);
  std::string m = message ? message : "";
  if (got != want) return ::testing::AssertionFailure() << "returned " << got << ", expected " << want << " (" << m << ")";
  if (pending != want) return ::testing::AssertionFailure() << "pending error " << pending << ", expected " << want;
  if (m.find("vrcQueryInScattering") != 0 || m.find(part) == std::string::npos)
    return ::testing::AssertionFailure() << "message \"" << m << "\" lacks \"" << part << "\"";
  for (float v : radiance)
    if (v != 7.0f) return ::testing::AssertionFailure() << "radiance was written on error";
  for (float v : gradient)
    if (v != 7.0f) return ::testing::AssertionFailure() << "gradient was written on error";
  return ::testing::AssertionSuccess();
}

}  // namespace

TEST(SingleScatter, CApiQueryChecksItsArgumentsAndMatchesTheInternalCall) {
  vrcGetError(nullptr, nullptr);
  VRCDevice device = vrcNewDevice(nullptr);
  ASSERT_NE(device, nullptr);
  VRCScene scene = vrcNewScene(device);
  ASSERT_NE(scene, nullptr);
  ASSERT_EQ(vrcSceneLoadString(scene, kApiScene, nullptr), VRC_ERROR_NONE);
  const size_t n = 3;
  const std::vector<float> pts = {0, -0.2f, 0, 0.3f, -0.5f, 0.2f, -0.4f, 0.1f, -0.3f};
  const std::vector<float> dirs = {0, 0, 1, 1, 0.2f, 0, 0.3f, -0.8f, 0.5f};
  std::vector<float> rad(3 * n, 7.0f), grad(9 * n, 7.0f);
  const unsigned L = VRC_COMPONENT_SS_LIGHTS;
  const VRCError ARG = VRC_ERROR_INVALID_ARGUMENT;

  // Loaded but not committed yet.
  EXPECT_TRUE(query_fails(vrcQueryInScattering(scene, pts.data(), dirs.data(), n, L, 16, 1, rad.data(), grad.data()),
                          VRC_ERROR_INVALID_OPERATION, "not committed", rad, grad));
  ASSERT_EQ(vrcCommitScene(scene), VRC_ERROR_NONE);

  EXPECT_TRUE(query_fails(vrcQueryInScattering(nullptr, pts.data(), dirs.data(), n, L, 16, 1, rad.data(), grad.data()),
                          ARG, "scene is NULL", rad, grad));
  EXPECT_TRUE(query_fails(vrcQueryInScattering(scene, nullptr, dirs.data(), n, L, 16, 1, rad.data(), grad.data()),
                          ARG, "points is NULL", rad, grad));
  EXPECT_TRUE(query_fails(vrcQueryInScattering(scene, pts.data(), dirs.data(), n, L, 16, 1, nullptr, grad.data()),
                          ARG, "radiance is NULL", rad, grad));
  EXPECT_TRUE(query_fails(vrcQueryInScattering(scene, pts.data(), dirs.data(), 0, L, 16, 1, rad.data(), grad.data()),
                          ARG, "count is 0", rad, grad));
  EXPECT_TRUE(query_fails(vrcQueryInScattering(scene, pts.data(), dirs.data(), n, L, 0, 1, rad.data(), grad.data()),
                          ARG, "samples", rad, grad));
  EXPECT_TRUE(query_fails(vrcQueryInScattering(scene, pts.data(), dirs.data(), n, L, -3, 1, rad.data(), grad.data()),
                          ARG, "samples", rad, grad));
  std::vector<float> bad = pts;
  bad[4] = std::nanf("");
  EXPECT_TRUE(query_fails(vrcQueryInScattering(scene, bad.data(), dirs.data(), n, L, 16, 1, rad.data(), grad.data()),
                          ARG, "point 1 has a non-finite coordinate", rad, grad));
  bad = pts;
  bad[8] = INFINITY;
  EXPECT_TRUE(query_fails(vrcQueryInScattering(scene, bad.data(), dirs.data(), n, L, 16, 1, rad.data(), grad.data()),
                          ARG, "point 2 has a non-finite coordinate", rad, grad));
  std::vector<float> zero_dir = dirs;
  zero_dir[3] = zero_dir[4] = zero_dir[5] = 0.0f;
  EXPECT_TRUE(query_fails(vrcQueryInScattering(scene, pts.data(), zero_dir.data(), n, L, 16, 1, rad.data(), grad.data()),
                          ARG, "direction 1 is zero", rad, grad));
  EXPECT_TRUE(query_fails(vrcQueryInScattering(scene, pts.data(), dirs.data(), n, 0x8u, 16, 1, rad.data(), grad.data()),
                          ARG, "unknown bits", rad, grad));
  EXPECT_TRUE(query_fails(vrcQueryInScattering(scene, pts.data(), dirs.data(), n, L | 0x100u, 16, 1, rad.data(), grad.data()),
                          ARG, "unknown bits", rad, grad));
  EXPECT_TRUE(query_fails(vrcQueryInScattering(scene, pts.data(), dirs.data(), n, 0, 16, 1, rad.data(), grad.data()),
                          ARG, "components is 0", rad, grad));

  // A good call equals the internal single_scatter_device on the same scene, bit for bit, with and
  // without directions; the gradient output is optional.
  Scene internal;
  load_scene_json(internal, kApiScene, ".");
  DeviceScene ds(shared_device(), internal);
  for (bool with_dirs : {true, false}) {
    SCOPED_TRACE(with_dirs);
    ASSERT_EQ(vrcQueryInScattering(scene, pts.data(), with_dirs ? dirs.data() : nullptr, n, L, 16, 1234, rad.data(),
                                   grad.data()),
              VRC_ERROR_NONE);
    InScatterBatch b = make_batch(pts, with_dirs ? &dirs : nullptr, 16, 1234);
    std::vector<float> want_v(3 * n), want_g(9 * n);
    single_scatter_device(ds, b, want_v.data(), want_g.data());
    EXPECT_EQ(std::memcmp(rad.data(), want_v.data(), rad.size() * sizeof(float)), 0);
    EXPECT_EQ(std::memcmp(grad.data(), want_g.data(), grad.size() * sizeof(float)), 0);
    for (float v : rad) EXPECT_GT(v, 0.0f);
    std::vector<float> rad_only(3 * n, 7.0f);
    ASSERT_EQ(vrcQueryInScattering(scene, pts.data(), with_dirs ? dirs.data() : nullptr, n, L, 16, 1234,
                                   rad_only.data(), nullptr),
              VRC_ERROR_NONE);
    EXPECT_EQ(std::memcmp(rad_only.data(), want_v.data(), rad.size() * sizeof(float)), 0);
  }
  // The other components: the sum of the internal calls, each with the seed mixed with its bit.
  {
    const unsigned both = VRC_COMPONENT_SS_SURFACES | VRC_COMPONENT_MS;
    ASSERT_EQ(vrcQueryInScattering(scene, pts.data(), dirs.data(), n, both, 16, 99, rad.data(), grad.data()),
              VRC_ERROR_NONE);
    std::vector<float> sv(3 * n), sg(9 * n), mv(3 * n), mg(9 * n);
    surface_scatter_device(ds, make_batch(pts, &dirs, 16, 99u ^ (0x9E3779B9u * VRC_COMPONENT_SS_SURFACES)), sv.data(),
                           sg.data());
    multiple_scatter_device(ds, make_batch(pts, &dirs, 16, 99u ^ (0x9E3779B9u * VRC_COMPONENT_MS)), mv.data(),
                            mg.data());
    for (size_t i = 0; i < 3 * n; ++i) {
      EXPECT_EQ(rad[i], (0.0f + sv[i]) + mv[i]) << i;
      EXPECT_GT(rad[i], 0.0f) << i;
    }
    for (size_t i = 0; i < 9 * n; ++i) EXPECT_EQ(grad[i], (0.0f + sg[i]) + mg[i]) << i;
  }
  EXPECT_EQ(vrcGetError(nullptr, nullptr), VRC_ERROR_NONE);

  // An edit after the commit makes the scene uncommitted again.
  std::fill(rad.begin(), rad.end(), 7.0f);
  std::fill(grad.begin(), grad.end(), 7.0f);
  const float tri[9] = {0, -0.9f, 0, 0.1f, -0.9f, 0, 0, -0.9f, 0.1f};
  const uint32_t idx[3] = {0, 1, 2};
  const float albedo[3] = {0.5f, 0.5f, 0.5f}, black[3] = {0, 0, 0};
  ASSERT_EQ(vrcSceneAddMesh(scene, tri, 3, idx, 1, albedo, black), VRC_ERROR_NONE);
  EXPECT_TRUE(query_fails(vrcQueryInScattering(scene, pts.data(), dirs.data(), n, L, 16, 1, rad.data(), grad.data()),
                          VRC_ERROR_INVALID_OPERATION, "not committed", rad, grad));
  vrcReleaseScene(scene);
  vrcReleaseDevice(device);
}

TEST(SingleScatter, PermutationIsABijectionAndSamplesAreStratified) {
  const std::vector<unsigned> sizes = {1, 2, 3, 7, 16, 100, 1000};
  const std::vector<unsigned> keys = {0u, 1u, 2u, 0x9E3779B9u, 0xDEADBEEFu, 0xFFFFFFFFu, 12345u, 0x80000000u};
  for (unsigned n : sizes) {
    std::set<std::vector<unsigned>> distinct;
    for (unsigned key : keys) {
      std::vector<int> hits(n, 0);
      std::vector<unsigned> image(n);
      for (unsigned i = 0; i < n; ++i) {
        unsigned p = vrc_permute(i, n, key);
        ASSERT_LT(p, n) << "n " << n << " key " << key << " i " << i;
        hits[p]++;
        image[i] = p;
      }
      for (unsigned p = 0; p < n; ++p) ASSERT_EQ(hits[p], 1) << "n " << n << " key " << key << " image " << p;
      distinct.insert(image);
    }
    // The permutation depends on its key. (Only on ~2 log2(n) of its bits: for n = 7, 8 keys give 6
    // distinct permutations; over 4096 keys n = 16 gives 128 -- see the area-light bias test below.)
    if (n >= 7) {
      EXPECT_GE(distinct.size(), keys.size() / 2) << "n " << n;
    }
  }

  // The kernel's sequence (kernels/ss.cl): per point a key from (seed, point index), per sample k one
  // rng drawing dimensions 0, 1, 2 in turn. Dimension 0 is in stratum k, dimensions 1 and 2 in
  // stratum permute(k): so each of the n strata [s/n, (s+1)/n] holds exactly one sample per dimension.
  // Measured caveat (stratify.h, not fixed here): u = (float(s) + xi) / n is rounded, so when xi is
  // within ~s * 2^-24 of 0 or 1 the sample lands exactly on the stratum's boundary, one float ulp
  // outside (e.g. n = 100, seed 31, point 3, k = 45: u = 0.449999988 < 0.45). Harmless for the
  // estimate; it happens in ~2% of 1000-sample sets, never in 8000 sets of <= 16 samples. So: every
  // sample in its closed stratum widened by one ulp, and the strict count (floor(u n)) for n <= 16.
  for (unsigned n : sizes)
    for (uint32_t seed : {0u, 7u, 1234u})
      for (unsigned point : {0u, 3u, 99u}) {
        const unsigned key = unsigned(vrc_splitmix64((vrc_ulong(seed) << 32) ^ vrc_ulong(point)));
        std::vector<std::vector<int>> count(3, std::vector<int>(n, 0));
        for (unsigned k = 0; k < n; ++k) {
          vrc_rng rng = vrc_rng_seed(point, k, seed);
          for (unsigned dim = 0; dim < 3; ++dim) {
            const float u = vrc_stratified(k, n, key, dim, &rng);
            const unsigned s = vrc_stratum(k, n, key, dim);
            ASSERT_GE(u, 0.0f);
            ASSERT_LT(u, 1.0f);
            EXPECT_GE(double(std::nextafter(u, 2.0f)), double(s) / n) << "n " << n << " k " << k << " dim " << dim;
            EXPECT_LE(double(std::nextafter(u, -1.0f)), double(s + 1) / n) << "n " << n << " k " << k << " dim " << dim;
            count[dim][std::min(n - 1, unsigned(std::floor(double(u) * n)))]++;
          }
        }
        if (n <= 16) {
          for (unsigned dim = 0; dim < 3; ++dim)
            for (unsigned s = 0; s < n; ++s) EXPECT_EQ(count[dim][s], 1) << "n " << n << " dim " << dim << " stratum " << s;
        }
      }
}

namespace {

// Mean and relative standard deviation (over seeds) of a list of estimates.
struct Spread {
  double mean = 0, rel_std = 0, std_error = 0;
};

Spread spread(const std::vector<double>& x) {
  Spread s;
  for (double v : x) s.mean += v;
  s.mean /= double(x.size());
  double var = 0;
  for (double v : x) var += (v - s.mean) * (v - s.mean);
  var /= double(x.size() - 1);
  s.rel_std = std::sqrt(var) / s.mean;
  s.std_error = std::sqrt(var / double(x.size()));
  return s;
}

double luminance3(const double* v) { return 0.2126 * v[0] + 0.7152 * v[1] + 0.0722 * v[2]; }

}  // namespace

TEST(SingleScatter, ImportanceSelectionKeepsTheDominantLightsVariance) {
  // At x0 an emissive triangle 0.4 m above dominates 15 dim lights (8 point, 3 spot, 2 cosine,
  // 2 directional, together ~3.6% of it). The kernel picks lights in proportion to their
  // estimated contribution, so most of the 16 samples go to the triangle and the estimate should be
  // about as noisy as with the triangle alone. Uniform (stratified) selection would give the triangle
  // 1 sample of 16; it is emulated with the kernel itself: the sum over the 16 single-light scenes of
  // their 1-sample estimates is exactly the uniform-stratified 16-sample estimator.
  const float x0[3] = {0, 0, 0};
  auto base = [] {
    Scene s;
    s.camera.origin = vec3(0, 0, 1.5f);
    add_medium(s, make_box(vec3(-2), vec3(2)), vec3(0.3f), vec3(0.8f), 0.0f);
    return s;
  };
  std::vector<std::function<void(Scene&)>> lights;
  lights.push_back([](Scene& s) { add_surface(s, emitter_triangle(0.4f), vec3(0.5f), vec3(5)); });  // dominant
  vrc_rng rng = vrc_rng_seed(5, 5, 5);
  auto at_distance = [&](float lo, float hi) {
    double z = 2 * vrc_rng_float(&rng) - 1, phi = 2 * M_PI * vrc_rng_float(&rng), s = std::sqrt(1 - z * z);
    float r = lo + (hi - lo) * vrc_rng_float(&rng);
    return vec3(float(s * std::cos(phi)), float(z), float(s * std::sin(phi))) * r;
  };
  for (int i = 0; i < 8; ++i) {
    vec3 p = at_distance(1.2f, 1.9f);
    lights.push_back([p](Scene& s) { s.lights.push_back(point_light(p, vec3(0.03f))); });
  }
  for (int i = 0; i < 3; ++i) {
    vec3 p = at_distance(1.2f, 1.9f);
    lights.push_back([p](Scene& s) { s.lights.push_back(spot_light(p, -p, vec3(0.05f), 30, 20)); });
  }
  for (int i = 0; i < 2; ++i) {
    vec3 p = at_distance(1.2f, 1.9f);
    lights.push_back([p](Scene& s) { s.lights.push_back(cosine_light(p, -p, vec3(0.05f))); });
  }
  lights.push_back([](Scene& s) { s.lights.push_back(directional_light(vec3(0.3f, -1, 0.2f), vec3(0.002f))); });
  lights.push_back([](Scene& s) { s.lights.push_back(directional_light(vec3(-0.5f, -0.4f, 0.7f), vec3(0.002f))); });
  ASSERT_EQ(lights.size(), 16u);

  const int seeds = 32, samples = 16;
  const std::vector<float> pt(x0, x0 + 3);
  auto estimates = [&](const DeviceScene& ds, int n) {
    std::vector<double> out;
    for (int seed = 0; seed < seeds; ++seed) out.push_back(luminance3(evaluate(ds, false, pt, nullptr, n, seed).v.data()));
    return out;
  };
  Scene all = base();
  for (auto& add : lights) add(all);
  DeviceScene all_ds(shared_device(), all);
  ASSERT_EQ(all_ds.lights.size(), 16u);
  Spread many = spread(estimates(all_ds, samples));

  std::vector<double> uniform(seeds, 0.0), single_means;
  Spread dominant;
  for (size_t j = 0; j < lights.size(); ++j) {
    Scene s = base();
    lights[j](s);
    DeviceScene ds(shared_device(), s);
    std::vector<double> one = estimates(ds, 1);
    for (int seed = 0; seed < seeds; ++seed) uniform[seed] += one[seed];
    Spread full = spread(estimates(ds, samples));
    single_means.push_back(full.mean);
    if (j == 0) dominant = full;
  }
  Spread unif = spread(uniform);
  double others = 0;
  for (size_t j = 1; j < single_means.size(); ++j) others += single_means[j];
  std::printf("[ selection] dominant light alone: rel. std %.4f (mean %.5g); 16 lights, kernel's selection: rel. std "
              "%.4f (mean %.5g, the 15 others add %.2f%%); uniform stratified selection: rel. std %.4f\n",
              dominant.rel_std, dominant.mean, many.rel_std, many.mean, 100 * others / dominant.mean, unif.rel_std);
  ASSERT_GT(dominant.rel_std, 0.0) << "the dominant light must be sampled (an area light), or there is nothing to compare";
  EXPECT_LT(others, 0.05 * dominant.mean) << "the triangle is meant to dominate";
  EXPECT_LE(many.rel_std, 2 * dominant.rel_std);
  EXPECT_LT(many.rel_std, unif.rel_std);
  // And the selection is unbiased: the 16-light mean is the sum of the single-light means (4 sigma).
  EXPECT_NEAR(many.mean, dominant.mean + others, 4 * std::hypot(many.std_error, dominant.std_error));
}

namespace {

// Mean over many independent estimates (same point, different point indices: different keys and
// random streams) of the kernel's area-light estimate at x, and the exact value by quadrature.
// The emitter triangle (radiance 1, facing down) sits in a sigma_t = 0 medium, so with the
// direction-free phase Ls = (1 / 4 pi) * integral over the triangle of cos_light / r^2 dA.
struct AreaLightMean {
  double mean, std_error, exact;
};

AreaLightMean area_light_mean(int samples) {
  Scene s;
  s.camera.origin = vec3(0, 0, 0.9f);
  add_medium(s, make_box(vec3(-1), vec3(1)), vec3(0), vec3(0.8f), 0.0f);
  const vec3 A(-0.3f, 0.3f, -0.3f), B(0.3f, 0.3f, -0.3f), C(0.0f, 0.3f, 0.3f);
  add_surface(s, make_triangle(A, B, C), vec3(0.5f), vec3(1));
  DeviceScene ds(shared_device(), s);
  const vec3 x(0.2f, 0.2f, -0.2f);  // 0.1 m below the emitter, near a corner: cos / r^2 varies 10x over it
  // ~2.5e5 light samples in all (per-sample relative std ~150%: 0.3% std. error).
  const size_t P = size_t(262144) / size_t(samples);
  std::vector<float> pts;
  for (size_t i = 0; i < P; ++i) pts.insert(pts.end(), {x.x, x.y, x.z});
  Eval e = evaluate(ds, false, pts, nullptr, samples, 3);
  double sum = 0, sum2 = 0;
  for (size_t i = 0; i < P; ++i) {
    sum += e.v[3 * i];
    sum2 += e.v[3 * i] * e.v[3 * i];
  }
  AreaLightMean r;
  r.mean = sum / P;
  r.std_error = std::sqrt((sum2 / P - r.mean * r.mean) / (P - 1));
  // Centroid rule on N^2 congruent sub-triangles: error O(N^-2) of a smooth integrand (~1e-7 here).
  const int N = 1000;
  const dvec3 a(A), e1 = dvec3(B) - a, e2 = dvec3(C) - a, xd(x);
  double acc = 0;
  for (int i = 0; i < N; ++i)
    for (int j = 0; i + j < N; ++j)
      for (int up = 0; up < 2; ++up) {
        if (up && i + j == N - 1) continue;
        double u = (i + (up ? 2.0 : 1.0) / 3) / N, v = (j + (up ? 2.0 : 1.0) / 3) / N;
        dvec3 d = a + e1 * u + e2 * v - xd;
        double r2 = dot(d, d);
        acc += (d.y / std::sqrt(r2)) / r2;
      }
  r.exact = acc * (0.5 * length(cross(e1, e2))) / (double(N) * N) / (4 * M_PI);
  return r;
}

}  // namespace

TEST(SingleScatter, AreaLightEstimateMatchesQuadrature) {
  // One light sample per point: no stratification, so this checks the area-light estimator itself
  // (uniform point on the triangle, pdf 1 / area, the emitter cosine, 1 / r^2) against an exact
  // integral, to 5 standard errors (~1.5%) of 262144 one-sample estimates.
  AreaLightMean m = area_light_mean(1);
  std::printf("[ area     ] 1 sample: mean %.6f, exact %.6f (%+.3f%%, std. error %.3f%%)\n", m.mean, m.exact,
              100 * (m.mean / m.exact - 1), 100 * m.std_error / m.exact);
  EXPECT_NEAR(m.mean, m.exact, 5 * m.std_error + 1e-5 * m.exact);
}

// A regression test: stratify.h once built the 2D area samples from two permutations with related
// keys from a small permutation family, so a sample's cell (pi_1(k), pi_2(k)) was far from uniform
// over keys and the estimate was biased (+2.8% at n = 16, 95 standard errors). Each dimension now has
// its own hashed key and a random cyclic offset of the strata, which makes every cell uniform.
TEST(SingleScatter, StratifiedAreaLightEstimateIsUnbiased) {
  for (int samples : {4, 16, 17, 64}) {
    AreaLightMean m = area_light_mean(samples);
    std::printf("[ area     ] %d samples: mean %.6f, exact %.6f (%+.3f%%, std. error %.3f%%)\n", samples, m.mean, m.exact,
                100 * (m.mean / m.exact - 1), 100 * m.std_error / m.exact);
    EXPECT_NEAR(m.mean, m.exact, 5 * m.std_error + 1e-5 * m.exact) << samples << " samples";
  }
}
