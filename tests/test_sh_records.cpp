// Spherical-harmonic records (docs/rc.md): the kernels' projections of the incident radiance
// (ms.cl and ss_surfaces.cl with sh_order > 0) against their direction-free and phase-sampled
// estimates, the coefficients' gradients against finite differences, the cache's reading of the
// records (convolution toward the query, clamped at 0, never NaN; fitted gradients), and rc's
// choice of order, its gather through anisotropic media and its agreement with pt.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>
#include <nlohmann/json.hpp>
#include "cache/record_cache.h"
#include "cache/sh_convolution.h"
#include "math/fp64.h"
#include "render/multiple_scatter.h"
#include "render/renderer.h"
#include "render/surface_scatter.h"
#include "scene/device_scene.h"
#include "scene/scene.h"
#include "render_image.h"
#include "scene_builders.h"

using namespace vrc;
using namespace vrc::test;

namespace {

enum class Kernel { MultipleScatter, SurfaceScatter };

struct Outputs {
  std::vector<float> v, g;  // 3 K and 9 K per point (K = 1 without SH)
};

// equiangular: ms.cl's value estimator (its gradient is plain NEE's either way).
Outputs run(const DeviceScene& ds, Kernel kernel, const std::vector<float>& pts, const std::vector<float>* dirs,
            int order, int samples, uint32_t seed, bool gradient = true, bool equiangular = true) {
  InScatterBatch b = make_batch(pts, dirs, samples, seed);
  b.sh_order = order;
  const size_t K = size_t(order + 1) * (order + 1), n = b.count;
  Outputs o{std::vector<float>(3 * K * n), std::vector<float>(gradient ? 9 * K * n : 0)};
  float* g = gradient ? o.g.data() : nullptr;
  if (kernel == Kernel::MultipleScatter)
    multiple_scatter_device(ds, b, o.v.data(), g, nullptr, 1024, equiangular);
  else
    surface_scatter_device(ds, b, o.v.data(), g, nullptr);
  return o;
}

// The radiance toward w of point i's coefficients c (3 K per point) for HG asymmetry g, no window.
double convolve(const std::vector<float>& c, size_t i, int order, double g, const vec3& w, int channel) {
  const int K = (order + 1) * (order + 1);
  double Y[VRC_SH_MAX_COEFFS];
  fp64::vrc_sh_eval(order, w.x, w.y, w.z, Y);
  double sum = 0;
  for (int l = 0; l <= order; ++l)
    for (int m = -l; m <= l; ++m) {
      const int k = l * (l + 1) + m;
      sum += fp64::vrc_sh_hg_band(l, order, g, 0.0) * Y[k] * c[3 * (K * i + k) + channel];
    }
  return sum;
}

// A medium box [-1, 1]^3 (slightly chromatic, albedo 0.8) holding a floor and a coloured back wall,
// lit by a point light above the box and a small downward area light inside it.
Scene lit_box(float g) {
  Scene s;
  add_surface(s, make_rectangle(vec3(0, -0.8f, 0), vec3(0.9f, 0, 0), vec3(0, 0, -0.9f)), vec3(0.6f), vec3(0));
  add_surface(s, make_rectangle(vec3(0, 0, -0.9f), vec3(0.9f, 0, 0), vec3(0, 0.9f, 0)), vec3(0.7f, 0.3f, 0.2f), vec3(0));
  add_surface(s, make_rectangle(vec3(0.2f, 0.9f, 0.1f), vec3(0.25f, 0, 0), vec3(0, 0, 0.25f)), vec3(0), vec3(4));
  add_medium(s, make_box(vec3(-1), vec3(1)), vec3(1.0f, 1.2f, 1.4f), vec3(0.8f), g);
  s.lights.push_back(point_light(vec3(-0.4f, 1.9f, 0.2f), vec3(1.5f)));
  return s;
}

const std::vector<float> kPoints = {0.1f, -0.3f, 0.2f, -0.5f, 0.4f, -0.2f, 0.6f, 0.1f, 0.5f};
const std::vector<float> kDirections = {0, 0, -1, 0.6f, -0.8f, 0, -0.3f, 0.2f, -0.93f};

// Mean and standard error of the mean over seeds, per float.
struct SeedStats {
  std::vector<double> mean, se;
  explicit SeedStats(const std::vector<std::vector<double>>& runs) {
    const size_t n = runs[0].size(), s = runs.size();
    mean.assign(n, 0.0);
    se.assign(n, 0.0);
    for (const auto& r : runs)
      for (size_t j = 0; j < n; ++j) mean[j] += r[j] / s;
    for (const auto& r : runs)
      for (size_t j = 0; j < n; ++j) se[j] += (r[j] - mean[j]) * (r[j] - mean[j]) / (s - 1);
    for (double& v : se) v = std::sqrt(v / s);
  }
};

// For seeds 1..seeds: every coefficient's gradient G (9 per coefficient of each point) and G minus
// its central difference with step h on each axis, with the same random numbers (D).
void gradient_and_differences(const DeviceScene& ds, Kernel kernel, const std::vector<float>& pts, int order,
                              int samples, int seeds, float h, bool equiangular,
                              std::vector<std::vector<double>>& G, std::vector<std::vector<double>>& D) {
  const size_t K = size_t(order + 1) * (order + 1), np = pts.size() / 3;
  for (int sd = 1; sd <= seeds; ++sd) {
    const Outputs o = run(ds, kernel, pts, nullptr, order, samples, uint32_t(sd), true, equiangular);
    std::vector<double> g(o.g.begin(), o.g.end()), d(o.g.size());
    for (int a = 0; a < 3; ++a) {
      std::vector<float> pp = pts, pm = pts;
      for (size_t i = 0; i < np; ++i) {
        pp[3 * i + a] += h;
        pm[3 * i + a] -= h;
      }
      const Outputs op = run(ds, kernel, pp, nullptr, order, samples, uint32_t(sd), false, equiangular),
                    om = run(ds, kernel, pm, nullptr, order, samples, uint32_t(sd), false, equiangular);
      for (size_t j = 0; j < np * K; ++j)
        for (int c = 0; c < 3; ++c) {
          const size_t at = 9 * j + 3 * c + a;
          d[at] = g[at] - (double(op.v[3 * j + c]) - om.v[3 * j + c]) / (2 * h);
        }
    }
    G.push_back(g);
    D.push_back(d);
  }
}

}  // namespace

