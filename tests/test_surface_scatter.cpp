// Single scattering from surfaces (kernels/ss_surfaces.cl, surface_scatter_device): the value against
// closed forms and quadratures and against the path-traced reference restricted to the same paths
// (inscatter_reference_device with surface_first, max_depth 1); the analytic gradient against
// central finite differences of the value, both measured over many seeds; finite results at
// singular points.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>
#include "device/device.h"
#include "render/path_tracer.h"
#include "render/single_scatter.h"
#include "render/surface_scatter.h"
#include "scene/device_scene.h"
#include "scene/scene.h"
#include "scene_builders.h"

using namespace vrc;
using namespace vrc::test;

namespace {

double hg(double c, double g) {
  double d = 1 + g * g - 2 * g * c;
  return (1 - g * g) / (4 * M_PI * d * std::sqrt(d));
}

// One query batch: points, optional directions (and eye distances), in double for the statistics.
struct Query {
  std::vector<float> points;
  std::vector<float> directions;     // empty: direction-free
  std::vector<float> eye_distances;  // empty: fixed directions
  size_t count() const { return points.size() / 3; }
};

struct Result {
  std::vector<double> v, g, m;  // 3, 9 and kMetricFloats per point
};

InScatterBatch batch_of(const Query& q, int samples, uint32_t seed) {
  InScatterBatch b;
  b.points = q.points.data();
  b.directions = q.directions.empty() ? nullptr : q.directions.data();
  b.eye_distances = q.eye_distances.empty() ? nullptr : q.eye_distances.data();
  b.count = q.count();
  b.samples = samples;
  b.seed = seed;
  return b;
}

Result surface(const DeviceScene& ds, const Query& q, int samples, uint32_t seed) {
  const size_t n = q.count();
  std::vector<float> v(3 * n), g(9 * n), m(kMetricFloats * n);
  surface_scatter_device(ds, batch_of(q, samples, seed), v.data(), g.data(), m.data());
  Result r;
  r.v.assign(v.begin(), v.end());
  r.g.assign(g.begin(), g.end());
  r.m.assign(m.begin(), m.end());
  return r;
}

// Mean and standard error of the mean, per component, of estimates from independent seeds.
struct Stats {
  std::vector<double> mean, se;
};

Stats stats_of(const std::vector<std::vector<double>>& runs) {
  const size_t S = runs.size(), n = runs[0].size();
  Stats s;
  s.mean.assign(n, 0.0);
  s.se.assign(n, 0.0);
  for (const auto& r : runs)
    for (size_t j = 0; j < n; ++j) s.mean[j] += r[j] / double(S);
  for (const auto& r : runs)
    for (size_t j = 0; j < n; ++j) s.se[j] += (r[j] - s.mean[j]) * (r[j] - s.mean[j]);
  for (size_t j = 0; j < n; ++j) s.se[j] = std::sqrt(s.se[j] / double(S - 1) / double(S));
  return s;
}


// The integral over the directions from x that hit the rectangle [X0, X1] x [Z0, Z1] in the plane
// y = yf below x (x's foot inside it) of F(wi, y, r), in polar coordinates about the nadir:
// wi = (sin t cos p, -cos t, sin t sin p), d omega = sin t dt dp, t up to the rectangle's edge in
// direction p; the p range is cut at the corners, where that edge distance has its kinks.
double rectangle_quadrature(dvec3 x, double yf, double X0, double X1, double Z0, double Z1,
                            const std::function<double(dvec3, dvec3, double)>& F) {
  static const GaussLegendre gl(24);
  const double h = x.y - yf;
  std::vector<double> cuts;
  for (double cx : {X0, X1})
    for (double cz : {Z0, Z1}) {
      double a = std::atan2(cz - x.z, cx - x.x);
      cuts.push_back(a < 0 ? a + 2 * M_PI : a);
    }
  std::sort(cuts.begin(), cuts.end());
  cuts.push_back(cuts[0] + 2 * M_PI);
  double total = 0;
  for (size_t k = 0; k + 1 < cuts.size(); ++k) {
    total += gl.integrate(
        [&](double p) {
          double c = std::cos(p), s = std::sin(p), rho = 1e300;
          if (c > 0) rho = std::min(rho, (X1 - x.x) / c);
          if (c < 0) rho = std::min(rho, (X0 - x.x) / c);
          if (s > 0) rho = std::min(rho, (Z1 - x.z) / s);
          if (s < 0) rho = std::min(rho, (Z0 - x.z) / s);
          double tmax = std::atan2(rho, h);
          return gl.integrate(
              [&](double t) {
                dvec3 wi(std::sin(t) * c, -std::cos(t), std::sin(t) * s);
                double r = h / std::cos(t);
                return F(wi, x + wi * r, r) * std::sin(t);
              },
              0.0, tmax, 12);
        },
        cuts[k], cuts[k + 1], 12);
  }
  return total;
}

// Solid angle of the rectangle [X0, X1] x [Z0, Z1] seen from height h above the point (px, pz) inside
// it: four rectangles with a corner below the point, each atan(a b / (h sqrt(a^2 + b^2 + h^2))).
double rectangle_solid_angle(double px, double pz, double h, double X0, double X1, double Z0, double Z1) {
  double total = 0;
  for (double a : {X1 - px, px - X0})
    for (double b : {Z1 - pz, pz - Z0}) total += std::atan(a * b / (h * std::sqrt(a * a + b * b + h * h)));
  return total;
}

// The validation floor: a square of half-size kFloorHalf at height kFloorY inside a fog box
// [-2, 2]^3, the camera inside the box (so it does not stretch the scene bounds).
constexpr double kFloorY = -1.5, kFloorHalf = 1.9, kFogTop = 2.0;

Scene floor_scene(vec3 sigma_t, float g, vec3 albedo, vec3 emission) {
  Scene s;
  s.camera.origin = vec3(0, 0, 1.5f);
  s.camera.target = vec3(0, 0, 0);
  add_medium(s, make_box(vec3(-2), vec3(2)), sigma_t, vec3(1.0f), g);
  // make_rectangle's front is along cross(u, v): (1,0,0) x (0,0,-1) = +y, up (emitting upward).
  add_surface(s, make_rectangle(vec3(0, float(kFloorY), 0), vec3(float(kFloorHalf), 0, 0), vec3(0, 0, -float(kFloorHalf))),
              albedo, emission);
  return s;
}

// Points above the floor at heights 0.05 .. 3.3, some off centre.
const std::vector<float> kFloorPoints = {0.0f, -1.45f, 0.0f, 0.3f, -1.2f, -0.4f, -0.7f, -0.5f, 0.9f,
                                         1.2f, 0.6f, -1.1f, 0.1f, 1.8f, 0.2f};

}  // namespace

