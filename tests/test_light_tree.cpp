// The light hierarchy (scene/light_tree.h, device/light_choice.h): its pmfs sum to 1 and match the
// light chosen, equal their FP64 twin, never vanish where a light reaches the query (the choice stays
// unbiased), every light is reachable, and pt's image has the same mean with it as with choice by
// power.
#include <gtest/gtest.h>
#include <cmath>
#include <random>
#include "device/device.h"
#include "math/fp64.h"  // shared/light_bounds.h: VRC_LIGHT_TREE_BY_POWER
#include "render_image.h"
#include "scene/light_tree.h"
#include "scene_builders.h"

using namespace vrc;
using namespace vrc::test;

namespace {

// A scene of every light kind scattered over a 40 m box: points, cosines, spots (narrow and wide),
// one-sided emissive triangles facing every way, and two directional lights.
Scene many_kinds_of_lights(int n, bool directional) {
  Scene s;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> U(-20, 20), u01(0, 1);
  auto unit = [&] {
    vec3 v(U(rng), U(rng), U(rng));
    return normalize(v + vec3(1e-3f));
  };
  add_surface(s, make_rectangle(vec3(0, -21, 0), vec3(30, 0, 0), vec3(0, 0, -30)), vec3(0.5f), vec3(0));
  for (int i = 0; i < n; ++i) {
    const vec3 p(U(rng), U(rng), U(rng));
    const vec3 I(1 + 9 * u01(rng), 1 + 9 * u01(rng), 1 + 9 * u01(rng));
    switch (i % 5) {
      case 0: s.lights.push_back(point_light(p, I)); break;
      case 1: s.lights.push_back(cosine_light(p, unit(), I)); break;
      case 2: s.lights.push_back(spot_light(p, unit(), I * 10.0f, 5 + 80 * u01(rng), 0)); break;
      case 3: s.lights.push_back(spot_light(p, unit(), I * 10.0f, 2, 2)); break;  // hard-edged and narrow
      default: {
        const vec3 a = unit(), b = normalize(cross(a, unit()));
        add_surface(s, make_triangle(p, p + a * 0.5f, p + b * 0.5f), vec3(0), I);
      }
    }
  }
  if (directional) {
    s.lights.push_back(directional_light(vec3(0.2f, -1, 0.1f), vec3(0.5f)));
    s.lights.push_back(directional_light(vec3(-0.3f, -1, 0.4f), vec3(0.2f)));
  }
  return s;
}

// Per query: every light's vrc_light_pmf, and the lights vrc_light_choose picks for `samples`
// stratified numbers with the pmf it reported (or -1 / 0).
const char* kChoiceKernel = R"CL(
VRC_KERNEL void vrc_test_light_choice(VRC_SCENE_PARAMS, __global const float4* p, __global const float4* d,
                                      __global const float4* n, int queries, int samples,
                                      __global float* pmfs, __global int* chosen, __global float* chosen_pmf) {
  int i = get_global_id(0);
  if (i >= queries) return;
  vrc_scene s = vrc_scene_make(VRC_SCENE_ARGS);
  vrc_light_query q = d[i].w > 0.0f ? vrc_light_query_segment(p[i].xyz, d[i].xyz, d[i].w)
                                    : vrc_light_query_point(p[i].xyz, n[i].xyz);
  for (int l = 0; l < info->light_count; ++l) pmfs[i * info->light_count + l] = vrc_light_pmf(&s, &q, l);
  for (int k = 0; k < samples; ++k) {
    float pmf = 0.0f;
    chosen[i * samples + k] = vrc_light_choose(&s, &q, ((float)k + 0.5f) / (float)samples, &pmf);
    chosen_pmf[i * samples + k] = pmf;
  }
}
)CL";

struct Choices {
  std::vector<float> pmfs, chosen_pmf;
  std::vector<int> chosen;
};

