// The path tracer on cases found by reliability probes, each against a closed form, an exact
// quadrature or an invariance: dense media at any scene extent (no offset may be a fraction of the
// scene's size), a closed box around a light inside fog (watertight triangles, no tmin that lets a
// shadow ray start past the box), a point light 1e-6 m above a floor, walks that cross boundaries
// hundreds of times.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>
#include <random>
#include "core/error.h"
#include "device/device.h"
#include "render/renderer.h"
#include "scene/device_scene.h"
#include "scene/scene.h"
#include "scene_builders.h"

using namespace vrc;
using namespace vrc::test;

namespace {

struct Render {
  std::vector<float> rgb;
  nlohmann::json stats;
};

Render render(const Scene& s, int spp, int max_scatter = -1, int max_depth = 1024, int seed = 0) {
  auto scene = std::make_shared<DeviceScene>(shared_device(), s);
  Renderer r(shared_device(), "pt");
  r.set_int("spp", spp);
  r.set_int("max_scatter", max_scatter);
  r.set_int("max_depth", max_depth);
  r.set_int("seed", seed);
  r.set_scene(scene);
  r.render();
  return {r.framebuffer(), nlohmann::json::parse(r.stats_json())};
}



// A tiny opaque box 60 m away: it only makes the scene's extent ~100 m (ray_epsilon ~1e-2 m).
void add_far_box(Scene& s) {
  add_surface(s, make_box(vec3(-60.0f), vec3(-59.9f)), vec3(0.5f), vec3(0));
}

double mean_of(const std::vector<float>& rgb) {
  double m = 0;
  for (float v : rgb) m += v;
  return m / rgb.size();
}

}  // namespace

// ---- watertight triangles ---------------------------------------------------------------------

namespace {

const char* kFirstHitKernel = R"CL(
VRC_KERNEL void vrc_test_first_hit(__constant const vrc_scene_info* info, __global const vrc_triangle* tris,
                                 __global const vrc_bvh_node* nodes, __global const float4* origins,
                                 __global const float4* targets, __global int* out_tri, int n) {
  int i = get_global_id(0);
  if (i >= n) return;
  vrc_scene s = vrc_scene_make(info, tris, nodes, 0, 0, 0, 0, 0);
  float3 o = origins[i].xyz;
  vrc_hit h = vrc_intersect(&s, o, normalize(targets[i].xyz - o), 0.0f, INFINITY);
  out_tri[i] = h.tri;
}
)CL";

// The triangle each ray o -> target first hits (-1: none), through vrc_intersect on the device.
std::vector<int> first_hits(const DeviceScene& scene, const std::vector<cl_float4>& origins,
                            const std::vector<cl_float4>& targets) {
  Device& d = *shared_device();
  std::string source = Device::expand_source("shared/types.h") + Device::expand_source("device/bvh.h") + kFirstHitKernel;
  cl_program program = d.program_from_source(source, "", "test_first_hit");
  cl_int err = CL_SUCCESS;
  cl_kernel k = clCreateKernel(program, "vrc_test_first_hit", &err);
  check_cl(err, "clCreateKernel(vrc_test_first_hit)");
  const vrc_scene_info& info = scene.info();
  Buffer info_buf(d, sizeof(info), CL_MEM_READ_ONLY);
  info_buf.write(d, &info, sizeof(info));
  Buffer o = Buffer::upload(d, origins), t = Buffer::upload(d, targets);
  cl_int n = cl_int(origins.size());
  Buffer out(d, origins.size() * sizeof(cl_int));
  int arg = 0;
  auto set = [&](size_t size, const void* value) { check_cl(clSetKernelArg(k, arg++, size, value), "clSetKernelArg"); };
  set(sizeof(cl_mem), info_buf.arg());
  set(sizeof(cl_mem), scene.triangles_buf.arg());
  set(sizeof(cl_mem), scene.bvh_buf.arg());
  set(sizeof(cl_mem), o.arg());
  set(sizeof(cl_mem), t.arg());
  set(sizeof(cl_mem), out.arg());
  set(sizeof(cl_int), &n);
  size_t local = d.local_size(k), global = Device::global_size(origins.size(), local);
  check_cl(clEnqueueNDRangeKernel(d.queue(), k, 1, nullptr, &global, &local, 0, nullptr, nullptr), "enqueue");
  check_cl(clFinish(d.queue()), "clFinish");
  std::vector<int> hits(origins.size());
  out.read(d, hits.data(), hits.size() * sizeof(cl_int));
  clReleaseKernel(k);
  return hits;
}