// ==== (1) Values

TEST(SurfaceScatter, DirectionalLightOnAFloorMatchesTheSolidAngleClosedForm) {
  // A directional light at normal incidence, irradiance E, on a diffuse floor of albedo a, in a fog
  // of sigma_t = 1e-4 (albedo 1): L_r = a E Tr_l / pi on the whole floor, so for an isotropic phase
  // function Ls_surf(x) = (1/4pi) L_r Omega(x), Omega the floor's solid angle seen from x, up to the
  // transmittance x -> y: |1 - Tr| <= sigma_t r_max, r_max < 5 m (the bias bound in the tolerance).
  // The same floor made emissive (Le = 4) must give the same values: its emission seen from x is not
  // single scattering from surfaces, its own reflection of the directional light is (light choice
  // by power now picks the floor's triangles, whose contribution to their own plane is 0, so this
  // also checks that the estimate stays unbiased under the light-choice pmf).
  const double a = 0.6, E = 2.0, sigma = 1e-4;
  const double Lr = a * E * std::exp(-sigma * (kFogTop - kFloorY)) / M_PI;
  for (float emission : {0.0f, 4.0f}) {
    SCOPED_TRACE(emission > 0 ? "emissive floor" : "plain floor");
    Scene s = floor_scene(vec3(float(sigma)), 0.0f, vec3(float(a)), vec3(emission));
    s.lights.push_back(directional_light(vec3(0, -1, 0), vec3(float(E))));
    DeviceScene ds(shared_device(), s);
    if (emission > 0) {
      ASSERT_EQ(ds.lights.size(), 3u);
    }
    Query q{kFloorPoints, {}, {}};
    std::vector<std::vector<double>> runs;
    for (uint32_t seed = 1; seed <= 16; ++seed) runs.push_back(surface(ds, q, 8192, seed).v);
    Stats st = stats_of(runs);
    for (size_t i = 0; i < q.count(); ++i) {
      const double px = q.points[3 * i], h = q.points[3 * i + 1] - kFloorY, pz = q.points[3 * i + 2];
      const double omega = rectangle_solid_angle(px, pz, h, -kFloorHalf, kFloorHalf, -kFloorHalf, kFloorHalf);
      const double exact = Lr * omega / (4 * M_PI);
      const double r_max = std::sqrt(h * h + 2 * std::pow(kFloorHalf + std::fabs(px) + std::fabs(pz), 2));
      for (int c = 0; c < 3; ++c) {
        const double m = st.mean[3 * i + c], se = st.se[3 * i + c];
        // 5 standard errors (16 seeds x 8192 samples; with 8 seeds the measured error itself scatters
        // enough that a 2-sigma deviation read as 4) plus the transmittance bias bound.
        EXPECT_NEAR(m, exact, 5 * se + sigma * r_max * exact) << "point " << i << " channel " << c;
        // Power: a 12.5% error (a missing or doubled term) would be beyond 5 standard errors.
        EXPECT_LT(se, 0.025 * exact) << "the test must have power: point " << i;
      }
      std::printf("[ closed form ] point %zu h %.2f: exact %.6f  mean %.6f  (%.2f se, se %.1e rel)\n", i, h, exact,
                  st.mean[3 * i], (st.mean[3 * i] - exact) / st.se[3 * i], st.se[3 * i] / exact);
    }
  }
}