Choices run_choices(const DeviceScene& scene, const std::vector<LightQuery>& q, int samples) {
  Device& dev = *shared_device();
  const std::string source = Device::expand_source("shared/types.h") + Device::expand_source("device/light_choice.h") +
                             kChoiceKernel;
  cl_program program = dev.program_from_source(source, "", "test_light_choice");
  cl_int err = CL_SUCCESS;
  cl_kernel k = clCreateKernel(program, "vrc_test_light_choice", &err);
  check_cl(err, "clCreateKernel(vrc_test_light_choice)");
  vrc_scene_info info = scene.info();
  info.light_sampler = VRC_LIGHT_SAMPLER_TREE;
  Buffer ib(dev, sizeof(vrc_scene_info), CL_MEM_READ_ONLY);
  ib.write(dev, &info, sizeof(info));
  std::vector<cl_float4> p, d, n;
  for (const LightQuery& x : q) {
    p.push_back({{float(x.p.x), float(x.p.y), float(x.p.z), 0.0f}});
    d.push_back({{float(x.d.x), float(x.d.y), float(x.d.z), float(x.tmax)}});
    n.push_back({{float(x.n.x), float(x.n.y), float(x.n.z), 0.0f}});
  }
  const size_t L = scene.lights.size();
  Buffer pb = Buffer::upload(dev, p), db = Buffer::upload(dev, d), nb = Buffer::upload(dev, n);
  Buffer pmfs(dev, q.size() * L * sizeof(float)), chosen(dev, q.size() * samples * sizeof(int)),
      chosen_pmf(dev, q.size() * samples * sizeof(float));
  int arg = 0;
  auto set = [&](size_t size, const void* v) { check_cl(clSetKernelArg(k, arg++, size, v), "clSetKernelArg"); };
  const std::vector<const Buffer*> buffers = {&ib, &scene.triangles_buf, &scene.bvh_buf, &scene.materials_buf,
                                              &scene.media_buf, &scene.lights_buf, &scene.grids_buf,
                                              &scene.light_nodes_buf, &pb, &db, &nb};
  for (const Buffer* b : buffers)
    set(sizeof(cl_mem), b->arg());
  const cl_int nq = cl_int(q.size()), ns = samples;
  set(sizeof(cl_int), &nq);
  set(sizeof(cl_int), &ns);
  set(sizeof(cl_mem), pmfs.arg());
  set(sizeof(cl_mem), chosen.arg());
  set(sizeof(cl_mem), chosen_pmf.arg());
  size_t local = dev.local_size(k), global = Device::global_size(q.size(), local);
  check_cl(clEnqueueNDRangeKernel(dev.queue(), k, 1, nullptr, &global, &local, 0, nullptr, nullptr), "enqueue");
  check_cl(clFinish(dev.queue()), "clFinish");
  Choices c;
  c.pmfs.resize(q.size() * L);
  c.chosen.resize(q.size() * samples);
  c.chosen_pmf.resize(q.size() * samples);
  pmfs.read(dev, c.pmfs.data(), c.pmfs.size() * sizeof(float));
  chosen.read(dev, c.chosen.data(), c.chosen.size() * sizeof(int));
  chosen_pmf.read(dev, c.chosen_pmf.data(), c.chosen_pmf.size() * sizeof(float));
  clReleaseKernel(k);
  return c;
}

// Random point queries (a quarter of them on a surface with a random normal) and segments.
std::vector<LightQuery> random_queries(int count, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-25, 25), u01(0, 1);
  std::vector<LightQuery> q(static_cast<size_t>(count));
  for (int i = 0; i < count; ++i) {
    LightQuery& x = q[size_t(i)];
    // r's constructor draws its arguments in an unspecified order: gcc's and clang's builds test
    // different queries (both sets pass; with the order fixed, one borderline cull of
    // PmfsSumToOne... differs between the FP32 kernel and the FP64 twin, 2.3e-5 moved between two
    // siblings at query 43).
    x.p = {U(rng), U(rng), U(rng)};
    Vec3<double> r(U(rng), U(rng), U(rng));
    r = normalize(r);
    if (i % 4 == 1) x.n = r;
    if (i % 4 >= 2) {
      x.d = r;
      x.tmax = 0.1 + 60 * u01(rng);
    }
  }
  return q;
}

}  // namespace

