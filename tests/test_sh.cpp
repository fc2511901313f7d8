// The real spherical-harmonic module shared by host and kernels (kernels/shared/sh.h, sh_phase.h),
// on the host in FP64: orthonormality, projections with known coefficients, rotation invariance of
// band energies, the Cartesian derivatives against finite differences on the sphere, the HG zonal
// convolution against numerical integration over the sphere, and the ringing window.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <vector>
#include "cache/sh_convolution.h"
#include "math/fp64.h"
#include "scene_builders.h"

using namespace vrc;
using fp64::vrc_real3;
using fp64::vrc_sh_count;
using fp64::vrc_sh_index;

namespace {

constexpr int kMax = VRC_SH_MAX_ORDER, kCount = VRC_SH_MAX_COEFFS;
constexpr double kPi = 3.14159265358979323846;

// Calls visit(w, weight) at the nodes of a quadrature over the unit sphere: Gauss-Legendre in z,
// the trapezoid rule in phi (exact for polynomials of degree < 2 nz in z and < nphi in phi).
void sphere_nodes(int nz, int nphi, const std::function<void(const vrc_real3&, double)>& visit) {
  const test::GaussLegendre gl(nz);
  const std::vector<double>&z = gl.x, &w = gl.w;
  for (int i = 0; i < nz; ++i) {
    const double s = std::sqrt(std::max(0.0, 1 - z[i] * z[i]));
    for (int j = 0; j < nphi; ++j) {
      const double phi = 2 * kPi * (j + 0.5) / nphi;
      visit({s * std::cos(phi), s * std::sin(phi), z[i]}, w[i] * (2 * kPi / nphi));
    }
  }
}

double sphere_integral(const std::function<double(const vrc_real3&)>& f, int nz = 96, int nphi = 192) {
  double sum = 0;
  sphere_nodes(nz, nphi, [&](const vrc_real3& w, double weight) { sum += weight * f(w); });
  return sum;
}

std::vector<double> eval(int order, const vrc_real3& w) {
  std::vector<double> Y(kCount, 0.0);
  fp64::vrc_sh_eval(order, w.x, w.y, w.z, Y.data());
  return Y;
}

// The coefficients of f up to `order`, by quadrature.
std::vector<double> project(int order, const std::function<double(const vrc_real3&)>& f, int nz = 96, int nphi = 192) {
  std::vector<double> c(vrc_sh_count(order), 0.0);
  sphere_nodes(nz, nphi, [&](const vrc_real3& w, double weight) {
    const double fw = f(w) * weight;
    const std::vector<double> Y = eval(order, w);
    for (size_t k = 0; k < c.size(); ++k) c[k] += fw * Y[k];
  });
  return c;
}

// A rotation matrix from three Euler angles, applied as R w.
struct Rotation {
  double m[3][3];
  Rotation(double a, double b, double c) {
    const double ca = std::cos(a), sa = std::sin(a), cb = std::cos(b), sb = std::sin(b), cc = std::cos(c),
                 sc = std::sin(c);
    const double Rz1[3][3] = {{ca, -sa, 0}, {sa, ca, 0}, {0, 0, 1}}, Ry[3][3] = {{cb, 0, sb}, {0, 1, 0}, {-sb, 0, cb}},
                 Rz2[3][3] = {{cc, -sc, 0}, {sc, cc, 0}, {0, 0, 1}};
    double t[3][3] = {{0}};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k) t[i][j] += Ry[i][k] * Rz2[k][j];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        m[i][j] = 0;
        for (int k = 0; k < 3; ++k) m[i][j] += Rz1[i][k] * t[k][j];
      }
  }
  vrc_real3 inverse(const vrc_real3& w) const {  // R^T w
    return {m[0][0] * w.x + m[1][0] * w.y + m[2][0] * w.z, m[0][1] * w.x + m[1][1] * w.y + m[2][1] * w.z,
            m[0][2] * w.x + m[1][2] * w.y + m[2][2] * w.z};
  }
};

}  // namespace