TEST(ShRecords, BandZeroIsTheDirectionFreeEstimate) {
  // Without a guiding direction the projection samples uniformly with the random numbers of the
  // direction-free estimate: c_00 Y_00 is that estimate. Skipping the gradient changes no value.
  DeviceScene ds(shared_device(), lit_box(0.7f));
  for (Kernel kernel : {Kernel::MultipleScatter, Kernel::SurfaceScatter}) {
    const Outputs rgb = run(ds, kernel, kPoints, nullptr, 0, 512, 5);
    const Outputs sh = run(ds, kernel, kPoints, nullptr, 3, 512, 5);
    const Outputs sh_no_grad = run(ds, kernel, kPoints, nullptr, 3, 512, 5, false);
    EXPECT_EQ(sh.v, sh_no_grad.v);
    for (size_t i = 0; i < 3; ++i)
      for (int c = 0; c < 3; ++c) {
        const double band0 = kShY00 * sh.v[3 * 16 * i + c], direct = rgb.v[3 * i + c];
        EXPECT_GT(direct, 0.0);
        EXPECT_NEAR(band0, direct, 1e-5 * direct + 1e-9) << "point " << i << " channel " << c;
      }
  }
}

TEST(ShRecords, ConvolutionMatchesThePhaseSampledEstimateTowardAnyDirection) {
  // Li(x, w) two ways: the phase-importance-sampled estimate toward w (the RGB records' kernel with
  // directions) and sum g^l c_lm Y_lm(w) of the projected incident radiance. Order 8, g = 0.7: the
  // truncated bands weigh 0.7^9 = 4 % of bands whose energy the smooth incident light hardly has.
  // The projection is guided toward w itself, toward another direction (-w: its records must serve
  // any camera) and by none (uniform).
  const float g = 0.7f;
  DeviceScene ds(shared_device(), lit_box(g));
  const int order = 8, seeds = 6, n = 16384;
  const std::vector<float> reversed = [] {
    std::vector<float> r(kDirections.size());
    for (size_t j = 0; j < r.size(); ++j) r[j] = -kDirections[j];
    return r;
  }();
  const std::vector<float>* guides[] = {&kDirections, &reversed, nullptr};
  for (Kernel kernel : {Kernel::MultipleScatter, Kernel::SurfaceScatter}) {
    for (const std::vector<float>* guide : guides) {
      std::vector<std::vector<double>> toward, convolved;
      for (int s = 1; s <= seeds; ++s) {
        const Outputs d = run(ds, kernel, kPoints, &kDirections, 0, n, uint32_t(s), false);
        const Outputs sh = run(ds, kernel, kPoints, guide, order, n, uint32_t(100 + s), false);
        std::vector<double> a, b;
        for (size_t i = 0; i < 3; ++i) {
          const vec3 w = normalize(vec3(kDirections[3 * i], kDirections[3 * i + 1], kDirections[3 * i + 2]));
          for (int c = 0; c < 3; ++c) {
            a.push_back(d.v[3 * i + c]);
            b.push_back(convolve(sh.v, i, order, g, w, c));
          }
        }
        toward.push_back(a);
        convolved.push_back(b);
      }
      SeedStats st(toward), sc(convolved);
      const char* how = guide == &kDirections ? "guided toward w" : guide ? "guided toward -w" : "uniform";
      for (size_t j = 0; j < st.mean.size(); ++j) {
        const double se = std::hypot(st.se[j], sc.se[j]);
        std::printf("%s, %s: point %zu ch %zu: toward w %.5f (se %.5f), SH %.5f (se %.5f)\n",
                    kernel == Kernel::MultipleScatter ? "ms" : "ss_surfaces", how, j / 3, j % 3, st.mean[j],
                    st.se[j], sc.mean[j], sc.se[j]);
        // Guided toward -w the projection sends few samples toward w: its noise there is the
        // largest (6 seeds put it at 5.9-6.2 % of the mean for the ms walks with or without the
        // light hierarchy), so that case is held to 9 %, the others to 6 %.
        const double sharp = guide && guide != &kDirections ? 0.09 : 0.06;
        EXPECT_LT(se, sharp * st.mean[j]) << how << ": the comparison must be sharp";
        EXPECT_NEAR(sc.mean[j], st.mean[j], 4 * se + 0.01 * st.mean[j]) << how << ": point " << j / 3 << " channel " << j % 3;
      }
    }
  }
}

