// FP64 host reference of kernels/ss.cl: the same estimator, sample sequence and shared math
// (lib/math/fp64.h), with ray queries done in double by brute force over the scene's triangles.
// It exists to be compared against the kernel; it is not meant to be fast.
#include <cmath>
#include <limits>
#include "math/fp64.h"
#include "reference/single_scatter_fp64.h"
#include "scene/device_scene.h"

namespace vrc {
namespace {

using namespace fp64;

constexpr int kMaxCrossings = 64;  // VRC_MAX_CROSSINGS in kernels/device/medium.h
constexpr double kInf = std::numeric_limits<double>::infinity();

struct HostScene {
  const DeviceScene& ds;
  double eps;

  vrc_real3 v0(int t) const { return from_cl(ds.triangles[t].v0); }
  vrc_real3 e1(int t) const { return from_cl(ds.triangles[t].e1); }
  vrc_real3 e2(int t) const { return from_cl(ds.triangles[t].e2); }

  // Closest hit in (tmin, tmax) with the kernels' tie-break: boundaries compete eps farther away.
  int intersect(vrc_real3 o, vrc_real3 d, double tmin, double tmax, double& t_hit) const {
    int best = -1;
    double key = tmax;
    for (int i = 0; i < int(ds.triangles.size()); ++i) {
      double bias = ds.triangles[i].medium >= 0 ? eps : 0.0;
      vrc_real3 a = e1(i), b = e2(i);
      vrc_real3 p = cross(d, b);
      double det = dot(a, p);
      if (std::fabs(det) < 1e-30) continue;
      double inv = 1.0 / det;
      vrc_real3 s = o - v0(i);
      double u = dot(s, p) * inv;
      if (u < 0 || u > 1) continue;
      vrc_real3 q = cross(s, a);
      double v = dot(d, q) * inv;
      if (v < 0 || u + v > 1) continue;
      double t = dot(b, q) * inv;
      if (t <= tmin || t >= key - bias) continue;
      key = t + bias;
      t_hit = t;
      best = i;
    }
    return best;
  }

  vrc_real3 sigma_t(int m) const { return m < 0 ? vrc_real3{} : from_cl(ds.media[m].sigma_t); }

  int medium_after(int tri, vrc_real3 d) const {
    int m = ds.triangles[tri].medium;
    return dot(d, cross(e1(tri), e2(tri))) < 0 ? m : ds.media[m].parent;
  }

  int locate_medium(vrc_real3 x) const {
    const vrc_real3 d{0.57735027, 0.58708465, 0.56810385};
    double tmin = 0;
    for (int i = 0; i < 4 * kMaxCrossings; ++i) {
      double t = 0;
      int tri = intersect(x, d, tmin, kInf, t);
      if (tri < 0) return -1;
      int m = ds.triangles[tri].medium;
      if (m >= 0) return dot(d, cross(e1(tri), e2(tri))) > 0 ? m : ds.media[m].parent;
      x = x + d * t;
      tmin = eps;
    }
    return -1;
  }

  // Mirrors vrc_optical_depth (kernels/device/medium.h).
  bool optical_depth(vrc_real3 x, vrc_real3 wi, double dist, bool infinite, bool stop_short, int medium,
                     vrc_real3& tau, vrc_real3 dtau[3]) const {
    vrc_real3 p = x;
    double travelled = 0;
    tau = {};
    dtau[0] = dtau[1] = dtau[2] = {};
    for (int i = 0; i <= kMaxCrossings; ++i) {
      double remaining = infinite ? kInf : dist - travelled - (stop_short ? eps : 0.0);
      double t = 0;
      int tri = intersect(p, wi, eps, remaining, t);
      vrc_real3 sigma = sigma_t(medium);
      if (tri < 0) {
        if (infinite) return medium < 0;
        tau += sigma * (dist - travelled);
        break;
      }
      if (ds.triangles[tri].medium < 0) return false;
      tau += sigma * t;
      travelled += t;
      int next = medium_after(tri, wi);
      vrc_real3 jump = sigma_t(next) - sigma;
      vrc_real3 n = normalize(cross(e1(tri), e2(tri)));
      double cn = dot(n, wi);
      vrc_real3 n_along = cn > 0 ? n : -n;
      double scale = (infinite ? 1.0 : std::fmax(0.0, 1.0 - travelled / dist)) / std::fmax(std::fabs(cn), 1e-3);
      dtau[0] += n_along * (jump.x * scale);
      dtau[1] += n_along * (jump.y * scale);
      dtau[2] += n_along * (jump.z * scale);
      medium = next;
      p = p + wi * t;
      if (i == kMaxCrossings) return false;
    }
    if (!infinite) {
      dtau[0] -= wi * (tau.x / dist);
      dtau[1] -= wi * (tau.y / dist);
      dtau[2] -= wi * (tau.z / dist);
    }
    return true;
  }