cl_float4 f4(float x, float y, float z) {
  cl_float4 r;
  r.s[0] = x;
  r.s[1] = y;
  r.s[2] = z;
  r.s[3] = 0;
  return r;
}

}  // namespace

TEST(PtHardCases, RaysThroughSharedEdgesAlwaysHit) {
  // Rays aimed at points on the edges of a box (its face diagonals, shared by a face's two
  // triangles, and the edges between faces) from all around it: every one must hit the box. The
  // Moller-Trumbore test let some through (each triangle rounded the shared edge its own way);
  // in fog this let a point light inside a closed box light the fog outside.
  Scene s;
  s.camera = single_ray_camera(vec3(0, 1, 4), vec3(0, 1, 0));
  const vec3 lo(-0.2f, 0.8f, -0.2f), hi(0.2f, 1.2f, 0.2f);
  add_surface(s, make_box(lo, hi), vec3(0.5f), vec3(0));
  DeviceScene scene(shared_device(), s);
  std::vector<vec3> corners;
  for (int i = 0; i < 8; ++i) corners.push_back(vec3(i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z));
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<cl_float4> origins, targets;
  const vec3 c = 0.5f * (lo + hi);
  for (int i = 0; i < 8; ++i)
    for (int j = i + 1; j < 8; ++j) {
      // Every pair of corners: the 12 edges, the 12 face diagonals and the 4 space diagonals (which
      // lie inside the box: their rays hit the box before reaching the target, as they must).
      for (int k = 0; k < 2000; ++k) {
        float a = u(rng);
        vec3 p = corners[i] + a * (corners[j] - corners[i]);
        // From 1-3 m away, along a line through p and a random point inside the box (so the ray
        // enters the box at p, never grazes it there).
        vec3 q = lo + vec3(0.05f + 0.9f * u(rng), 0.05f + 0.9f * u(rng), 0.05f + 0.9f * u(rng)) * (hi - lo);
        vec3 o = p + (1.0f + 2.0f * u(rng)) * normalize(p - q);
        origins.push_back(f4(o.x, o.y, o.z));
        targets.push_back(f4(p.x, p.y, p.z));
      }
    }
  // The configuration of the leak: rays toward the box's centre from points in the planes through
  // the centre and a face diagonal.
  for (int k = 0; k < 20000; ++k) {
    float x = 4 * u(rng) - 2, z = 4 * u(rng) - 2;
    vec3 o = k % 2 ? vec3(x, c.y + (x - c.x), z) : vec3(x, c.y - (z - c.z), z);
    if (length(o - c) < 0.5f) continue;
    origins.push_back(f4(o.x, o.y, o.z));
    targets.push_back(f4(c.x, c.y, c.z));
  }
  std::vector<int> hits = first_hits(scene, origins, targets);
  int misses = 0;
  for (int h : hits) misses += h < 0;
  EXPECT_EQ(misses, 0) << "of " << hits.size() << " rays through the box's edges";
}

// ---- a closed box around a point light ----------------------------------------------------------

TEST(PtHardCases, ClosedBoxAroundPointLightInFogIsBlack) {
  // An opaque box around a point light, in fog: no light can reach the camera. A scattering point
  // within ray_epsilon (1e-4 x the scene's extent) of the box started its shadow ray past the box
  // face (tmin = ray_epsilon) and saw the light: 32 lit pixels at 64x64 and 64 spp.
  Scene s;
  s.camera.origin = vec3(0, 1, 4);
  s.camera.target = vec3(0, 0, 0);
  s.camera.fov_degrees = 50;
  s.camera.width = s.camera.height = 32;
  add_surface(s, make_box(vec3(-0.2f, 0.8f, -0.2f), vec3(0.2f, 1.2f, 0.2f)), vec3(0.5f), vec3(0));
  add_medium(s, make_box(vec3(-2, 0, -2), vec3(2, 2, 2)), vec3(0.5f), vec3(0.9f), 0.0f);
  s.lights.push_back(point_light(vec3(0, 1, 0), vec3(10)));
  Render r = render(s, 64);
  int lit = 0;
  for (float v : r.rgb) lit += v != 0.0f;
  EXPECT_EQ(lit, 0);
  EXPECT_EQ(r.stats["invalid_samples"], 0);
}