TEST(ShRecords, MultipleScatteringCoefficientGradientsAreTheirFiniteDifferences) {
  // A 20 m box around a point light (walks practically never reach its boundary): with the same
  // random numbers the walks translate rigidly with x and keep their first direction, so the
  // central difference of every coefficient equals its gradient sample by sample, up to truncation
  // and rounding (the RGB gradient test in test_multiple_scatter.cpp, per coefficient).
  Scene s;
  add_medium(s, make_box(vec3(-10), vec3(10)), vec3(0.8f, 1.0f, 1.2f), vec3(0.8f), 0.6f);
  s.lights.push_back(point_light(vec3(0.1f, 0.2f, -0.1f), vec3(5)));
  DeviceScene ds(shared_device(), s);
  const std::vector<float> pts = {1, 0, 0, -0.5f, 1.0f, 0.8f};
  const int order = 3, seeds = 6, n = 2048;
  const float h = 1e-3f;
  std::vector<std::vector<double>> G, D;
  // Plain NEE for the value: the estimator the gradient differentiates sample by sample.
  gradient_and_differences(ds, Kernel::MultipleScatter, pts, order, n, seeds, h, false, G, D);
  SeedStats sg(G), sd(D);
  double largest = 0;
  for (double m : sg.mean) largest = std::max(largest, std::fabs(m));
  int checked = 0;
  for (size_t j = 0; j < sg.mean.size(); ++j) {
    EXPECT_LT(std::fabs(sd.mean[j]), 4 * sd.se[j] + 1e-4 * sg.se[j] + 1e-6 * largest) << "component " << j;
    if (std::fabs(sg.mean[j]) > 3 * sg.se[j]) {
      ++checked;
      EXPECT_LT(sd.se[j], 0.05 * sg.se[j] + 1e-7 * largest) << "CRN differences must be tighter than the noise";
    }
  }
  EXPECT_GE(checked, 16) << "enough coefficients with a clear gradient to test";
}