TEST(SphericalHarmonics, BasisIsOrthonormalUpToOrderEight) {
  // Products of degree <= 16: 20 Gauss nodes and 40 phi steps integrate them exactly.
  std::vector<double> gram(kCount * kCount, 0.0);
  sphere_nodes(20, 40, [&](const vrc_real3& w, double weight) {
    const std::vector<double> Y = eval(kMax, w);
    for (int k = 0; k < kCount; ++k)
      for (int j = 0; j < kCount; ++j) gram[k * kCount + j] += weight * Y[k] * Y[j];
  });
  for (int k = 0; k < kCount; ++k)
    for (int j = 0; j < kCount; ++j) EXPECT_NEAR(gram[k * kCount + j], k == j ? 1.0 : 0.0, 1e-10) << k << " " << j;
}

TEST(SphericalHarmonics, ProjectionsOfFunctionsWithKnownCoefficients) {
  // Low-order basis functions in closed form (the convention of sh.h: no Condon-Shortley phase).
  const vrc_real3 w = fp64::normalize(vrc_real3{0.3, -0.5, 0.8});
  std::vector<double> Y = eval(2, w);
  EXPECT_NEAR(Y[0], 0.5 / std::sqrt(kPi), 1e-14);
  EXPECT_NEAR(Y[vrc_sh_index(1, -1)], std::sqrt(3 / (4 * kPi)) * w.y, 1e-14);
  EXPECT_NEAR(Y[vrc_sh_index(1, 0)], std::sqrt(3 / (4 * kPi)) * w.z, 1e-14);
  EXPECT_NEAR(Y[vrc_sh_index(1, 1)], std::sqrt(3 / (4 * kPi)) * w.x, 1e-14);
  EXPECT_NEAR(Y[vrc_sh_index(2, -2)], 0.5 * std::sqrt(15 / kPi) * w.x * w.y, 1e-14);
  EXPECT_NEAR(Y[vrc_sh_index(2, 0)], 0.25 * std::sqrt(5 / kPi) * (3 * w.z * w.z - 1), 1e-14);
  EXPECT_NEAR(Y[vrc_sh_index(2, 2)], 0.25 * std::sqrt(15 / kPi) * (w.x * w.x - w.y * w.y), 1e-14);

  // The clamped cosine max(0, z): c_00 = sqrt(pi)/2, c_10 = sqrt(pi/3), c_20 = sqrt(5 pi)/8, the odd
  // bands above 1 and every m != 0 vanish. Its kink converges slowly: a fine quadrature.
  std::vector<double> c = project(4, [](const vrc_real3& v) { return std::max(0.0, v.z); }, 400, 16);
  EXPECT_NEAR(c[0], std::sqrt(kPi) / 2, 1e-4);
  EXPECT_NEAR(c[vrc_sh_index(1, 0)], std::sqrt(kPi / 3), 1e-4);
  EXPECT_NEAR(c[vrc_sh_index(2, 0)], std::sqrt(5 * kPi) / 8, 1e-4);
  EXPECT_NEAR(c[vrc_sh_index(3, 0)], 0.0, 1e-4);
  for (int l = 1; l <= 4; ++l)
    for (int m = -l; m <= l; ++m)
      if (m != 0) {
        EXPECT_NEAR(c[vrc_sh_index(l, m)], 0.0, 1e-10) << l << " " << m;
      }

  // A known combination of order-8 functions comes back exactly.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> truth(kCount);
  for (double& t : truth) t = u(rng);
  std::vector<double> back = project(kMax, [&](const vrc_real3& v) {
    std::vector<double> Yv = eval(kMax, v);
    double f = 0;
    for (int k = 0; k < kCount; ++k) f += truth[k] * Yv[k];
    return f;
  }, 20, 40);
  for (int k = 0; k < kCount; ++k) EXPECT_NEAR(back[k], truth[k], 1e-10) << "k " << k;
}