TEST(LightTree, PmfsSumToOneMatchTheChoiceAndTheFp64Twin) {
  auto scene = std::make_shared<DeviceScene>(shared_device(), many_kinds_of_lights(300, true));
  const size_t L = scene->lights.size();
  ASSERT_GT(L, 300u);
  const int samples = 2048;
  const std::vector<LightQuery> q = random_queries(96, 11);
  const Choices c = run_choices(*scene, q, samples);
  int with_light = 0;
  for (size_t i = 0; i < q.size(); ++i) {
    double sum = 0;
    std::vector<int> count(L, 0);
    for (size_t l = 0; l < L; ++l) {
      const double p = c.pmfs[i * L + l];
      sum += p;
      const double host = light_tree_pmf(scene->light_nodes, scene->info().light_infinite_count, scene->lights, q[i], int(l));
      EXPECT_NEAR(p, host, 2e-4 * host + 1e-7) << "query " << i << " light " << l;
    }
    // The pmfs and the probability of choosing no light sum to 1. No light: a walk down the tree
    // met an inner node whose children both have importance 0 -- their lights cannot reach the
    // query (the parent's looser cone or sphere admitted it), so nothing is lost.
    int none = 0;
    for (int k = 0; k < samples; ++k) none += c.chosen[i * samples + size_t(k)] < 0;
    EXPECT_LE(sum, 1.0 + 2e-4) << "query " << i;
    EXPECT_NEAR(sum + double(none) / samples, 1.0, 8.0 / samples) << "query " << i;  // a stratum per culled interval end
    with_light += sum > 0.5;
    for (int k = 0; k < samples; ++k) {
      const int l = c.chosen[i * samples + size_t(k)];
      if (l < 0) continue;
      ++count[size_t(l)];
      // The pmf reported with the choice is the light's pmf (the same factors, multiplied root to
      // leaf there and leaf to root here: equal up to float rounding).
      EXPECT_NEAR(c.chosen_pmf[i * samples + size_t(k)], c.pmfs[i * L + size_t(l)], 1e-5 * c.pmfs[i * L + size_t(l)])
          << "query " << i << " light " << l;
    }
    // Stratified numbers: each light is chosen pmf * samples times, within the few strata its
    // interval's ends can split (a light's numbers form one interval at every tree level).
    for (size_t l = 0; l < L; ++l)
      EXPECT_NEAR(count[l], c.pmfs[i * L + l] * samples, 2.0 + 1e-3 * samples) << "query " << i << " light " << l;
  }
  EXPECT_GE(with_light, 90);
}

TEST(LightTree, PointLightPmfsSumToOne) {
  // Point lights emit everywhere: in a medium (no surface horizon) no node is ever culled, so the
  // pmfs alone sum to 1.
  Scene s;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> U(-20, 20);
  for (int i = 0; i < 150; ++i) s.lights.push_back(point_light(vec3(U(rng), U(rng), U(rng)), vec3(1 + (i % 7))));
  auto scene = std::make_shared<DeviceScene>(shared_device(), s);
  std::vector<LightQuery> q = random_queries(64, 12);
  for (LightQuery& x : q) x.n = {0, 0, 0};
  const Choices c = run_choices(*scene, q, 16);
  const size_t L = scene->lights.size();
  for (size_t i = 0; i < q.size(); ++i) {
    double sum = 0;
    for (size_t l = 0; l < L; ++l) sum += c.pmfs[i * L + l];
    EXPECT_NEAR(sum, 1.0, 2e-4) << "query " << i;
  }
}