TEST(ShRecords, SurfaceScatteringCoefficientGradientsMatchFiniteDifferences) {
  // A point light above an infinite-looking floor in a fog box: no silhouettes. The gradient is
  // taken in the area domain (the surface point held, its direction and so every Y_k turning with
  // x), the finite differences move the sampled directions with x: the two agree in expectation,
  // so their difference is compared with its spread over seeds (as test_surface_scatter.cpp does).
  // Dropping the turn of Y_k makes the l >= 1 coefficients fail.
  Scene s;
  add_medium(s, make_box(vec3(-2), vec3(2)), vec3(0.4f, 0.6f, 0.9f), vec3(0.8f), 0.0f);
  add_surface(s, make_rectangle(vec3(0, -1.5f, 0), vec3(10, 0, 0), vec3(0, 0, -10)), vec3(0.7f), vec3(0));
  s.lights.push_back(point_light(vec3(0.1f, 1.9f, -0.05f), vec3(12.0f)));
  DeviceScene ds(shared_device(), s);
  const std::vector<float> pts = {0.2f, -1.2f, -0.3f, -0.8f, -0.9f, 0.5f};
  const int order = 2, K = 9, seeds = 12, n = 32768;
  const float h = 0.05f;
  std::vector<std::vector<double>> G, D;
  gradient_and_differences(ds, Kernel::SurfaceScatter, pts, order, n, seeds, h, true, G, D);
  SeedStats sg(G), sd(D);
  double largest = 0;
  for (double m : sg.mean) largest = std::max(largest, std::fabs(m));
  int powerful = 0, total = 0;
  for (size_t j = 0; j < sg.mean.size(); ++j) {
    // 5 standard errors of mean(G - D); 2 % of the largest gradient for the FD's truncation at this
    // step (h = 5 cm, a few percent of the distances to floor and light) and FP32 rounding.
    const double tol = 5 * sd.se[j] + 0.02 * largest;
    EXPECT_LT(std::fabs(sd.mean[j]), tol) << "point " << j / (9 * K) << " coefficient " << (j / 9) % K << " channel "
                                          << (j / 3) % 3 << " axis " << j % 3 << ": G " << sg.mean[j];
    ++total;
    if (tol < 0.3 * std::fabs(sg.mean[j])) ++powerful;
  }
  std::printf("[ sh gradient ] %d of %d components tested to 30 %% of their size or better\n", powerful, total);
  // The large components (bands 0 and 1) are what the test has power for.
  EXPECT_GE(powerful, 12) << "the comparison must have power";
}

TEST(ShRecords, LookupConvolvesTowardTheQueryClampedAndNeverNaN) {
  const int order = 8, K = 81;
  ShConvolution conv(order, {0.9f, 0.0f});
  auto record_of = [&](const std::function<double(int)>& coefficient) {
    CacheRecord r;
    r.position = vec3(0.0f);
    r.radius = 1.0f;
    r.medium = 0;
    r.sh.resize(3 * K);
    r.sh_gradient.assign(3 * K, vec3(0.0f));
    for (int k = 0; k < K; ++k)
      for (int c = 0; c < 3; ++c) r.sh[3 * k + c] = float(coefficient(k));
    r.value = vec3(kShY00 * r.sh[0]);
    r.constant = true;
    return r;
  };
  // A delta of incident light from w0 (c_k = Y_k(w0)), the worst case for ringing at g = 0.9.
  const vec3 w0 = normalize(vec3(0.3f, 0.8f, -0.5f));
  double Y0[VRC_SH_MAX_COEFFS];
  fp64::vrc_sh_eval(order, w0.x, w0.y, w0.z, Y0);
  const CacheRecord delta = record_of([&](int k) { return 10 * Y0[k]; });
  std::mt19937 rng(1);
  std::normal_distribution<float> nd(0, 1);
  float basis[ShConvolution::kMaxCoefficients];
  int zeros = 0;
  for (int t = 0; t < 2000; ++t) {
    const vec3 w = normalize(vec3(nd(rng), nd(rng), nd(rng)));
    conv.basis(0, w, basis);
    const vec3 L = extrapolate_sh(delta, vec3(0.01f), basis, conv.used(0));
    for (int c = 0; c < 3; ++c) {
      ASSERT_TRUE(std::isfinite(L[c]));
      ASSERT_GE(L[c], 0.0f);
    }
    zeros += L.x == 0.0f;
  }
  // Forward scattering peaks for a camera ray travelling along w0, toward where the light comes
  // from (the cosine of shared/phase.h: w . w0 = 1).
  conv.basis(0, w0, basis);
  const float peak = extrapolate_sh(delta, vec3(0.0f), basis, conv.used(0)).x;
  conv.basis(0, -w0, basis);
  const float back = extrapolate_sh(delta, vec3(0.0f), basis, conv.used(0)).x;
  EXPECT_GT(peak, 20 * back) << "forward scattering toward w = w0";
  EXPECT_NEAR(peak, 10 * fp64::vrc_sh_hg_kernel(1.0, order, 0.9, conv.window_strength(0)), 1e-3 * peak);
  std::printf("delta at g 0.9, order 8: window %.3f, %d of 2000 directions clamped to 0\n", conv.window_strength(0), zeros);

  // Coefficients that are not finite never leak out as NaN.
  CacheRecord broken = delta;
  broken.sh[5] = std::nanf("");
  conv.basis(0, w0, basis);
  const vec3 Lb = extrapolate_sh(broken, vec3(0.0f), basis, conv.used(0));
  EXPECT_TRUE(all_finite(Lb));

  // Through the cache: the blend of one record is its convolution toward the query's direction; an
  // isotropic medium's query reads band 0 alone.
  RecordCache cache(vec3(-2.0f), vec3(2.0f));
  CacheRecord smooth = record_of([](int k) { return k == 0 ? 2.0 : 0.1 / (1 + k); });
  cache.insert(smooth);
  smooth.medium = 1;
  cache.insert(smooth);
  const vec3 w = normalize(vec3(0.1f, -0.2f, 1.0f));
  conv.basis(0, w, basis);
  double expected = 0;
  for (int k = 0; k < K; ++k) expected += basis[k] * smooth.sh[3 * k];
  vec3 L;
  ASSERT_EQ(cache.lookup(vec3(0.1f), 0, L, nullptr, nullptr, basis, conv.used(0)), 1);
  EXPECT_NEAR(L.x, expected, 1e-5);
  conv.basis(1, w, basis);
  ASSERT_EQ(cache.lookup(vec3(0.1f), 1, L, nullptr, nullptr, basis, conv.used(1)), 1);
  EXPECT_NEAR(L.x, kShY00 * 2.0f, 1e-6);
}