TEST(SphericalHarmonics, BandEnergiesAreInvariantUnderRotation) {
  // A lumpy, asymmetric function (two HG lobes and a tilted ramp), projected before and after three
  // rotations: every band's energy stays, while the coefficients themselves change.
  auto f = [](const vrc_real3& w) {
    const vrc_real3 a = fp64::normalize(vrc_real3{0.2, 0.9, -0.3}), b = fp64::normalize(vrc_real3{-0.7, 0.1, 0.5});
    return fp64::vrc_hg_eval(fp64::dot(w, a), 0.6) + 0.5 * fp64::vrc_hg_eval(fp64::dot(w, b), 0.3) + 0.1 * (w.x + 2 * w.z);
  };
  const std::vector<double> c = project(kMax, f);
  for (const Rotation& R : {Rotation(0.3, 1.1, -0.7), Rotation(2.0, 0.4, 1.5), Rotation(-1.2, 2.5, 0.1)}) {
    const std::vector<double> cr = project(kMax, [&](const vrc_real3& w) { return f(R.inverse(w)); });
    double changed = 0;
    for (int l = 0; l <= kMax; ++l) {
      const double e = fp64::vrc_sh_band_energy(c.data(), l), er = fp64::vrc_sh_band_energy(cr.data(), l);
      EXPECT_NEAR(er, e, 1e-9 + 1e-7 * e) << "band " << l;
      for (int m = -l; m <= l; ++m) changed = std::max(changed, std::fabs(cr[vrc_sh_index(l, m)] - c[vrc_sh_index(l, m)]));
    }
    EXPECT_GT(changed, 1e-3) << "the rotation must actually move the coefficients";
  }
}

TEST(SphericalHarmonics, CartesianDerivativesMatchFiniteDifferencesOnTheSphere) {
  // The tangential part of dY (sh.h) is the derivative along the sphere: compare with central
  // differences along two tangents at random directions.
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 1);
  const double h = 1e-6;
  for (int trial = 0; trial < 20; ++trial) {
    const vrc_real3 w = fp64::normalize(vrc_real3{n(rng), n(rng), n(rng)});
    std::vector<double> Y(kCount), dY(3 * kCount);
    fp64::vrc_sh_eval_with_gradient(kMax, w.x, w.y, w.z, Y.data(), dY.data());
    vrc_real3 t1 = fp64::normalize(fp64::cross(w, vrc_real3{0.3, 0.5, 0.7})), t2 = fp64::cross(w, t1);
    for (const vrc_real3& t : {t1, t2}) {
      const std::vector<double> Yp = eval(kMax, fp64::normalize(w + t * h)), Ym = eval(kMax, fp64::normalize(w - t * h));
      for (int k = 0; k < kCount; ++k) {
        const double analytic = t.x * dY[3 * k] + t.y * dY[3 * k + 1] + t.z * dY[3 * k + 2];
        EXPECT_NEAR(analytic, (Yp[k] - Ym[k]) / (2 * h), 1e-6 * (1 + std::fabs(analytic))) << "k " << k;
      }
    }
  }
}

TEST(SphericalHarmonics, HenyeyGreensteinConvolutionMatchesIntegrationOverTheSphere) {
  // For an incident radiance with coefficients up to order 4, sum_lm g^l c_lm Y_lm(w) (no window)
  // must equal the integral of p(w . w') L_in(w') over the sphere. The HG peak at g = +-0.9 is
  // about 0.1 rad wide: a fine quadrature.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  std::vector<double> c(vrc_sh_count(4));
  for (double& v : c) v = u(rng);
  c[0] = 3.0;  // positive overall
  auto L_in = [&](const vrc_real3& w) {
    std::vector<double> Y = eval(4, w);
    double f = 0;
    for (size_t k = 0; k < c.size(); ++k) f += c[k] * Y[k];
    return f;
  };
  const vrc_real3 dirs[] = {fp64::normalize(vrc_real3{0.1, 0.2, 0.97}), fp64::normalize(vrc_real3{-0.8, 0.5, -0.3})};
  for (double g : {-0.9, 0.0, 0.5, 0.9}) {
    for (const vrc_real3& w : dirs) {
      const double numeric = sphere_integral([&](const vrc_real3& v) { return fp64::vrc_hg_eval(fp64::dot(w, v), g) * L_in(v); }, 600, 1200);
      std::vector<double> Y = eval(4, w);
      double sh = 0;
      for (int l = 0; l <= 4; ++l)
        for (int m = -l; m <= l; ++m) sh += fp64::vrc_sh_hg_band(l, 4, g, 0.0) * c[vrc_sh_index(l, m)] * Y[vrc_sh_index(l, m)];
      EXPECT_NEAR(sh, numeric, 1e-5 * std::fabs(numeric)) << "g " << g;
    }
  }
}

