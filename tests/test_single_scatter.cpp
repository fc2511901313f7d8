// Single scattering from lights at batches of points (kernels/ss.cl): closed forms, the FP64 host
// reference with the same samples, and behaviour at singular points.
#include <gtest/gtest.h>

#include <cmath>
#include "device/device.h"
#include "render/single_scatter.h"
#include "scene/device_scene.h"
#include "scene/scene.h"

using namespace vrc;

namespace {

std::shared_ptr<Device> ss_device() {
  static std::shared_ptr<Device> d = Device::create("");
  return d;
}

void add_medium(Scene& s, Mesh boundary, vec3 sigma_t, vec3 albedo, float g) {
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
    auto scene = std::make_shared<DeviceScene>(ss_device(), s);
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
      if (g == 0.0f)
        for (int k = 0; k < 3; ++k)
          EXPECT_NEAR(gr[9 * i + k], exact * (2 / r + sigma_t) * wi[k], 1e-4 * exact * (2 / r + sigma_t))
              << "point " << i << " axis " << k;
    }
  }
}