TEST(ShRecords, FittedGradientsOfCoefficientsReproduceALinearField) {
  // Records on a grid whose coefficients are linear in position: the neighbour fit must return
  // every coefficient's gradient, and the blend then reproduces the field between records.
  const int K = 9;
  auto coefficient = [](int k, int c, const vec3& x) { return 1.0f + 0.1f * k + 0.05f * c + (0.3f - 0.02f * k) * x.x + 0.2f * x.y - 0.1f * c * x.z; };
  RecordCache cache(vec3(-2.0f), vec3(2.0f));
  for (int i = -3; i <= 3; ++i)
    for (int j = -3; j <= 3; ++j)
      for (int l = -3; l <= 3; ++l) {
        CacheRecord r;
        r.position = vec3(0.2f * i, 0.2f * j, 0.2f * l);
        r.radius = 0.3f;
        r.medium = 0;
        r.constant = true;
        r.sh.resize(3 * K);
        r.sh_gradient.assign(3 * K, vec3(0.0f));
        for (int k = 0; k < K; ++k)
          for (int c = 0; c < 3; ++c) r.sh[3 * k + c] = coefficient(k, c, r.position);
        r.value = vec3(kShY00 * r.sh[0], kShY00 * r.sh[1], kShY00 * r.sh[2]);
        cache.insert(r);
      }
  cache.fit_gradients(2.0f);
  const CacheRecord& centre = cache.records()[3 * 49 + 3 * 7 + 3];
  ASSERT_FALSE(centre.constant);
  for (int k = 0; k < K; ++k)
    for (int c = 0; c < 3; ++c) {
      const vec3 g = centre.sh_gradient[3 * k + c];
      EXPECT_NEAR(g.x, 0.3f - 0.02f * k, 1e-4);
      EXPECT_NEAR(g.y, 0.2f, 1e-4);
      EXPECT_NEAR(g.z, -0.1f * c, 1e-4);
    }
}

namespace {

// A spot light shines into a forward-scattering fog box standing on a larger floor: the floor
// around the box is lit by the spot only through the fog.
std::string fog_box_on_floor(float g) {
  return R"({
  "camera": {"origin": [0, 2.5, 6], "target": [0, 0.5, 0], "fov": 45, "width": 64, "height": 64},
  "shapes": [
    {"type": "rectangle", "name": "floor", "center": [0, 0, 0], "u": [4, 0, 0], "v": [0, 0, -4], "albedo": 0.7},
    {"type": "sphere", "name": "occluder", "center": [0.1, 1.0, 0], "radius": 0.25, "albedo": 0.5}
  ],
  "media": [{"name": "fog", "sigma_t": 0.4, "albedo": 0.8, "g": )" +
         std::to_string(g) + R"(,
             "shape": {"type": "box", "min": [-1, 0.0, -1], "max": [1, 1.6, 1]}}],
  "lights": [{"type": "spot", "position": [0, 3, 0], "target": [0, 0, 0], "intensity": 40,
              "cutoff_angle": 30, "beam_width": 20}]
})";
}

}  // namespace