TEST(SurfaceScatter, LitFloorInFogMatchesQuadrature) {
  // Fog with a different extinction per channel, the floor lit by (a) a directional light at normal
  // incidence (L_r = a E e^{-sigma (top - floor)} / pi), (b) a point light in the fog
  // (L_r(y) = a/pi I cos_i / d^2 e^{-sigma d}); Ls_surf = integral of p L_r(y) e^{-sigma r} d omega,
  // by Gauss-Legendre quadrature over the floor's directions (checked against the solid-angle closed
  // form for p = 1/4pi, L_r = 1, sigma = 0 below to 1e-9). Isotropic without directions, and
  // g = 0.7 with directions (importance sampling from the HG lobe about omega).
  const vec3 sigma(0.3f, 0.5f, 0.8f);
  const double a = 0.7;
  for (size_t i = 0; i < kFloorPoints.size() / 3; ++i) {
    dvec3 x(kFloorPoints[3 * i], kFloorPoints[3 * i + 1], kFloorPoints[3 * i + 2]);
    double quad = rectangle_quadrature(x, kFloorY, -kFloorHalf, kFloorHalf, -kFloorHalf, kFloorHalf,
                                       [](dvec3, dvec3, double) { return 1.0; });
    double exact = rectangle_solid_angle(x.x, x.z, x.y - kFloorY, -kFloorHalf, kFloorHalf, -kFloorHalf, kFloorHalf);
    ASSERT_NEAR(quad, exact, 1e-9 * exact) << "quadrature, point " << i;
  }
  const vec3 light_pos(0.4f, -0.3f, 0.2f);
  const double E = 1.5, I = 2.0;
  const std::vector<float> dirs = {0.2f, -1.0f, 0.1f, 0.6f, -0.7f, 0.3f, -0.4f, -0.5f, -0.8f,
                                   0.0f, 1.0f, 0.0f, 0.3f, -1.0f, -0.2f};
  for (int light = 0; light < 2; ++light)
    for (float g : {0.0f, 0.7f}) {
      const bool with_dirs = g != 0.0f;
      SCOPED_TRACE(std::string(light == 0 ? "directional" : "point") + (with_dirs ? ", g=0.7" : ", isotropic"));
      Scene s = floor_scene(sigma, g, vec3(float(a)), vec3(0));
      s.lights.push_back(light == 0 ? directional_light(vec3(0, -1, 0), vec3(float(E)))
                                    : point_light(light_pos, vec3(float(I))));
      DeviceScene ds(shared_device(), s);
      Query q{kFloorPoints, with_dirs ? dirs : std::vector<float>{}, {}};
      std::vector<std::vector<double>> runs;
      for (uint32_t seed = 1; seed <= 16; ++seed) runs.push_back(surface(ds, q, 8192, seed).v);
      Stats st = stats_of(runs);
      for (size_t i = 0; i < q.count(); ++i) {
        dvec3 x(q.points[3 * i], q.points[3 * i + 1], q.points[3 * i + 2]);
        dvec3 om = with_dirs ? normalize(dvec3(dirs[3 * i], dirs[3 * i + 1], dirs[3 * i + 2])) : dvec3(0, 0, 1);
        for (int c = 0; c < 3; ++c) {
          const double sg = sigma[c];
          double exact = rectangle_quadrature(
              x, kFloorY, -kFloorHalf, kFloorHalf, -kFloorHalf, kFloorHalf, [&](dvec3 wi, dvec3 y, double r) {
                double p = with_dirs ? hg(dot(om, wi), g) : 1 / (4 * M_PI), Lr;
                if (light == 0) {
                  Lr = a * E * std::exp(-sg * (kFogTop - kFloorY)) / M_PI;
                } else {
                  dvec3 v = dvec3(light_pos) - y;
                  double d = length(v);
                  Lr = a / M_PI * I * (v.y / d) / (d * d) * std::exp(-sg * d);
                }
                return p * Lr * std::exp(-sg * r);
              });
          const double m = st.mean[3 * i + c], se = st.se[3 * i + c];
          // 5 standard errors of the 16-seed mean; the quadrature is exact to ~1e-9. Power: se < 4%
          // (the point whose HG lobe points up, away from the floor, is the noisiest: ~3%).
          EXPECT_NEAR(m, exact, 5 * se) << "point " << i << " channel " << c;
          EXPECT_LT(se, 0.04 * exact) << "the test must have power: point " << i << " channel " << c;
          if (c == 1)
            std::printf("[ quadrature ] %s g %.1f point %zu: exact %.6e  mean %.6e  (%.2f se, se %.1e rel)\n",
                        light == 0 ? "dir  " : "point", g, i, exact, m, (m - exact) / se, se / exact);
        }
      }
    }
}

// ==== (2) Gradients against central finite differences