TEST(SphericalHarmonics, WindowKeepsTheTruncatedKernelNearlyNonNegative) {
  // Without a window, HG truncated at order L rings for strong g; the chosen window (sh_phase.h)
  // must bring its negative lobe to at most 1 % of its peak, leave weak anisotropy untouched and
  // never raise a band.
  for (int L = 1; L <= kMax; ++L) {
    for (double g : {-0.9, -0.5, 0.3, 0.5, 0.7, 0.9}) {
      const double s = fp64::vrc_sh_window_strength(L, g);
      const double before = fp64::vrc_sh_hg_ringing(L, g, 0.0), after = fp64::vrc_sh_hg_ringing(L, g, s);
      // 1 % where the Hann family reaches it; where it does not (g = 0.9 at order 4), its best.
      EXPECT_LE(after, 0.015) << "L " << L << " g " << g << " s " << s;
      EXPECT_LE(after, before + 1e-12);
      for (int l = 0; l <= L; ++l)
        EXPECT_LE(std::fabs(fp64::vrc_sh_hg_band(l, L, g, s)), std::pow(std::fabs(g), l) + 1e-15);
      if (before <= 0.01) {
        EXPECT_EQ(s, 0.0) << "no ringing, no window";
      }
    }
  }
  EXPECT_GT(fp64::vrc_sh_hg_ringing(2, 0.9, 0.0), 0.05) << "the unwindowed truncation does ring";
}

TEST(SphericalHarmonics, ConvolvedBasisAndDefaultOrder) {
  // ShConvolution's basis is band weight times Y_k; an isotropic medium reads band 0 alone.
  ShConvolution conv(3, {0.0f, 0.6f});
  EXPECT_EQ(conv.used(0), 1);
  EXPECT_EQ(conv.used(1), 16);
  float b[ShConvolution::kMaxCoefficients];
  const vec3 w = normalize(vec3(0.2f, -0.4f, 0.9f));
  conv.basis(1, w, b);
  std::vector<double> Y = eval(3, {w.x, w.y, w.z});
  const double s = conv.window_strength(1);
  for (int l = 0; l <= 3; ++l)
    for (int m = -l; m <= l; ++m)
      EXPECT_NEAR(b[vrc_sh_index(l, m)], fp64::vrc_sh_hg_band(l, 3, 0.6, s) * Y[vrc_sh_index(l, m)], 1e-6);
  // |g|^(L+1) <= tolerance^(2/3), at least 3.
  EXPECT_EQ(default_sh_order(0.7f, 0.05f), 5);
  EXPECT_EQ(default_sh_order(0.8f, 0.05f), 8);
  EXPECT_EQ(default_sh_order(0.6f, 0.05f), 3);
  EXPECT_EQ(default_sh_order(0.5f, 0.05f), 3);
  EXPECT_EQ(default_sh_order(0.3f, 0.05f), 3);
  EXPECT_EQ(default_sh_order(-0.5f, 0.05f), 3);
  EXPECT_EQ(default_sh_order(0.7f, 0.5f), 3);
  EXPECT_EQ(default_sh_order(0.95f, 0.05f), 8);
  EXPECT_EQ(default_sh_order(0.7f, 0.001f), 8);
}