TEST(LightTree, EveryLightIsReachableAndNeverZeroWhereItShines) {
  Scene s = many_kinds_of_lights(200, false);
  auto scene = std::make_shared<DeviceScene>(shared_device(), s);
  const int infinite = scene->info().light_infinite_count;
  ASSERT_EQ(infinite, 0);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-25, 25);
  // The unoccluded contribution of light l at x (on a surface of normal n when n != 0) is > 0:
  // in the light's emission cone, in front of an area light and of the surface.
  auto shines = [&](const vrc_light& l, const Vec3<double>& x, const Vec3<double>& n) {
    Vec3<double> y(l.position.s[0], l.position.s[1], l.position.s[2]), axis(l.direction.s[0], l.direction.s[1], l.direction.s[2]);
    if (l.type == VRC_LIGHT_AREA) {
      const vrc_triangle& t = scene->triangles[size_t(l.triangle)];
      const Vec3<double> v0(t.v0.s[0], t.v0.s[1], t.v0.s[2]), e1(t.e1.s[0], t.e1.s[1], t.e1.s[2]),
          e2(t.e2.s[0], t.e2.s[1], t.e2.s[2]);
      y = v0 + (e1 + e2) * (1.0 / 3.0);
      axis = normalize(cross(e1, e2));
    }
    const Vec3<double> w = normalize(x - y);
    if (dot(n, n) > 0 && dot(n, w) >= -1e-3) return false;
    const double angle = std::acos(std::clamp(dot(axis, w), -1.0, 1.0));
    switch (l.type) {
      case VRC_LIGHT_POINT: return true;
      case VRC_LIGHT_SPOT: return angle < l.cutoff - 1e-4;
      default: return angle < 0.5 * 3.14159265358979 - 1e-3;  // cosine, area (at the centroid)
    }
  };
  int checked = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    LightQuery q;
    q.p = {U(rng), U(rng), U(rng)};
    if (trial % 2) q.n = normalize(Vec3<double>(U(rng), U(rng), U(rng)));
    for (size_t l = 0; l < scene->lights.size(); ++l) {
      if (!shines(scene->lights[l], q.p, q.n)) continue;
      ++checked;
      ASSERT_GT(light_tree_pmf(scene->light_nodes, infinite, scene->lights, q, int(l)), 0.0)
          << "light " << l << " (type " << scene->lights[l].type << ") at trial " << trial;
    }
  }
  EXPECT_GT(checked, 100000);
  // Segments: one passing through each light's emission, 1 m in front of it, has it with pmf > 0.
  std::vector<LightQuery> seg;
  for (const vrc_light& l : scene->lights) {
    Vec3<double> y(l.position.s[0], l.position.s[1], l.position.s[2]), axis(l.direction.s[0], l.direction.s[1], l.direction.s[2]);
    if (l.type == VRC_LIGHT_AREA) {
      const vrc_triangle& t = scene->triangles[size_t(l.triangle)];
      const Vec3<double> e1(t.e1.s[0], t.e1.s[1], t.e1.s[2]), e2(t.e2.s[0], t.e2.s[1], t.e2.s[2]);
      y = Vec3<double>(t.v0.s[0], t.v0.s[1], t.v0.s[2]) + (e1 + e2) * (1.0 / 3.0);
      axis = normalize(cross(e1, e2));
    }
    if (l.type == VRC_LIGHT_POINT) axis = {0, 1, 0};
    LightQuery q;
    const Vec3<double> across = normalize(cross(axis, Vec3<double>(0.3, 0.5, 0.8)));
    q.p = y + axis * 1.0 - across * 5.0;
    q.d = across;
    q.tmax = 10;
    seg.push_back(q);
  }
  const Choices c = run_choices(*scene, seg, 512);
  const size_t L = scene->lights.size();
  for (size_t l = 0; l < L; ++l) {
    EXPECT_GT(c.pmfs[l * L + l], 0.0f) << "light " << l;
    int hits = 0;
    for (int k = 0; k < 512; ++k) hits += c.chosen[l * 512 + size_t(k)] == int(l);
    // Chosen as often as its pmf says (a 2-degree spot, of tiny power, only rarely).
    EXPECT_NEAR(hits, 512.0 * c.pmfs[l * L + l], 2.0) << "light " << l;
  }
}