// ---- dense media ------------------------------------------------------------------------------

namespace {

// A half-space of medium below y = 0 (a 6 m box, its top face at y = 0), a point light 2 m above,
// the single ray entering the top face at `target`, and a tiny box 60 m away.
Scene dense_half_space(float sigma_t, float albedo, bool far_box) {
  Scene s;
  s.camera = single_ray_camera(vec3(1.5f, 1.5f, 0.5f), vec3(0.3f, 0.0f, 0.2f));
  add_medium(s, make_box(vec3(-3, -3, -3), vec3(3, 0, 3)), vec3(sigma_t), vec3(albedo), 0.0f);
  s.lights.push_back(point_light(vec3(0, 2, 0), vec3(1)));
  if (far_box) add_far_box(s);
  return s;
}

}  // namespace

TEST(PtHardCases, DenseMediumSingleScatteringIsExactAtAnyExtent) {
  // Single scattering (max_scatter = 1) along a ray entering a half-space of medium, by quadrature:
  //   L = int_0^inf sigma_s / (4 pi) I / r(t)^2 exp(-sigma_t (t + s(t))) dt,
  // s(t) the path of the connection to the light inside the medium. It does not depend on the rest
  // of the scene: with a far box (extent ~100 m, ray_epsilon 1e-2 m) shadow rays from points within
  // ray_epsilon of the surface used to skip it and cross the whole medium (the image went black as
  // the mean free path fell below ray_epsilon).
  const dvec3 lp(0, 2, 0), c(1.5, 1.5, 0.5), target(0.3, 0.0, 0.2);
  const dvec3 d = normalize(target - c);
  const double albedo = 0.5, I = 1.0;
  for (double sigma : {1e2, 1e3, 1e4}) {
    auto f = [&](double t) {
      dvec3 x = target + t * d;
      dvec3 v = lp - x;
      double r = length(v), s = r * (-x.y) / (lp.y - x.y);
      return sigma * albedo / (4 * M_PI) * I / (r * r) * std::exp(-sigma * (t + s));
    };
    double exact = simpson(f, 0.0, 60.0 / sigma, 6000);
    for (bool far : {false, true}) {
      Render r = render(dense_half_space(float(sigma), float(albedo), far), 4096, 1);
      // Distance sampling alone is nearly proportional to the integrand here: ~0.2% at 4096 spp.
      for (int ch = 0; ch < 3; ++ch)
        EXPECT_NEAR(r.rgb[ch], exact, 0.01 * exact) << "sigma_t " << sigma << (far ? ", far box" : "");
    }
  }
}

namespace {

// Chandrasekhar's H-function of isotropic scattering with albedo a (Radiative Transfer, 1950,
// ch. V), by the iteration 1 / H(mu) = sqrt(1 - a) + a / 2 int_0^1 mu' H(mu') / (mu + mu') dmu' on
// 128 Gauss-Legendre nodes (H(1) = 2.9078 at a -> 1, as tabulated).
struct HFunction {
  double a;
  std::vector<double> mu, w, h;
  explicit HFunction(double albedo) : a(albedo) {
    const GaussLegendre rule(128);
    const int n = int(rule.x.size());
    for (int i = 0; i < n; ++i) {  // mapped from [-1, 1] to [0, 1]
      mu.push_back(0.5 * (rule.x[i] + 1));
      w.push_back(0.5 * rule.w[i]);
    }
    h.assign(n, 1.0);
    for (int it = 0; it < 100000; ++it) {
      double change = 0;
      std::vector<double> next(n);
      for (int i = 0; i < n; ++i) {
        next[i] = eval(mu[i]);
        change = std::max(change, std::fabs(next[i] - h[i]));
      }
      h = next;
      if (change < 1e-13) break;
    }
  }
  double eval(double m) const {
    double sum = 0;
    for (size_t j = 0; j < mu.size(); ++j) sum += w[j] * mu[j] * h[j] / (m + mu[j]);
    return 1.0 / (std::sqrt(1 - a) + 0.5 * a * sum);
  }
};

}  // namespace