namespace {

// The fog of the gradient scenes: a 4 m box, a different extinction per channel (each channel's
// transmittance gradient is checked on its own). The floor (y = -1.5) reaches 10 m out, past the
// fog box: the gradient leaves out silhouette terms (surface_scatter.h), and a floor edge is one
// (its radiance against the empty background). At 10 m the edge's radiance (1/d^2 falloff of the
// light, transmittance) and its apparent motion (1/d) make that term ~1e-4 of the gradient, well
// below the tolerances; a floor ending inside the fog would not be.
const vec3 kGradSigma(0.4f, 0.6f, 0.9f);

Scene gradient_floor_scene(float g) {
  Scene s;
  s.camera.origin = vec3(0, 0, 1.5f);
  s.camera.target = vec3(0, 0, 0);
  add_medium(s, make_box(vec3(-2), vec3(2)), kGradSigma, vec3(0.8f), g);
  add_surface(s, make_rectangle(vec3(0, -1.5f, 0), vec3(10, 0, 0), vec3(0, 0, -10)), vec3(0.7f), vec3(0));
  return s;
}

// (A) A point light above a plate (an occluding box) that shadows the middle of the floor. The
// points are below the plate: what they see of it (underside, sides) is unlit (the light is above it,
// inside its outline) and has nothing behind it, so its silhouette carries no radiance step either.
Scene plate_scene(float g) {
  Scene s = gradient_floor_scene(g);
  add_surface(s, make_box(vec3(-0.3f, 0.5f, -0.3f), vec3(0.3f, 0.6f, 0.3f)), vec3(0.5f), vec3(0));
  s.lights.push_back(point_light(vec3(0.1f, 1.9f, -0.05f), vec3(12.0f)));
  return s;
}

// (B) A downward-facing emissive triangle: its reflected radiance is 0 (nothing else lights it).
Scene area_light_scene(float g) {
  Scene s = gradient_floor_scene(g);
  add_surface(s, make_triangle(vec3(-0.5f, 0.8f, -0.5f), vec3(0.5f, 0.8f, -0.5f), vec3(0.0f, 0.8f, 0.5f)), vec3(0.5f),
              vec3(4.0f));
  return s;
}

// (C) A directional light on the floor through a denser layer of ground fog (a medium inside the
// fog, 0.4 m above the floor, 2.5x denser): connections from the points cross its boundary, which
// the optical depth's crossing terms account for.
Scene layer_scene(float g) {
  Scene s = gradient_floor_scene(g);
  add_medium(s, make_box(vec3(-1.9f, -1.6f, -1.9f), vec3(1.9f, -1.1f, 1.9f)), kGradSigma * 2.5f, vec3(0.8f), g);
  s.lights.push_back(directional_light(vec3(0.3f, -1, 0.2f), vec3(1.5f)));
  return s;
}

// Heights above the floor 0.05, 0.15, 0.6, 1.3 and 1.9, in the plate's shadow and out of it.
const std::vector<float> kGradPoints = {0.2f, -1.45f, -0.3f, -0.8f, -1.35f, 0.5f, 0.9f, -0.9f, 0.7f,
                                        -0.3f, -0.2f, -0.9f, 0.1f, 0.4f, 0.15f};
const std::vector<float> kGradDirections = {0.3f, -1, 0.2f, 1, 0.2f, 0, -0.3f, -0.8f, 0.5f, -0.6f, 0.6f, 0.2f,
                                            0.1f, -1, 0.1f};
const dvec3 kEye(0.5, 1.2, 1.9);

// q with every point displaced by `delta` along `axis` (delta[i] for point i); with an eye, the
// directions and eye distances follow the displaced points (the camera ray through them).
Query displaced(const Query& q, int axis, const std::vector<double>& delta, const dvec3* eye) {
  Query d = q;
  for (size_t i = 0; i < q.count(); ++i) d.points[3 * i + axis] = float(double(q.points[3 * i + axis]) + delta[i]);
  if (eye)
    for (size_t i = 0; i < q.count(); ++i) {
      dvec3 v = dvec3(d.points[3 * i], d.points[3 * i + 1], d.points[3 * i + 2]) - *eye;
      double len = length(v);
      for (int k = 0; k < 3; ++k) d.directions[3 * i + k] = float(v[k] / len);
      d.eye_distances[i] = float(len);
    }
  return d;
}

Query eye_query(const std::vector<float>& pts, dvec3 eye) {
  Query q{pts, std::vector<float>(pts.size()), std::vector<float>(pts.size() / 3)};
  return displaced(q, 0, std::vector<double>(q.count(), 0.0), &eye);
}

// Central differences of the value with common random numbers (a displaced point keeps its index,
// so its samples use the same random numbers), step h[i] per point: 9 per point (layout of the
// gradient). The step actually taken is float(x + h) - float(x - h).
std::vector<double> central_differences(const DeviceScene& ds, const Query& q, const std::vector<double>& h,
                                        const dvec3* eye, int samples, uint32_t seed) {
  const size_t n = q.count();
  std::vector<double> d(9 * n);
  std::vector<double> minus_h(n);
  for (size_t i = 0; i < n; ++i) minus_h[i] = -h[i];
  for (int k = 0; k < 3; ++k) {
    Query qp = displaced(q, k, h, eye), qm = displaced(q, k, minus_h, eye);
    Result rp = surface(ds, qp, samples, seed), rm = surface(ds, qm, samples, seed);
    for (size_t i = 0; i < n; ++i) {
      double step = double(qp.points[3 * i + k]) - double(qm.points[3 * i + k]);
      for (int c = 0; c < 3; ++c) d[9 * i + 3 * c + k] = (rp.v[3 * i + c] - rm.v[3 * i + c]) / step;
    }
  }
  return d;
}

struct GradientStats {
  double worst = 0;       // max over components of |mean(G - D)| / tolerance
  double worst_rel = 0;   // max over points and channels of |mean(G - D)| / |mean G|
  double median_tol = 0;  // median over points and channels of |tolerance| / |mean G| (the test's power)
};

// The analytic gradient G and the finite differences D of the value estimate the same gradient:
// over `seeds` seeds, mean(G - D) must be 0 within the tolerance below, per component.
GradientStats check_gradient(const std::string& name, const DeviceScene& ds, const Query& q, const dvec3* eye,
                             int samples, int seeds) {
  SCOPED_TRACE(name);
  const size_t n = q.count();
  // Step: a quarter of the point's height above the floor, at most 5 cm: larger steps make the finite
  // differences less noisy (samples whose surface point crosses a shadow edge add a jump / 2h with
  // probability ~h), the truncation error they add is measured (below).
  std::vector<double> h(n), h2(n);
  for (size_t i = 0; i < n; ++i) {
    h[i] = std::min(0.05, 0.25 * (double(q.points[3 * i + 1]) + 1.5));
    h2[i] = 2 * h[i];
  }
  std::vector<std::vector<double>> G, diff, trunc;
  for (int s = 1; s <= seeds; ++s) {
    std::vector<double> g = surface(ds, q, samples, uint32_t(s)).g;
    std::vector<double> d1 = central_differences(ds, q, h, eye, samples, uint32_t(s));
    std::vector<double> df(9 * n);
    for (size_t j = 0; j < 9 * n; ++j) df[j] = g[j] - d1[j];
    G.push_back(g);
    diff.push_back(df);
    // The truncation estimate from the first 4 seeds (it is far below the noise; 4 seeds bound it).
    if (s <= 4) {
      std::vector<double> d2 = central_differences(ds, q, h2, eye, samples, uint32_t(s)), tr(9 * n);
      for (size_t j = 0; j < 9 * n; ++j) tr[j] = d2[j] - d1[j];
      trunc.push_back(tr);
    }
  }
  Stats sg = stats_of(G), sd = stats_of(diff), st = stats_of(trunc);
  GradientStats out;
  std::vector<double> rel_tol;
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      const double* m = &sg.mean[9 * i + 3 * c];
      const double gnorm = std::sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
      double se2 = 0, dn2 = 0, tol2 = 0;
      for (int k = 0; k < 3; ++k) {
        se2 += sg.se[9 * i + 3 * c + k] * sg.se[9 * i + 3 * c + k];
        dn2 += sd.mean[9 * i + 3 * c + k] * sd.mean[9 * i + 3 * c + k];
      }
      out.worst_rel = std::max(out.worst_rel, std::sqrt(dn2) / gnorm);
      for (int k = 0; k < 3; ++k) {
        const size_t j = 9 * i + 3 * c + k;
        // Tolerance: 6 standard errors of mean(G - D) over the seeds (G and D share their samples,
        // so the spread of their difference is measured, not assumed independent); plus the FD's
        // truncation error, h^2 L''' / 6 = (D(2h) - D(h)) / 3, measured with its own 2 standard
        // errors; plus 1e-4 |grad| for what the seeds cannot see (FP32 rounding common to all).
        const double tol = 6 * sd.se[j] + (std::fabs(st.mean[j]) + 2 * st.se[j]) / 3 + 1e-4 * gnorm;
        const double e = std::fabs(sd.mean[j]);
        tol2 += tol * tol;
        out.worst = std::max(out.worst, e / tol);
        EXPECT_LE(e, tol) << "point " << i << " channel " << c << " axis " << k << ": G " << sg.mean[j] << " +- "
                          << sg.se[j] << ", G - D " << sd.mean[j] << " +- " << sd.se[j];
      }
      rel_tol.push_back(std::sqrt(tol2) / gnorm);
    }
  std::sort(rel_tol.begin(), rel_tol.end());
  out.median_tol = rel_tol[rel_tol.size() / 2];
  std::printf("[ gradient ] %-38s |G-D|/tol <= %.2f   |G-D|/|G| <= %.3f   median tol/|G| %.3f\n", name.c_str(),
              out.worst, out.worst_rel, out.median_tol);
  return out;
}

}  // namespace