  double importance(const vrc_light& l, vrc_real3 x, double sigma) const {
    double area = 0;
    vrc_real3 position = from_cl(l.position), axis = from_cl(l.direction);
    vrc_real3 I = from_cl(l.intensity);
    double lum = 0.2126 * I.x + 0.7152 * I.y + 0.0722 * I.z;
    if (l.type == VRC_LIGHT_AREA) {
      vrc_real3 a = e1(l.triangle), b = e2(l.triangle);
      vrc_real3 n = cross(a, b);
      area = 0.5 * length(n);
      axis = n / (2 * area);
      position = v0(l.triangle) + (a + b) * (1.0 / 3.0);
    }
    return vrc_light_importance(l.type, lum, position, axis, l.cutoff, l.beam, l.inv_transition, area,
                                x, sigma, eps);
  }
};

}  // namespace

void single_scatter_fp64(const DeviceScene& scene, const InScatterBatch& batch, double* value, double* gradient,
                         double* metric) {
  HostScene hs{scene, double(scene.info().ray_epsilon)};
  const int light_count = int(scene.lights.size());
  for (size_t i = 0; i < batch.count; ++i) {
    vrc_real3 x{batch.points[3 * i], batch.points[3 * i + 1], batch.points[3 * i + 2]};
    vrc_real3 val{}, grad[3] = {};
    double grad_abs = 0;
    vrc_sym3 hess = vrc_sym3_zero();
    const double lum[3] = {0.2126, 0.7152, 0.0722};
    int medium = hs.locate_medium(x);
    if (medium >= 0 && light_count > 0) {
      double g = scene.media[medium].g;
      vrc_real3 omega = batch.directions ? normalize(vrc_real3{batch.directions[3 * i], batch.directions[3 * i + 1],
                                                               batch.directions[3 * i + 2]})
                                         : vrc_real3{0, 0, 1};
      int isotropic = !batch.directions || vrc_hg_is_isotropic(g);
      double eye_distance = batch.directions && batch.eye_distances ? batch.eye_distances[i] : 0.0;
      vrc_real3 st = hs.sigma_t(medium);
      double sigma = (st.x + st.y + st.z) / 3.0;
      double total = 0;
      for (const vrc_light& l : scene.lights) total += hs.importance(l, x, sigma);
      unsigned key = unsigned(vrc_splitmix64((vrc_ulong(batch.seed) << 32) ^ vrc_ulong(i)));
      int boost = 1;  // vrc_ss_sample_count of kernels/ss.cl
      for (const vrc_light& l : scene.lights) {
        if (l.type != VRC_LIGHT_AREA) continue;
        boost = std::max(boost, vrc_area_light_sample_boost(x, hs.v0(l.triangle), hs.e1(l.triangle), hs.e2(l.triangle)));
      }
      const int n = batch.samples * boost;
      for (int k = 0; k < n && total > 0; ++k) {
        vrc_rng rng = vrc_rng_seed(vrc_ulong(i), vrc_ulong(k), vrc_ulong(batch.seed));
        double u_light = vrc_stratified(k, n, key, 0, &rng);
        double u1 = vrc_stratified(k, n, key, 1, &rng), u2 = vrc_stratified(k, n, key, 2, &rng);
        double target = u_light * total, acc = 0, q = 0;
        int j = 0;
        for (; j < light_count; ++j) {
          q = hs.importance(scene.lights[j], x, sigma);
          acc += q;
          if (target < acc && q > 0) break;
        }
        if (j == light_count) continue;
        const vrc_light& l = scene.lights[j];
        double pdf = q / total;
        vrc_real3 wi;
        double r;
        vrc_dual f;
        bool infinite = l.type == VRC_LIGHT_DIRECTIONAL || l.type == VRC_LIGHT_CONSTANT,
             area_light = l.type == VRC_LIGHT_AREA;
        if (l.type == VRC_LIGHT_CONSTANT) {  // vrc_sample_uniform_sphere, pdf 1 / 4 pi
          const double c = 1 - 2 * u1, sn = std::sqrt(std::fmax(0.0, 1 - c * c)), phi = 2 * M_PI * u2;
          wi = vrc_real3{sn * std::cos(phi), sn * std::sin(phi), c};
          pdf /= 4 * M_PI;
          r = kInf;
          f = vrc_phase_term(omega, wi, 1.0, g, isotropic, 1, eye_distance);
        } else if (infinite) {
          wi = -from_cl(l.direction);
          r = kInf;
          f = vrc_phase_term(omega, wi, 1.0, g, isotropic, 1, eye_distance);
        } else {
          vrc_real3 y;
          vrc_dual profile;
          if (area_light) {
            vrc_real3 a = hs.e1(l.triangle), b = hs.e2(l.triangle);
            double su = std::sqrt(u1);
            y = hs.v0(l.triangle) + a * (1 - su) + b * (u2 * su);  // vrc_sample_triangle
            vrc_real3 nrm = cross(a, b);
            double area = 0.5 * length(nrm);
            pdf /= area;
            vrc_real3 v = y - x;
            r = std::fmax(length(v), hs.eps);
            wi = v / r;
            profile = vrc_area_cosine_term(nrm / (2 * area), wi, r);
          } else {
            y = from_cl(l.position);
            vrc_real3 v = y - x;
            r = std::fmax(length(v), hs.eps);
            wi = v / r;
            profile = vrc_emission_profile_term(l.type, from_cl(l.direction), wi, r, l.cutoff, l.beam,
                                                l.inv_transition);
          }
          if (profile.v <= 0) continue;
          f = vrc_dual_mul(vrc_dual_mul(vrc_phase_term(omega, wi, r, g, isotropic, 0, eye_distance), vrc_inv_r2_term(wi, r)), profile);
        }
        vrc_real3 tau, dtau[3];
        if (!hs.optical_depth(x, wi, r, infinite, area_light, medium, tau, dtau)) continue;
        vrc_real3 I = from_cl(l.intensity);
        double w = 1.0 / (pdf * n);
        vrc_real3 tr_I{std::exp(-tau.x) * I.x * w, std::exp(-tau.y) * I.y * w, std::exp(-tau.z) * I.z * w};
        val += tr_I * f.v;
        grad[0] += (f.g - dtau[0] * f.v) * tr_I.x;
        grad[1] += (f.g - dtau[1] * f.v) * tr_I.y;
        grad[2] += (f.g - dtau[2] * f.v) * tr_I.z;
        vrc_real3 gc[3] = {(f.g - dtau[0] * f.v) * tr_I.x, (f.g - dtau[1] * f.v) * tr_I.y,
                           (f.g - dtau[2] * f.v) * tr_I.z};
        grad_abs += length(gc[0] * lum[0] + gc[1] * lum[1] + gc[2] * lum[2]);
        const double tau_c[3] = {tau.x, tau.y, tau.z}, tr_c[3] = {tr_I.x, tr_I.y, tr_I.z};
        for (int c = 0; c < 3; ++c) {  // as in kernels/ss.cl
          vrc_sym3 Hc = vrc_sym3_axpy(f.H, 1, vrc_sym3_outer2(f.g, dtau[c], -1), 1);
          Hc = vrc_sym3_axpy(Hc, 1, vrc_sym3_outer(dtau[c], f.v), 1);
          if (!infinite) Hc = vrc_sym3_axpy(Hc, 1, vrc_sym3_projector(wi, -f.v * tau_c[c] / (r * r)), 1);
          hess = vrc_sym3_axpy(hess, 1, Hc, tr_c[c] * lum[c]);
        }
      }
    }
    value[3 * i] = val.x;
    value[3 * i + 1] = val.y;
    value[3 * i + 2] = val.z;
    if (metric) {
      double* m = metric + kMetricFloats * i;
      m[0] = grad_abs;
      m[1] = hess.xx;
      m[2] = hess.yy;
      m[3] = hess.zz;
      m[4] = hess.xy;
      m[5] = hess.xz;
      m[6] = hess.yz;
    }
    if (gradient)
      for (int c = 0; c < 3; ++c) {
        gradient[9 * i + 3 * c] = grad[c].x;
        gradient[9 * i + 3 * c + 1] = grad[c].y;
        gradient[9 * i + 3 * c + 2] = grad[c].z;
      }
  }
}

}  // namespace vrc