TEST(PtHardCases, DenseHalfSpaceMatchesChandrasekhar) {
  // Sunlight (irradiance 1 across the beam, at mu0 = cos 30 deg) on a half-space of an isotropic
  // medium of albedo a: the radiance leaving it toward mu is exactly (Chandrasekhar)
  //   L = a / (4 pi) mu0 / (mu + mu0) H(mu) H(mu0),
  // all orders of scattering, for any sigma_t (the box is 300+ mean free paths deep and wide), with
  // or without a far box that only grows the scene's extent. The old tmin = ray_epsilon lost nearly
  // all of it at sigma_t = 1000 with the far box; the old roulette (survival capped at 0.95, weights
  // growing ~1.05 per event at a = 0.999) sampled the long walks almost never.
  const vec3 eye(-1.2f, 1.6f, 0.9f), target(0.1f, 0.0f, -0.1f);
  const vec3 travel = normalize(vec3(-0.5f, -0.8660254f, 0.0f));
  const double mu = -normalize(dvec3(target) - dvec3(eye)).y, mu0 = 0.8660254;
  struct Case { double albedo, sigma; bool far; int max_depth; };
  // a = 0.999 walks run to thousands of events: max_depth 1024 would cut ~0.5% here
  // (pt.paths_at_max_depth says how many), so that case lifts it.
  for (Case c : {Case{0.99, 100, false, 1024}, Case{0.99, 1000, true, 1024}, Case{0.999, 1000, true, 1 << 20}}) {
    Scene s;
    s.camera = single_ray_camera(eye, target);
    add_medium(s, make_box(vec3(-3, -3, -3), vec3(3, 0, 3)), vec3(float(c.sigma)), vec3(float(c.albedo)), 0.0f);
    s.lights.push_back(directional_light(travel, vec3(1)));
    if (c.far) add_far_box(s);
    HFunction H(c.albedo);
    const double exact = c.albedo / (4 * M_PI) * mu0 / (mu + mu0) * H.eval(mu) * H.eval(mu0);
    Render r = render(s, 1 << 16, -1, c.max_depth, 3);
    // ~0.3% standard error at 2^16 samples (0.2% at a = 0.99).
    for (int ch = 0; ch < 3; ++ch)
      EXPECT_NEAR(r.rgb[ch], exact, 0.015 * exact) << "albedo " << c.albedo << ", sigma_t " << c.sigma
                                                  << (c.far ? ", far box" : "");
    EXPECT_EQ(r.stats["invalid_samples"], 0);
    EXPECT_EQ(r.stats["pt"]["paths_ended_by_crossing_guard"], 0);
  }
}

TEST(PtHardCases, UnresolvableMeanFreePathIsRefusedNotRenderedBlack) {
  // At sigma_t = 1e30 a free-flight step (1e-30 m) does not move a float32 point at all: the image
  // was black, with a few hundred samples counted invalid. The scene is refused, naming the medium
  // and the largest sigma_t float32 resolves there (a mean free path of 64 ulps of its coordinates:
  // 4.4e4 for this box reaching 3 m). 1e4 renders (DenseMediumSingleScatteringIsExactAtAnyExtent).
  Scene s = dense_half_space(1e30f, 0.999f, false);
  s.media[0].name = "fog";
  try {
    DeviceScene scene(shared_device(), s);
    FAIL() << "sigma_t = 1e30 was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code, VRC_ERROR_INVALID_ARGUMENT);
    std::string m = e.what();
    EXPECT_NE(m.find("media[0] 'fog'"), std::string::npos) << m;
    EXPECT_NE(m.find("mean free path"), std::string::npos) << m;
  }
  EXPECT_NO_THROW(DeviceScene(shared_device(), dense_half_space(4e4f, 0.999f, false)));
}

// ---- a point light just above a floor ---------------------------------------------------------