TEST(SurfaceScatter, GradientMatchesFiniteDifferences) {
  // 16 seeds x 4096 samples per point and variant (16384 for the plate scene), ~50 s in all.
  // Checked by mutation: the test fails (|G - D| up to 5..100 tolerances) when the cos_y gradient, the
  // transmittance gradient, the boundary-crossing terms of the optical depth or the eye-distance
  // term is dropped, or when the 1/r^2 gradient is off by 10%.
  const int seeds = 16;
  for (int scene = 0; scene < 3; ++scene)
    for (int variant = 0; variant < 3; ++variant) {
      const float g = variant == 0 ? 0.0f : 0.7f;
      Scene s = scene == 0 ? plate_scene(g) : scene == 1 ? area_light_scene(g) : layer_scene(g);
      DeviceScene ds(shared_device(), s);
      Query q{kGradPoints, {}, {}};
      if (variant == 1) q.directions = kGradDirections;
      if (variant == 2) q = eye_query(kGradPoints, kEye);
      std::string name = std::string(scene == 0 ? "point light, plate" : scene == 1 ? "area light" : "directional, layer") +
                         (variant == 0 ? ", isotropic" : variant == 1 ? ", g=0.7" : ", g=0.7, eye");
      // The plate's hard shadow makes finite differences noisy (see check_gradient): 4x the samples.
      const int samples = scene == 0 ? 16384 : 4096;
      GradientStats st = check_gradient(name, ds, q, variant == 2 ? &kEye : nullptr, samples, seeds);
      // Power: for most points and channels the tolerance must be well below the gradient itself
      // (a point in the plate's shadow, 5 cm above the floor, sees the shadow edge move with x,
      // which makes its finite differences noisy: its tolerance is ~|G| at g = 0.7).
      EXPECT_LT(st.median_tol, 0.25) << name << ": the comparison must have power";
    }
}

// ==== (1b) Value against the path-traced reference restricted to the same paths