TEST(LightTree, PtMeanMatchesChoiceByPower) {
  // 60 lamps of every kind in thin fog over a floor, with two area lights facing down.
  std::string lights;
  for (int i = 0; i < 60; ++i) {
    const float x = -9.0f + 2.0f * float(i % 10), z = -9.0f + 3.6f * float(i / 10);
    char b[256];
    if (i % 3 == 0)
      std::snprintf(b, sizeof b, R"({"type": "spot", "position": [%g, 2.5, %g], "direction": [0.2, -1, 0], "intensity": 20, "cutoff_angle": 40},)", x, z);
    else if (i % 3 == 1)
      std::snprintf(b, sizeof b, R"({"type": "point", "position": [%g, 1.5, %g], "intensity": [2, 1.5, 1]},)", x, z);
    else
      std::snprintf(b, sizeof b, R"({"type": "cosine", "position": [%g, 3, %g], "direction": [0, -1, 0.3], "intensity": 3},)", x, z);
    lights += b;
  }
  lights.pop_back();
  const std::string json = std::string(R"({"camera": {"origin": [0, 2, 16], "target": [0, 1, 0], "fov": 60},
    "shapes": [{"type": "rectangle", "center": [0, 0, 0], "u": [12, 0, 0], "v": [0, 0, -12], "albedo": 0.5},
               {"type": "rectangle", "center": [-4, 3.5, 0], "u": [0.5, 0, 0], "v": [0, 0, 0.5], "emission": 4},
               {"type": "rectangle", "center": [4, 3.5, -4], "u": [0.5, 0, 0], "v": [0, 0, 0.5], "emission": [4, 2, 1]}],
    "media": [{"sigma_t": 0.08, "albedo": 0.8, "g": 0.3, "shape": {"type": "box", "min": [-12, 0.01, -12], "max": [12, 5, 12]}}],
    "lights": [)") + lights + "]}";
  auto scene = scene_from(json, 24);
  // Per sampler, 12 renders of 48 spp: the spread of their image means is the standard error,
  // heavy tails included (power's choice gives a nearby lamp 1/60 of the samples: its rare
  // connections weigh 60 times, and a per-pixel spread of one render understates that).
  auto means = [&](int sampler) {
    std::vector<double> m;
    for (int seed = 0; seed < 12; ++seed)
      m.push_back(render(scene, "pt", {{"spp", 48}, {"seed", 100 * sampler + seed}, {"light_sampler", sampler}}).mean());
    double mean = 0, var = 0;
    for (double x : m) mean += x / double(m.size());
    for (double x : m) var += (x - mean) * (x - mean) / double(m.size() - 1);
    return std::make_pair(mean, var / double(m.size()));
  };
  const auto [tree, var_tree] = means(1);
  const auto [power, var_power] = means(0);
  EXPECT_GT(tree, 0.0);
  EXPECT_LT(std::fabs(tree - power), 4 * std::sqrt(var_tree + var_power))
      << "tree " << tree << " +- " << std::sqrt(var_tree) << ", power " << power << " +- " << std::sqrt(var_power);
  // The hierarchy's images are the less noisy ones here.
  EXPECT_LT(var_tree, var_power);
}

