#include "reference/radius_study.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include "core/error.h"
#include "cache/radius.h"
#include "device/device.h"
#include "reference/single_scatter_fp64.h"
#include "scene/device_scene.h"
#include "scene/scene.h"

namespace vrc {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kLum[3] = {0.2126, 0.7152, 0.0722};
// The medium box: far larger than the line, small enough that the scene's ray epsilon
// (1e-4 x extent = 0.01) stays below light_exclusion.
constexpr float kBoxHalf = 50.0f;

double nearest_light(const RadiusStudyConfig& c, double x) {
  double d = kInf;
  for (const RadiusStudyLight& l : c.lights) d = std::min(d, std::fabs(x - l.x));
  return d;
}

}  // namespace

double radius_study_exact(const RadiusStudyConfig& c, double x) {
  double L = 0;
  for (const RadiusStudyLight& l : c.lights) {
    double r = std::fabs(x - l.x);
    L += l.intensity * std::exp(-c.sigma_t * r) / (4 * M_PI * r * r);
  }
  return L;
}

double radius_study_exact_derivative(const RadiusStudyConfig& c, double x) {
  double dL = 0;
  for (const RadiusStudyLight& l : c.lights) {
    double r = std::fabs(x - l.x);
    double Lk = l.intensity * std::exp(-c.sigma_t * r) / (4 * M_PI * r * r);
    dL -= Lk * (c.sigma_t + 2 / r) * (x > l.x ? 1.0 : -1.0);  // dL_k/dr = -L_k (sigma_t + 2/r)
  }
  return dL;
}

double radius_study_error(const RadiusStudyConfig& c, const CacheRecord& record, double R) {
  const double x0 = record.position.x;
  if (!(R < nearest_light(c, x0))) return kInf;
  const int n = std::max(2, c.quadrature_intervals + (c.quadrature_intervals & 1));
  const double h = 2 * R / n;
  double num = 0, den = 0;
  for (int i = 0; i <= n; ++i) {
    double x = x0 - R + i * h;
    double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
    vec3 e = extrapolate(record, vec3(float(x), record.position.y, record.position.z));
    double ext = kLum[0] * e.x + kLum[1] * e.y + kLum[2] * e.z;  // channels are equal here
    double L = radius_study_exact(c, x);
    num += w * (ext - L) * (ext - L);
    den += w * L * L;
  }
  return den > 0 ? std::sqrt(num / den) : kInf;
}

double radius_study_optimal(const RadiusStudyConfig& c, const CacheRecord& record) {
  const double x0 = record.position.x, eps = c.eps;
  const double cap = c.x_max - c.x_min, d = nearest_light(c, x0);
  const double hi = std::min(cap, d);
  auto ok = [&](double R) { return radius_study_error(c, record, R) <= eps; };
  // Scan geometrically up to hi for the first R that fails, then bisect the crossing.
  const int steps = 40;
  const double r0 = 1e-3 * hi;
  double good = 0, bad = -1;
  for (int i = 0; i <= steps; ++i) {
    double R = i == steps ? hi : r0 * std::pow(hi / r0, double(i) / steps);
    if (!ok(R)) {
      bad = R;
      break;
    }
    good = R;
  }
  if (bad < 0) return hi;  // only reached at the cap (at a light the error is infinite)
  // (If even r0 fails, good = 0 and the bisection below finds the crossing in (0, r0).)
  for (int i = 0; i < 48 && bad - good > 1e-7 * bad; ++i) {
    double m = 0.5 * (good + bad);
    (ok(m) ? good : bad) = m;
  }
  return good;
}