namespace {

// Fog with a denser, back-scattering medium inside, a floor with a box standing on it, a wall, and
// four kinds of lights: a point light, a spot, a directional light, and an emissive rectangle
// (two area lights) facing down whose own albedo reflects the point light below it.
Scene reference_scene() {
  Scene s;
  s.camera.origin = vec3(0, 0, 1.5f);
  s.camera.target = vec3(0, 0, 0);
  add_medium(s, make_box(vec3(-2), vec3(2)), vec3(0.3f, 0.45f, 0.6f), vec3(0.8f), 0.4f);
  add_medium(s, make_box(vec3(0.5f, -1.5f, -1.5f), vec3(1.5f, -0.5f, -0.5f)), vec3(1.5f), vec3(0.9f), -0.3f);
  add_surface(s, make_rectangle(vec3(0, -1.5f, 0), vec3(1.9f, 0, 0), vec3(0, 0, -1.9f)), vec3(0.6f, 0.5f, 0.4f), vec3(0));
  add_surface(s, make_box(vec3(-0.8f, -1.49f, 0.2f), vec3(-0.2f, -0.9f, 0.8f)), vec3(0.5f, 0.7f, 0.3f), vec3(0));
  add_surface(s, make_rectangle(vec3(1.9f, 0, 0), vec3(0, 1.5f, 0), vec3(0, 0, 1.5f)), vec3(0.7f), vec3(0));
  // make_rectangle's front: (0,0,-0.4) x (0.4,0,0) = -y, facing down.
  add_surface(s, make_rectangle(vec3(0, 1.2f, 0), vec3(0, 0, -0.4f), vec3(0.4f, 0, 0)), vec3(0.5f), vec3(3.0f));
  s.lights.push_back(point_light(vec3(0.3f, 0.2f, -0.4f), vec3(2.0f, 1.6f, 1.2f)));
  s.lights.push_back(spot_light(vec3(-1.0f, 1.5f, -1.0f), vec3(0.2f, -1, 0.3f), vec3(4.0f), 35, 20));
  s.lights.push_back(directional_light(vec3(-0.3f, -1, 0.25f), vec3(0.8f, 0.9f, 1.0f)));
  return s;
}

}  // namespace

TEST(SurfaceScatter, ValueMatchesThePathTracedReference) {
  // inscatter_reference_device(..., max_depth = 1, surface_first = true) path traces exactly single
  // scattering from surfaces (render/path_tracer.h): a direction from the phase function at x, the
  // first surface, its direct lighting by next-event estimation and BSDF sampling with MIS, media
  // only attenuating, emitters seen from x excluded. An independent estimator of the same quantity.
  Scene s = reference_scene();
  DeviceScene ds(shared_device(), s);
  ASSERT_EQ(ds.lights.size(), 5u);
  // Points in the fog, in the inner medium (g = -0.3), next to the floor, the box and the wall,
  // below the emitter; the last is outside every medium (0 for both).
  const std::vector<float> pts = {0.0f, 0.0f, 0.0f,  1.0f, -1.0f, -1.0f, -0.5f, -1.4f, -0.3f, 1.7f, 0.3f, 0.6f,
                                  0.1f, 0.9f, 0.05f, -1.5f, -0.8f, 1.4f, 0.6f, -1.45f, 1.0f,  3.0f, 3.0f, 3.0f};
  const std::vector<float> dirs = {0.2f, -1, 0.1f, 0, 1, 0, -0.3f, -0.5f, 0.8f, 1, 0.1f, -0.2f,
                                   0.1f, 1, 0.2f, 0.5f, -0.5f, -0.7f, -1, 0.2f, 0, 0, 0, 1};
  const int samples = 8192, seeds = 16;
  for (bool with_dirs : {false, true}) {
    SCOPED_TRACE(with_dirs ? "with directions" : "direction-free");
    Query q{pts, with_dirs ? dirs : std::vector<float>{}, {}};
    std::vector<std::vector<double>> mine, ref;
    for (int seed = 1; seed <= seeds; ++seed) {
      mine.push_back(surface(ds, q, samples, uint32_t(seed)).v);
      std::vector<float> v(3 * q.count());
      inscatter_reference_device(ds, batch_of(q, samples, uint32_t(seed)), 1, true, v.data());
      ref.push_back(std::vector<double>(v.begin(), v.end()));
    }
    Stats a = stats_of(mine), b = stats_of(ref);
    double worst = 0;
    for (size_t i = 0; i < q.count(); ++i)
      for (int c = 0; c < 3; ++c) {
        const size_t j = 3 * i + c;
        if (i + 1 == q.count()) {
          EXPECT_EQ(a.mean[j], 0.0) << "outside every medium";
          EXPECT_EQ(b.mean[j], 0.0) << "outside every medium (reference)";
          continue;
        }
        // Two independent estimates of one expectation: their difference within 5 combined standard
        // errors (each measured over the 16 seeds; with 8 the measured errors themselves scatter by
        // ~25%, and a 3.6-se difference seen there shrank to 1.6 se at 16x the samples).
        const double se = std::sqrt(a.se[j] * a.se[j] + b.se[j] * b.se[j]);
        EXPECT_NEAR(a.mean[j], b.mean[j], 5 * se) << "point " << i << " channel " << c;
        EXPECT_LT(se, 0.03 * b.mean[j]) << "the test must have power: point " << i << " channel " << c;
        worst = std::max(worst, std::fabs(a.mean[j] - b.mean[j]) / se);
        if (c == 0)
          std::printf("[ reference ] %s point %zu: kernel %.5e +- %.1e  reference %.5e +- %.1e\n",
                      with_dirs ? "dirs" : "iso ", i, a.mean[j], a.se[j], b.mean[j], b.se[j]);
      }
    std::printf("[ reference ] %s: worst |kernel - reference| = %.2f combined se\n", with_dirs ? "dirs" : "iso ", worst);
  }
}

// ==== (3) Singular points