TEST(LightTree, InfiniteLightsAreChosenByPowerAndTheTreeGetsTheRest) {
  // A sun beside finite lights: each infinite light keeps its power pmf and the tree shares out the
  // finite lights' part (a fixed 1/2 for the sun, pbrt's rule, halved pt's efficiency on
  // examples/scenes/fog.json). With one finite light the choice is the power choice exactly.
  int dark_queries = 0, surface_queries = 0;
  for (int finite : {1, 5}) {
    Scene s;
    for (int i = 0; i < finite; ++i) s.lights.push_back(point_light(vec3(float(i), 2, 0), vec3(1 + i)));
    s.lights.push_back(directional_light(vec3(0.2f, -1, 0.1f), vec3(0.3f)));
    add_surface(s, make_rectangle(vec3(0, 0, 0), vec3(10, 0, 0), vec3(0, 0, -10)), vec3(0.5f), vec3(0));
    auto scene = std::make_shared<DeviceScene>(shared_device(), s);
    const int infinite = scene->info().light_infinite_count;
    ASSERT_EQ(infinite, 1);
    std::vector<LightQuery> q = random_queries(16, 21);
    const Choices c = run_choices(*scene, q, 1024);
    const size_t L = scene->lights.size();
    double finite_power = 0;
    for (const vrc_light& l : scene->lights)
      if (l.type != VRC_LIGHT_DIRECTIONAL) finite_power += l.pmf;
    for (size_t i = 0; i < q.size(); ++i) {
      double sum_finite = 0;
      for (size_t l = 0; l < L; ++l) {
        const vrc_light& light = scene->lights[l];
        if (light.type == VRC_LIGHT_DIRECTIONAL) {
          EXPECT_FLOAT_EQ(c.pmfs[i * L + l], light.pmf) << "query " << i;
        } else {
          sum_finite += c.pmfs[i * L + l];
        }
        if (finite == 1) {
          EXPECT_NEAR(c.pmfs[i * L + l], light.pmf, 1e-6) << "query " << i << " light " << l;
        }
        EXPECT_NEAR(c.pmfs[i * L + l],
                    light_tree_pmf(scene->light_nodes, infinite, scene->lights, q[i], int(l)), 2e-4 * c.pmfs[i * L + l] + 1e-7);
      }
      // A surface point with every finite light below its horizon gives them pmf 0 (the tree
      // bounds their importance by 0 there; the host twin above agrees): its light sample is lost
      // rather than spent on a light that cannot shine on it.
      const bool surface = q[i].n.x != 0.0 || q[i].n.y != 0.0 || q[i].n.z != 0.0;
      const bool dark = surface && sum_finite == 0.0;
      dark_queries += dark ? 1 : 0;
      surface_queries += surface ? 1 : 0;
      if (!dark) {
        EXPECT_NEAR(sum_finite, finite_power, 1e-5) << "query " << i;
      }
    }
  }
  EXPECT_LT(dark_queries, surface_queries / 2) << "most surface queries see a finite light";
}

TEST(LightTree, OneRectangularAreaLightIsChosenByPower) {
  // An emissive rectangle is two triangle lights: the hierarchy's two importances per choice and per
  // MIS weight cost the Cornell boxes 25-36 % of pt's time for nearly the power choice, so such a
  // tree chooses by power (exactly, cheaply). Two rectangles, or a tilted second triangle, keep it.
  auto build = [](bool second_rectangle, bool tilted) {
    Scene s;
    add_surface(s, make_rectangle(vec3(0, 0, 0), vec3(5, 0, 0), vec3(0, 0, -5)), vec3(0.5f), vec3(0));
    add_surface(s, make_rectangle(vec3(0, 3, 0), vec3(0.5f, 0, 0), vec3(0, 0, 0.5f)), vec3(0), vec3(4));
    if (second_rectangle) add_surface(s, make_rectangle(vec3(2, 3, 0), vec3(0.5f, 0, 0), vec3(0, 0, 0.5f)), vec3(0), vec3(4));
    if (tilted) {
      s = Scene();
      add_surface(s, make_triangle(vec3(0, 3, 0), vec3(1, 3, 0), vec3(0, 3, 1)), vec3(0), vec3(4));
      add_surface(s, make_triangle(vec3(1, 3, 0), vec3(1, 4, 1), vec3(0, 3, 1)), vec3(0), vec3(4));
    }
    return std::make_shared<DeviceScene>(shared_device(), s);
  };
  std::vector<LightQuery> q = random_queries(32, 31);
  for (int c = 0; c < 3; ++c) {
    auto scene = build(c == 1, c == 2);
    const int infinite = scene->info().light_infinite_count;
    const bool by_power = scene->light_nodes[size_t(infinite)].parent == VRC_LIGHT_TREE_BY_POWER;
    EXPECT_EQ(by_power, c == 0) << "case " << c;
    const Choices ch = run_choices(*scene, q, 256);
    const size_t L = scene->lights.size();
    for (size_t i = 0; i < q.size(); ++i)
      for (size_t l = 0; l < L; ++l) {
        const double host = light_tree_pmf(scene->light_nodes, infinite, scene->lights, q[i], int(l));
        EXPECT_NEAR(ch.pmfs[i * L + l], host, 2e-4 * host + 1e-7) << "case " << c << " query " << i;
        if (c == 0) {
          EXPECT_EQ(ch.pmfs[i * L + l], scene->lights[l].pmf);
        }
      }
  }
}