RadiusStudy run_radius_study(const RadiusStudyConfig& c, std::shared_ptr<Device> device) {
  require(c.lights.size() >= 1 && c.positions >= 2 && c.x_max > c.x_min && c.sigma_t >= 0 && c.eps > 0,
          "radius study: bad configuration");
  RadiusStudy study;

  // Saddles: between adjacent lights dL/dx goes from - (just right of the left one) to +.
  std::vector<double> lx;
  for (const RadiusStudyLight& l : c.lights) lx.push_back(l.x);
  std::sort(lx.begin(), lx.end());
  for (size_t k = 0; k + 1 < lx.size(); ++k) {
    double a = lx[k] + 1e-9 * (lx[k + 1] - lx[k]), b = lx[k + 1] - 1e-9 * (lx[k + 1] - lx[k]);
    if (!(b > a)) continue;
    for (int i = 0; i < 200; ++i) {
      double m = 0.5 * (a + b);
      (radius_study_exact_derivative(c, m) > 0 ? b : a) = m;
    }
    study.saddles.push_back(double(float(0.5 * (a + b))));  // the record sits at a float position
  }

  std::vector<std::pair<double, bool>> xs;  // (x, is saddle)
  for (int i = 0; i < c.positions; ++i) {
    double x = double(float(c.x_min + (c.x_max - c.x_min) * i / (c.positions - 1)));
    if (nearest_light(c, x) >= c.light_exclusion) xs.push_back({x, false});
  }
  for (double lpos : lx)
    for (double d : c.near_light)
      for (double s : {-1.0, 1.0}) {
        double x = double(float(lpos + s * d));
        if (nearest_light(c, x) >= c.light_exclusion) xs.push_back({x, false});
      }
  for (double s : study.saddles) xs.push_back({s, true});
  std::sort(xs.begin(), xs.end(), [](auto& a, auto& b) { return a.first < b.first || (a.first == b.first && a.second); });
  xs.erase(std::unique(xs.begin(), xs.end(), [](auto& a, auto& b) { return a.first == b.first; }), xs.end());

  Scene s;
  Medium fog;
  fog.sigma_t = vec3(float(c.sigma_t));
  fog.albedo = vec3(1.0f);  // the cached in-scattered radiance carries no sigma_s
  fog.g = 0.0f;
  fog.boundary = 0;
  Mesh box = make_box(vec3(-kBoxHalf), vec3(kBoxHalf));
  box.medium = 0;
  s.meshes.push_back(box);
  s.media.push_back(fog);
  for (const RadiusStudyLight& l : c.lights) {
    Light light;
    light.type = LightType::Point;
    light.position = vec3(float(l.x), 0, 0);
    light.intensity = vec3(float(l.intensity));
    s.lights.push_back(light);
  }
  DeviceScene scene(device, s);

  const size_t n = xs.size();
  std::vector<float> points(3 * n, 0.0f), value(3 * n), gradient(9 * n), metric(kMetricFloats * n);
  for (size_t i = 0; i < n; ++i) points[3 * i] = float(xs[i].first);
  InScatterBatch batch;
  batch.points = points.data();
  batch.directions = nullptr;
  batch.count = n;
  batch.samples = c.samples;
  batch.seed = 0;
  if (c.fp64) {
    std::vector<double> v(3 * n), g(9 * n), m(kMetricFloats * n);
    single_scatter_fp64(scene, batch, v.data(), g.data(), m.data());
    std::copy(v.begin(), v.end(), value.begin());
    std::copy(g.begin(), g.end(), gradient.begin());
    std::copy(m.begin(), m.end(), metric.begin());
  } else {
    single_scatter_device(scene, batch, value.data(), gradient.data(), metric.data());
  }

  study.rows.resize(n);
  tbb::parallel_for(size_t(0), n, [&](size_t i) {
    RadiusStudyRow& row = study.rows[i];
    row.x = xs[i].first;
    row.saddle = xs[i].second;
    CacheRecord& r = row.record;
    r.position = vec3(points[3 * i], 0, 0);
    r.medium = 0;
    RadiusInput in;
    for (int ch = 0; ch < 3; ++ch) {
      r.value[ch] = value[3 * i + ch];
      r.gradient[ch] = vec3(gradient[9 * i + 3 * ch], gradient[9 * i + 3 * ch + 1], gradient[9 * i + 3 * ch + 2]);
      in.L += float(kLum[ch]) * r.value[ch];
      in.gradient += r.gradient[ch] * float(kLum[ch]);
    }
    const float* m = &metric[kMetricFloats * i];
    in.gradient_abs = m[0];
    std::copy(m + 1, m + 7, in.hessian);
    row.optimal = radius_study_optimal(c, r);
    row.metric1 = metric_radius(RadiusMetric::First, in, c.eps);
    row.metric2 = metric_radius(RadiusMetric::Second, in, c.eps);
  });
  return study;
}

}  // namespace vrc