TEST(SurfaceScatter, SingularPointsGiveFiniteResults) {
  // Points on surfaces (floor, box faces and edges, the emitter), at the point light, just above and
  // below the floor, in a medium so dense that every connection has sigma_t r > 80 (exp underflows),
  // in media with g = 0.999 and -0.999 (with directions and eye distances), and outside every
  // medium. Everything finite; outside, exactly 0; value >= 0, and the metric's sum of |grad f_k|
  // bounds the luminance gradient's norm (triangle inequality).
  Scene s = reference_scene();
  add_medium(s, make_box(vec3(-1.8f, -0.4f, -1.8f), vec3(-1.0f, 0.4f, -1.0f)), vec3(200.0f), vec3(0.8f), 0.0f);  // dense
  add_medium(s, make_box(vec3(-1.8f, -1.5f, 1.0f), vec3(-1.0f, -0.7f, 1.8f)), vec3(0.5f), vec3(0.8f), 0.999f);
  add_medium(s, make_box(vec3(1.0f, 0.5f, 1.0f), vec3(1.8f, 1.3f, 1.8f)), vec3(0.5f), vec3(0.8f), -0.999f);
  DeviceScene ds(shared_device(), s);
  const std::vector<float> pts = {
      0.3f,  -1.5f,  0.2f,    // on the floor
      -0.5f, -0.9f,  0.5f,    // on the box's top face
      -0.8f, -0.9f,  0.2f,    // on a corner of the box
      0.1f,  1.2f,   0.1f,    // on the emitter
      1.9f,  0.2f,   -0.3f,   // on the wall
      0.3f,  0.2f,   -0.4f,   // at the point light
      0.3f,  -1.4999f, 0.2f,  // 0.1 mm above the floor
      0.3f,  -1.5001f, 0.2f,  // 0.1 mm below it (under the floor: its lit side faces away)
      -1.4f, 0.0f,   -1.4f,   // dense medium: >= 0.4 m to its walls, sigma_t r >= 80
      -1.4f, -1.1f,  1.4f,    // g = 0.999
      -1.4f, -1.45f, 1.4f,    // g = 0.999, 5 cm above the floor
      1.4f,  0.9f,   1.4f,    // g = -0.999
      3.0f,  0.0f,   0.0f,    // outside every medium
  };
  const size_t n = pts.size() / 3, dense = 8, outside = n - 1;
  Query q{pts, {}, {}};
  for (size_t i = 0; i < n; ++i) {
    // Mostly toward the floor (g = 0.999: the lobe hits it), one straight up.
    const float d[3] = {0.1f * float(i % 3), i == 11 ? 1.0f : -1.0f, 0.05f * float(i % 5)};
    q.directions.insert(q.directions.end(), d, d + 3);
    q.eye_distances.push_back(i % 2 ? 0.0f : 1.5f);
  }
  for (int with_dirs = 0; with_dirs < 2; ++with_dirs) {
    Query qq = q;
    if (!with_dirs) qq.directions.clear(), qq.eye_distances.clear();
    Result r = surface(ds, qq, 256, 7);
    for (size_t i = 0; i < n; ++i) {
      SCOPED_TRACE("point " + std::to_string(i) + (with_dirs ? " with directions" : ""));
      for (int c = 0; c < 3; ++c) {
        EXPECT_TRUE(std::isfinite(r.v[3 * i + c]));
        EXPECT_GE(r.v[3 * i + c], 0.0);
      }
      for (int k = 0; k < 9; ++k) EXPECT_TRUE(std::isfinite(r.g[9 * i + k]));
      for (int k = 0; k < kMetricFloats; ++k) EXPECT_TRUE(std::isfinite(r.m[kMetricFloats * i + k]));
      double lum_grad[3];
      for (int k = 0; k < 3; ++k)
        lum_grad[k] = 0.2126 * r.g[9 * i + k] + 0.7152 * r.g[9 * i + 3 + k] + 0.0722 * r.g[9 * i + 6 + k];
      const double norm = std::sqrt(lum_grad[0] * lum_grad[0] + lum_grad[1] * lum_grad[1] + lum_grad[2] * lum_grad[2]);
      EXPECT_GE(r.m[kMetricFloats * i] * (1 + 1e-4) + 1e-30, norm) << "sum of |grad f_k| vs |grad|";
      if (i == outside) {
        for (int c = 0; c < 3; ++c) EXPECT_EQ(r.v[3 * i + c], 0.0);
        for (int k = 0; k < 9; ++k) EXPECT_EQ(r.g[9 * i + k], 0.0);
        for (int k = 0; k < kMetricFloats; ++k) EXPECT_EQ(r.m[kMetricFloats * i + k], 0.0);
      }
      // e^-80 ~ 2e-35 of radiances ~1: nothing gets out of the dense medium.
      if (i == dense) {
        for (int c = 0; c < 3; ++c) EXPECT_LT(r.v[3 * i + c], 1e-30);
      }
    }
    // The points just above the floor and in the g = 0.999 lobe toward the lit floor do see light.
    EXPECT_GT(r.v[3 * 6], 0.0);
    if (with_dirs) {
      EXPECT_GT(r.v[3 * 10], 0.0);
    }
    std::printf("[ singular ] %s: above the floor %.4e, g=0.999 at 5 cm %.4e, dense %.1e\n",
                with_dirs ? "dirs" : "iso ", r.v[3 * 6], r.v[3 * 10], r.v[3 * dense]);
  }
}

// ==== The Hessian of the radius metric