namespace {

// A diffuse floor (albedo 0.5, y = 0, 4 x 4 m) and a point light of intensity 1 at height h above
// (1e-4, 0, -2e-4); the single ray looks straight down at lateral offset rho (+x) from the light's
// foot, from 1 cm above the floor. medium_sigma > 0: all of it inside a medium of that sigma_t.
// Near the origin float32 resolves ~1e-11 m, so the test sees the 1 / d^2 peak of width h itself,
// not the rounding of coordinates (at x ~ 0.3 m one ulp, 3e-8 m, already moves E by 4% at rho = h).
constexpr float kFloorAlbedo = 0.5f;
const vec3 kFoot(1e-4f, 0.0f, -2e-4f);
constexpr float kEyeHeight = 0.01f;

Scene light_above_floor(float h, float rho, float medium_sigma, float medium_albedo) {
  Scene s;
  vec3 eye = kFoot + vec3(rho, kEyeHeight, 0);
  s.camera = single_ray_camera(eye, vec3(eye.x, 0, eye.z), vec3(0, 0, -1));
  add_surface(s, make_rectangle(vec3(0), vec3(2, 0, 0), vec3(0, 0, -2)), vec3(kFloorAlbedo), vec3(0));
  s.lights.push_back(point_light(kFoot + vec3(0, h, 0), vec3(1)));
  if (medium_sigma > 0)
    add_medium(s, make_box(vec3(-1, -0.5f, -1), vec3(1, 0.5f, 1)), vec3(medium_sigma), vec3(medium_albedo), 0.0f);
  return s;
}

// Average over the single ray's footprint (the jittered pixel: a square of half-width
// kEyeHeight tan(fov / 2) on the floor) of f(lateral offset vector (dx, dz)).
double footprint_average(const std::function<double(double, double)>& f) {
  const double a = kEyeHeight * std::tan(0.5e-3 * M_PI / 180.0);
  const int n = 16;
  double sum = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) sum += f(a * (2 * (i + 0.5) / n - 1), a * (2 * (j + 0.5) / n - 1));
  return sum / (n * n);
}

}  // namespace

TEST(PtHardCases, PointLightJustAboveFloorLightsItExactly) {
  // Vacuum: the floor's radiance is albedo / pi * I h / d^3 (d the distance to the light). With the
  // light 1e-6 m above the floor, a surface point offset along its normal by ray_epsilon (~4e-4 m)
  // was above the light and received nothing; distances clamped at ray_epsilon would flatten the
  // 1 / d^2 peak.
  const double h = 1e-6, I = 1.0;
  for (double rho_set : {0.0, 1e-6, 3e-6, 1e-5, 1e-3}) {
    Scene s = light_above_floor(float(h), float(rho_set), 0, 0);
    // The offsets as stored in float32.
    double rho = double(s.camera.origin.x) - s.lights[0].position.x, hf = s.lights[0].position.y;
    Render r = render(s, 64);
    double exact = footprint_average([&](double dx, double dz) {
      double x = rho + dx, d2 = x * x + dz * dz + hf * hf;
      return kFloorAlbedo / M_PI * I * hf / (d2 * std::sqrt(d2));
    });
    for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(r.rgb[ch], exact, 0.01 * exact) << "rho " << rho;
  }
}

TEST(PtHardCases, PointLightJustAboveFloorInFogMatchesQuadrature) {
  // In fog, with one interaction (max_depth = 1): the floor's direct light attenuated on both legs,
  // plus single scattering along the 1 cm of the camera ray, which passes within rho of the light:
  //   L = T(D) albedo_f / pi I h exp(-sigma d) / d^3 + int_0^D exp(-sigma t) sigma_s / (4 pi) I exp(-sigma r) / r^2 dt,
  // by quadrature on a grid refined toward the light's height.
  const double I = 1.0, sigma = 2.0, albedo = 0.8;
  for (double rho_set : {2e-6, 1e-4}) {
    Scene s = light_above_floor(1e-6f, float(rho_set), float(sigma), float(albedo));
    double rho = double(s.camera.origin.x) - s.lights[0].position.x, h = s.lights[0].position.y;
    Render r = render(s, 1024, -1, 1);
    double exact = footprint_average([&](double dx, double dz) {
      double x = rho + dx, b2 = x * x + dz * dz;  // squared lateral distance to the light
      double d2 = b2 + h * h, d = std::sqrt(d2);
      double surface = std::exp(-sigma * kEyeHeight) * kFloorAlbedo / M_PI * I * h * std::exp(-sigma * d) / (d2 * d);
      auto f = [&](double y) {  // y: height of the camera-ray point (t = kEyeHeight - y)
        double r2 = b2 + (y - h) * (y - h), rr = std::sqrt(r2);
        return std::exp(-sigma * (kEyeHeight - y)) * sigma * albedo / (4 * M_PI) * I * std::exp(-sigma * rr) / r2;
      };
      double medium = simpson(f, 0.0, 1e-5, 4000) + simpson(f, 1e-5, 1e-3, 4000) + simpson(f, 1e-3, kEyeHeight, 400);
      return surface + medium;
    });
    for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(r.rgb[ch], exact, 0.01 * exact) << "rho " << rho;
  }
}