TEST(ShRecords, RcChoosesTheOrderAndIsotropicMediaKeepRgbRecords) {
  auto aniso = scene_from(fog_box_on_floor(0.5f), 16), iso = scene_from(fog_box_on_floor(0.0f), 16);
  const Image a = render(aniso, "rc", {{"spp", 1}}), b = render(aniso, "rc", {{"spp", 1}, {"sh_order", 3}}),
               c = render(iso, "rc", {{"spp", 1}}), d = render(aniso, "rc", {{"spp", 1}, {"sh_order", -1}});
  EXPECT_EQ(a.stats["cache"]["sh_order"].get<int>(), default_sh_order(0.5f, 0.05f));
  EXPECT_EQ(b.stats["cache"]["sh_order"].get<int>(), 3);
  EXPECT_EQ(c.stats["cache"]["sh_order"].get<int>(), 0);
  EXPECT_EQ(d.stats["cache"]["sh_order"].get<int>(), 0);
  const double rgb_bytes = c.stats["cache"]["bytes_per_record"]["indirect"].get<double>();
  EXPECT_EQ(d.stats["cache"]["bytes_per_record"]["indirect"].get<double>(), rgb_bytes);
  EXPECT_EQ(b.stats["cache"]["bytes_per_record"]["indirect"].get<double>(), rgb_bytes + 16 * 3 * 16);
}

TEST(ShRecords, GatherRaysReadSphericalHarmonicRecordsInAnisotropicFog) {
  // Without the surface cache, the light a forward-scattering fog (g = 0.6) scatters onto the
  // first surfaces comes from gather rays that read the SH records (the path-traced surface term
  // leaves exactly those segments out: surface_first 3). Before SH records that light was path
  // traced; now both the whole image and the floor around the box must match pt.
  auto scene = scene_from(fog_box_on_floor(0.6f), 32);
  const Image pt = render(scene, "pt", {{"spp", 2048}, {"seed", 3}});
  const Image rc = render(scene, "rc", {{"spp", 8}, {"seed", 3}, {"surface_cache", 0}, {"sh_order", 4}});
  EXPECT_GT(rc.stats["cache"]["queries"].get<double>(), 0.0);
  EXPECT_NEAR(rc.mean() / pt.mean(), 1.0, 0.02);
  EXPECT_NEAR(rc.mean(26, 32) / pt.mean(26, 32), 1.0, 0.05) << "the floor in front of the box";
}

TEST(ShRecords, AMovedCameraReusesTheSphericalHarmonicRecords) {
  // SH records hold every direction: after the camera moves (same content), rc reads the kept
  // records toward the new rays and agrees with a fresh render; camera-direction records
  // (sh_order -1) are never kept.
  auto at = [](vec3 origin) {
    Scene s;
    load_scene_json(s, fog_box_on_floor(0.6f), ".");
    s.camera.width = s.camera.height = 24;
    s.camera.origin = origin;
    return std::make_shared<DeviceScene>(shared_device(), s);
  };
  auto a = at(vec3(0, 2.5f, 6)), b = at(vec3(1.5f, 2.0f, 5.5f));
  ASSERT_EQ(a->content_hash(), b->content_hash());
  auto reused = [](const Renderer& r) {
    return nlohmann::json::parse(r.stats_json())["cache"]["reused_records"].get<double>();
  };
  for (int order : {4, -1}) {
    Renderer kept(shared_device(), "rc");
    kept.set_int("sh_order", order);
    kept.set_int("spp", 4);
    kept.set_scene(a);
    kept.render();
    kept.set_scene(b);
    kept.render();
    if (order < 0) {
      EXPECT_EQ(reused(kept), 0.0);
      continue;
    }
    EXPECT_GT(reused(kept), 0.0);
    Renderer fresh(shared_device(), "rc");
    fresh.set_int("sh_order", order);
    fresh.set_int("spp", 4);
    fresh.set_scene(b);
    fresh.render();
    double sa = 0, sb = 0;
    for (size_t i = 0; i < fresh.framebuffer().size(); ++i) {
      sa += kept.framebuffer()[i];
      sb += fresh.framebuffer()[i];
    }
    EXPECT_NEAR(sa / sb, 1.0, 0.03);
  }
}