TEST(SurfaceScatter, HessianMatchesFiniteDifferencesOfTheGradientInAHomogeneousFog) {
  // In one homogeneous medium with no boundary between x and the surfaces it sees, every factor's
  // Hessian is exact (the optical depth's too: (tau / r) P / r), so the metric's luminance Hessian
  // estimates the Hessian of Ls_surf; compare it with central differences of the analytic gradient
  // (common random numbers), over seeds as for the gradient. A directional light on a floor 10 m
  // out in a 24 m fog box: the floor's edges (a silhouette term) are e^-6 away. Checked by mutation:
  // fails (up to 8..30 tolerances) without the segment Hessian of the optical depth, without the
  // Hessian of cos_y, without the transmittance gradient, or with the 1/r^2 gradient off by 10%.
  Scene s;
  s.camera.origin = vec3(0, 0, 1.5f);
  s.camera.target = vec3(0, 0, 0);
  add_medium(s, make_box(vec3(-12), vec3(12)), vec3(0.6f), vec3(0.8f), 0.7f);
  add_surface(s, make_rectangle(vec3(0, -1.5f, 0), vec3(10, 0, 0), vec3(0, 0, -10)), vec3(0.7f), vec3(0));
  s.lights.push_back(directional_light(vec3(0.3f, -1, 0.2f), vec3(1.5f)));
  DeviceScene ds(shared_device(), s);
  const std::vector<float> pts = {0.2f, -1.2f, -0.3f, -0.8f, -0.7f, 0.5f, 0.9f, 0.0f, 0.7f};
  const std::vector<float> dirs = {0.3f, -1, 0.2f, 1, 0.2f, 0, -0.3f, -0.8f, 0.5f};
  const size_t n = pts.size() / 3;
  const int samples = 4096, seeds = 16;
  const double lum[3] = {0.2126, 0.7152, 0.0722};
  for (bool with_dirs : {false, true}) {
    SCOPED_TRACE(with_dirs ? "g = 0.7" : "isotropic");
    Query q{pts, with_dirs ? dirs : std::vector<float>{}, {}};
    // 6 per point: xx yy zz xy xz yz.
    std::vector<std::vector<double>> H, diff;
    for (int seed = 1; seed <= seeds; ++seed) {
      Result r = surface(ds, q, samples, uint32_t(seed));
      std::vector<double> fd(9 * n);  // fd[9 i + 3 a + b] = d/dx_b of the luminance gradient's a
      for (int b = 0; b < 3; ++b) {
        std::vector<double> hp(n), hm(n);
        for (size_t i = 0; i < n; ++i) {
          hp[i] = 0.02 * (double(pts[3 * i + 1]) + 1.5);
          hm[i] = -hp[i];
        }
        Query qp = displaced(q, b, hp, nullptr), qm = displaced(q, b, hm, nullptr);
        Result rp = surface(ds, qp, samples, uint32_t(seed)), rm = surface(ds, qm, samples, uint32_t(seed));
        for (size_t i = 0; i < n; ++i) {
          double step = double(qp.points[3 * i + b]) - double(qm.points[3 * i + b]);
          for (int a = 0; a < 3; ++a) {
            double gp = 0, gm = 0;
            for (int c = 0; c < 3; ++c) {
              gp += lum[c] * rp.g[9 * i + 3 * c + a];
              gm += lum[c] * rm.g[9 * i + 3 * c + a];
            }
            fd[9 * i + 3 * a + b] = (gp - gm) / step;
          }
        }
      }
      std::vector<double> h(6 * n), d(6 * n);
      const int ia[6] = {0, 1, 2, 0, 0, 1}, ib[6] = {0, 1, 2, 1, 2, 2};
      for (size_t i = 0; i < n; ++i)
        for (int e = 0; e < 6; ++e) {
          h[6 * i + e] = r.m[kMetricFloats * i + 1 + e];
          double sym = 0.5 * (fd[9 * i + 3 * ia[e] + ib[e]] + fd[9 * i + 3 * ib[e] + ia[e]]);
          d[6 * i + e] = h[6 * i + e] - sym;
        }
      H.push_back(h);
      diff.push_back(d);
    }
    Stats sh = stats_of(H), sd = stats_of(diff);
    std::vector<double> rel_tol;
    for (size_t i = 0; i < n; ++i) {
      double hn = 0;
      for (int e = 0; e < 6; ++e) hn += sh.mean[6 * i + e] * sh.mean[6 * i + e] * (e < 3 ? 1 : 2);
      hn = std::sqrt(hn);  // Frobenius norm
      double worst = 0, tol_rel = 0;
      for (int e = 0; e < 6; ++e) {
        const size_t j = 6 * i + e;
        // 6 standard errors of the mean difference; truncation (h = 2% of the height) ~(0.02)^2 / 6
        // of the scale, covered by 1e-3 |H|.
        const double tol = 6 * sd.se[j] + 1e-3 * hn;
        EXPECT_LE(std::fabs(sd.mean[j]), tol) << "point " << i << " entry " << e << ": H " << sh.mean[j]
                                              << ", H - FD " << sd.mean[j] << " +- " << sd.se[j];
        worst = std::max(worst, std::fabs(sd.mean[j]) / tol);
        tol_rel = std::max(tol_rel, tol / hn);
      }
      rel_tol.push_back(tol_rel);
      std::printf("[ hessian ] %s point %zu: |H| %.3e  |H-FD|/tol <= %.2f  tol/|H| <= %.3f\n",
                  with_dirs ? "g=0.7" : "iso  ", i, hn, worst, tol_rel);
    }
    // Power: at most one point (g = 0.7 with its lobe on the floor 30 cm below: noisy) may have a
    // tolerance above 20% of |H|.
    std::sort(rel_tol.begin(), rel_tol.end());
    EXPECT_LT(rel_tol[n - 2], 0.2) << "the comparison must have power";
  }
}
