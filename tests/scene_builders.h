// Scene building blocks shared by the tests: one device for the whole test binary, surfaces,
// media and lights made in code.
#pragma once
#include <cmath>
#include <cstdlib>
#include <string>
#include <functional>
#include <memory>
#include <utility>
#include <vector>
#include "device/device.h"
#include "render/single_scatter.h"
#include "scene/scene.h"

namespace vrc::test {

// The spec ("P:D") of the first device of the OpenCL platform whose name contains `platform`
// (case-sensitive, "Intel" or "Portable Computing Language"), "" when there is none.
inline std::string device_of_platform(const std::string& platform) {
  for (const std::string& line : Device::list()) {  // "P:D <platform> / <device> (<type>)"
    const size_t space = line.find(' '), slash = line.find(" / ");
    if (space != std::string::npos && slash != std::string::npos &&
        line.substr(space + 1, slash - space - 1).find(platform) != std::string::npos)
      return line.substr(0, space);
  }
  return "";
}

// The device the tests run on, created once for the whole binary: the default one (PoCL here), or
// with $VRC_TEST_PLATFORM set the first device of that platform (the ctest label opencl-impls,
// tests/opencl_impls.sh; test_environment.cpp skips every test when it is not installed).
inline std::shared_ptr<Device> shared_device() {
  static std::shared_ptr<Device> d = [] {
    const char* platform = std::getenv("VRC_TEST_PLATFORM");
    if (!platform || !*platform) return Device::create("");
    const std::string spec = device_of_platform(platform);
    return Device::create(spec.empty() ? std::string("no-such-platform") : spec);
  }();
  return d;
}

// A diffuse (optionally emissive) surface with its own material.
inline void add_surface(Scene& s, Mesh m, vec3 albedo, vec3 emission) {
  s.materials.push_back({albedo, emission});
  m.material = int(s.materials.size()) - 1;
  s.meshes.push_back(std::move(m));
}

// A homogeneous medium bounded by the closed mesh `boundary`.
inline void add_medium(Scene& s, Mesh boundary, vec3 sigma_t, vec3 albedo, float g) {
  Medium m;
  m.sigma_t = sigma_t;
  m.albedo = albedo;
  m.g = g;
  m.boundary = int(s.meshes.size());
  boundary.medium = int(s.media.size());
  boundary.material = -1;
  s.meshes.push_back(std::move(boundary));
  s.media.push_back(m);
}

// A heterogeneous medium: `density` (scaled by sigma_t) bounded by the closed mesh `boundary`.
inline void add_grid_medium(Scene& s, std::shared_ptr<const DensityGrid> density, Mesh boundary, vec3 sigma_t,
                            vec3 albedo, float g) {
  add_medium(s, std::move(boundary), sigma_t, albedo, g);
  s.media.back().kind = MediumKind::Heterogeneous;
  s.media.back().density = std::move(density);
}

// A closed box [-1, 1]^3 of inward-facing emitters of radiance 1 (black: albedo 0), for furnace
// tests (the front of each rectangle, cross(u, v), points into the box).
inline void add_furnace_walls(Scene& s) {
  const float h = 1.0f;
  add_surface(s, make_rectangle(vec3(0, -h, 0), vec3(h, 0, 0), vec3(0, 0, -h)), vec3(0), vec3(1));
  add_surface(s, make_rectangle(vec3(0, h, 0), vec3(h, 0, 0), vec3(0, 0, h)), vec3(0), vec3(1));
  add_surface(s, make_rectangle(vec3(-h, 0, 0), vec3(0, h, 0), vec3(0, 0, h)), vec3(0), vec3(1));
  add_surface(s, make_rectangle(vec3(h, 0, 0), vec3(0, 0, h), vec3(0, h, 0)), vec3(0), vec3(1));
  add_surface(s, make_rectangle(vec3(0, 0, -h), vec3(h, 0, 0), vec3(0, h, 0)), vec3(0), vec3(1));
  add_surface(s, make_rectangle(vec3(0, 0, h), vec3(0, h, 0), vec3(h, 0, 0)), vec3(0), vec3(1));
}

// One triangle; its front (the emitting side when emissive) is along cross(b - a, c - a).
inline Mesh make_triangle(vec3 a, vec3 b, vec3 c) {
  Mesh m;
  m.name = "triangle";
  m.positions = {a, b, c};
  m.indices = {0, 1, 2};
  return m;
}

inline Light point_light(vec3 p, vec3 I) {
  Light l;
  l.type = LightType::Point;
  l.position = p;
  l.intensity = I;
  return l;
}

inline Light cosine_light(vec3 p, vec3 axis, vec3 I) {
  Light l = point_light(p, I);
  l.type = LightType::Cosine;
  l.direction = axis;
  return l;
}

inline Light spot_light(vec3 p, vec3 axis, vec3 I, float cutoff, float beam) {
  Light l = cosine_light(p, axis, I);
  l.type = LightType::Spot;
  l.cutoff_angle = cutoff;
  l.beam_width = beam;
  return l;
}

inline Light directional_light(vec3 d, vec3 E) {
  Light l;
  l.type = LightType::Directional;
  l.direction = d;
  l.intensity = E;
  return l;
}

// A batch of in-scattering queries at pts (3 floats each), along dirs when not null.
inline InScatterBatch make_batch(const std::vector<float>& pts, const std::vector<float>* dirs, int samples,
                                 uint32_t seed) {
  InScatterBatch b;
  b.points = pts.data();
  b.directions = dirs ? dirs->data() : nullptr;
  b.count = pts.size() / 3;
  b.samples = samples;
  b.seed = seed;
  return b;
}

// A camera that sees (almost) a single ray: 1x1 pixel, fov 1e-3 degrees.
inline Camera single_ray_camera(vec3 origin, vec3 target, vec3 up = vec3(0, 1, 0)) {
  Camera c;
  c.origin = origin;
  c.target = target;
  c.up = up;
  c.fov_degrees = 1e-3f;
  c.width = c.height = 1;
  return c;
}

// Composite Simpson on [a, b] with n (even) intervals, in double.
inline double simpson(const std::function<double(double)>& f, double a, double b, int n) {
  double h = (b - a) / n, sum = f(a) + f(b);
  for (int i = 1; i < n; ++i) sum += f(a + i * h) * (i % 2 ? 4.0 : 2.0);
  return sum * h / 3.0;
}

// Gauss-Legendre nodes and weights on [-1, 1] (Newton on P_n from Chebyshev guesses).
struct GaussLegendre {
  std::vector<double> x, w;
  explicit GaussLegendre(int n) {
    for (int i = 0; i < n; ++i) {
      double z = std::cos(M_PI * (i + 0.75) / (n + 0.5)), dp = 0;
      for (int it = 0; it < 100; ++it) {
        double p0 = 1, p1 = z;
        for (int k = 2; k <= n; ++k) {
          double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
          p0 = p1;
          p1 = p2;
        }
        dp = n * (z * p1 - p0) / (z * z - 1);
        double dz = p1 / dp;
        z -= dz;
        if (std::fabs(dz) < 1e-15) break;
      }
      x.push_back(z);
      w.push_back(2 / ((1 - z * z) * dp * dp));
    }
  }
  // Composite rule: `pieces` equal pieces of [a, b].
  double integrate(const std::function<double(double)>& f, double a, double b, int pieces) const {
    double sum = 0, h = (b - a) / pieces;
    for (int p = 0; p < pieces; ++p) {
      double lo = a + p * h;
      for (size_t i = 0; i < x.size(); ++i) sum += w[i] * f(lo + (x[i] + 1) * 0.5 * h) * 0.5 * h;
    }
    return sum;
  }
};

}  // namespace vrc::test