TEST(PtHardCases, FogOnAFloorDoesNotDependOnAGapOrTheExtent) {
  // A fog box resting on a floor (its bottom face coplanar with the floor: the surface must win the
  // tie) looks the same as one 1 mm above it, and neither changes when a tiny box 600 m away grows
  // ray_epsilon to 6 cm. Before: +29% with the 1 mm gap (the bounce offset ray_epsilon ~ 1 mm put
  // the ray's origin on the fog's bottom plane, which it then missed, crossing the fog as vacuum);
  // +1% at the coplanar contact with the far box (a fog face within ray_epsilon of the floor lost
  // the tie, so rays entering there bounced off the floor as if in vacuum).
  auto scene = [](float gap, bool far) {
    Scene s;
    s.camera.origin = vec3(0, 2.5f, 6);
    s.camera.target = vec3(0, 0.5f, 0);
    s.camera.fov_degrees = 45;
    s.camera.width = s.camera.height = 32;
    add_surface(s, make_rectangle(vec3(0), vec3(4, 0, 0), vec3(0, 0, -4)), vec3(0.7f), vec3(0));
    add_surface(s, make_sphere(vec3(0.1f, 1.0f, 0), 0.25f, 16), vec3(0.5f), vec3(0));
    add_medium(s, make_box(vec3(-1, gap, -1), vec3(1, 1.6f, 1)), vec3(0.4f), vec3(0.7f), 0.0f);
    s.lights.push_back(spot_light(vec3(0, 3, 0), vec3(0, -1, 0), vec3(40), 30, 20));
    if (far) add_surface(s, make_box(vec3(-600.0f), vec3(-599.9f)), vec3(0.5f), vec3(0));
    return s;
  };
  // The same seed everywhere: the four images differ by the geometry, not by their noise.
  const double ref = mean_of(render(scene(0, false), 64).rgb);
  for (float gap : {0.0f, 1e-3f})
    for (bool far : {false, true}) {
      double m = mean_of(render(scene(gap, far), 64).rgb);
      EXPECT_NEAR(m / ref, 1.0, 0.005) << "gap " << gap << (far ? ", far box" : "");
    }
}

// ---- walks that cross many boundaries ---------------------------------------------------------

TEST(PtHardCases, FurnaceWithManyBoundariesConservesRadiance) {
  // Inward emitters of radiance 1 around 100 thin slabs of a non-absorbing medium with vacuum gaps:
  // every camera ray must see exactly 1. A walk crosses hundreds of slab boundaries; the crossing
  // guard counted them over the whole path (4 x 64) and ended such walks, losing their light.
  Scene s;
  s.camera.origin = vec3(0.1f, -0.2f, 0.3f);
  s.camera.target = vec3(0.5f, 0.2f, -1.0f);
  s.camera.fov_degrees = 70;
  s.camera.width = s.camera.height = 4;
  add_furnace_walls(s);
  const int slabs = 100;
  for (int i = 0; i < slabs; ++i) {
    float y0 = -0.95f + 1.9f * i / slabs;
    add_medium(s, make_box(vec3(-0.95f, y0, -0.95f), vec3(0.95f, y0 + 0.9f * 1.9f / slabs, 0.95f)), vec3(6.0f),
               vec3(1.0f), 0.0f);
  }
  Render r = render(s, 64);
  EXPECT_NEAR(mean_of(r.rgb), 1.0, 0.02);
  EXPECT_EQ(r.stats["invalid_samples"], 0);
}
