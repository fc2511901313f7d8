// Heterogeneous (grid) media: loading and refusing grids, the device's density lookups against the
// host's, ratio and weighted delta tracking against the deterministic transmittance, the
// single-scattering gradient inside a grid against finite differences, and rc against the path
// tracer on a smoke scene.
#include <gtest/gtest.h>

#pragma GCC visibility push(default)
#include <openvdb/openvdb.h>
#pragma GCC visibility pop
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include "core/error.h"
#include "device/device.h"
#include "reference/image_metrics.h"
#include "render/renderer.h"
#include "render/single_scatter.h"
#include "scene/density_grid.h"
#include "scene/device_scene.h"
#include "scene_builders.h"
#include "vrc.h"
#include <nlohmann/json.hpp>

using namespace vrc;
using namespace vrc::test;
namespace fs = std::filesystem;

namespace {

fs::path temp_dir() {
  fs::path p = fs::temp_directory_path() / ("vrc_grid_test_" + std::to_string(::getpid()));
  fs::create_directories(p);
  return p;
}

// A smooth positive field on n^3 voxels with a bump in the middle.
// rough: plus a voxel-scale ripple (the trackers must follow it; a midpoint rule at half a voxel aliases it).
std::vector<float> bump(int n, float peak = 2.0f, bool rough = true) {
  std::vector<float> v(size_t(n) * n * n);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const float dx = (x + 0.5f) / n - 0.5f, dy = (y + 0.5f) / n - 0.45f, dz = (z + 0.5f) / n - 0.55f;
        v[size_t(x) + size_t(n) * (size_t(y) + size_t(n) * z)] =
            peak * std::exp(-(dx * dx + dy * dy + dz * dz) / 0.04f) +
            (rough ? 0.05f * float((x * 7 + y * 3 + z) % 5) / 5.0f : 0.02f);
      }
  return v;
}

VRCError code_of(const std::function<void()>& f, std::string* message = nullptr) {
  try {
    f();
  } catch (const Error& e) {
    if (message) *message = e.what();
    return e.code;
  }
  return VRC_ERROR_NONE;
}

// A grid medium filling its own box [-1, 1]^3 (the bump, 16^3 voxels) scaled by sigma_t.
void add_grid_medium(Scene& s, vec3 sigma_t, vec3 albedo, float g, int n = 16, bool rough = true) {
  std::vector<float> v = bump(n, 2.0f, rough);
  vrc::test::add_grid_medium(s, density_grid_from_dense(v.data(), n, n, n, vec3(-1.0f), 2.0f / n, {}, "bump"),
                             make_box(vec3(-1.0f), vec3(1.0f)), sigma_t, albedo, g);
}

}  // namespace

TEST(DensityGrid, ReadsBackWhatWasWrittenTrilinearBetweenVoxelCentres) {
  const int n = 12;
  std::vector<float> v = bump(n);
  const fs::path file = temp_dir() / "bump.vdb";
  write_dense_vdb(file.string(), "density", v.data(), n, n, n, vec3(-1.0f), 2.0f / n);
  auto g = load_density_grid(file.string(), "", {});
  auto at = [&](int x, int y, int z) { return v[size_t(x) + size_t(n) * (size_t(y) + size_t(n) * z)]; };
  auto centre = [&](float x, float y, float z) { return vec3(-1.0f) + vec3(x + 0.5f, y + 0.5f, z + 0.5f) * (2.0f / n); };
  EXPECT_NEAR(sample_density(*g, centre(3, 4, 5)), at(3, 4, 5), 1e-5f);
  EXPECT_NEAR(sample_density(*g, centre(3.5f, 4, 5)), 0.5f * (at(3, 4, 5) + at(4, 4, 5)), 1e-5f);
  const float tri = sample_density(*g, centre(3.25f, 4.5f, 5.75f));
  float expect = 0.0f;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = c >> 2;
    expect += (dx ? 0.25f : 0.75f) * 0.5f * (dz ? 0.75f : 0.25f) * at(3 + dx, 4 + dy, 5 + dz);
  }
  EXPECT_NEAR(tri, expect, 1e-5f);
  EXPECT_EQ(sample_density(*g, vec3(5.0f)), 0.0f);  // the background outside
  // Its default boundary is the box of the voxels' cells.
  EXPECT_NEAR(g->bound_lo.x, -0.5f, 1e-6f);
  EXPECT_NEAR(g->bound_hi.z, n - 0.5f, 1e-6f);
  // The placement applies after the grid's own transform.
  GridPlacement place;
  place.to_world = Transform::scaling(dvec3(2.0)).then(Transform::translation(dvec3(1, 0, 0)));
  auto moved = load_density_grid(file.string(), "density", place);
  EXPECT_NEAR(sample_density(*moved, centre(3, 4, 5) * 2.0f + vec3(1, 0, 0)), at(3, 4, 5), 1e-5f);
  // Every block majorant of every level bounds every sample in its block.
  ASSERT_GE(g->majorants.size(), 2u);
  for (const MajorantLevel& level : g->majorants)
    for (int k = 0; k < 2000; ++k) {
      const vec3 p = vec3(-1.0f) + vec3(float(k % 17), float((k / 17) % 13), float(k % 11)) * (2.0f / 16.0f);
      const float* A = g->world_to_index.data();
      const float q[3] = {A[0] * p.x + A[3], A[5] * p.y + A[7], A[10] * p.z + A[11]};
      int b[3];
      for (int a = 0; a < 3; ++a) b[a] = int(std::floor((q[a] - level.origin[a]) / float(level.block)));
      if (b[0] < 0 || b[1] < 0 || b[2] < 0 || b[0] >= level.dims[0] || b[1] >= level.dims[1] || b[2] >= level.dims[2])
        continue;
      const float m = level.max[size_t(b[0]) + size_t(level.dims[0]) * (size_t(b[1]) + size_t(level.dims[1]) * b[2])];
      EXPECT_LE(sample_density(*g, p), m + 1e-6f) << "block " << level.block;
    }
}

TEST(DensityGrid, BadGridsAreRefusedNamingTheFile) {
  openvdb::initialize();
  const fs::path dir = temp_dir();
  std::string msg;
  EXPECT_EQ(code_of([&] { load_density_grid((dir / "missing.vdb").string(), "", {}); }, &msg), VRC_ERROR_IO);
  EXPECT_NE(msg.find("missing.vdb"), std::string::npos) << msg;

  std::vector<float> v = bump(8);
  const fs::path ok = dir / "ok.vdb";
  write_dense_vdb(ok.string(), "density", v.data(), 8, 8, 8, vec3(0.0f), 0.1f);
  EXPECT_EQ(code_of([&] { load_density_grid(ok.string(), "temperature", {}); }, &msg), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(msg.find("temperature"), std::string::npos) << msg;

  // A vector grid.
  auto vec = openvdb::Vec3SGrid::create();
  vec->setName("velocity");
  vec->getAccessor().setValue(openvdb::Coord(1, 2, 3), openvdb::Vec3s(1, 0, 0));
  const fs::path vf = dir / "vec.vdb";
  openvdb::io::File(vf.string()).write({vec});
  EXPECT_EQ(code_of([&] { load_density_grid(vf.string(), "velocity", {}); }, &msg), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(msg.find("vec.vdb"), std::string::npos) << msg;
  EXPECT_EQ(code_of([&] { load_density_grid(vf.string(), "", {}); }, &msg), VRC_ERROR_INVALID_ARGUMENT);

  // NaN and negative values, an empty grid, a frustum transform.
  auto write_one = [&](const std::string& name, float value, bool frustum) {
    auto g = openvdb::FloatGrid::create(0.0f);
    g->setName("density");
    if (!std::isnan(value) || true) g->getAccessor().setValue(openvdb::Coord(0, 0, 0), value);
    if (value == 0.0f) g->clear();
    if (frustum)
      g->setTransform(openvdb::math::Transform::createFrustumTransform(
          openvdb::BBoxd(openvdb::Vec3d(0), openvdb::Vec3d(10)), 0.5, 1.0, 0.1));
    const fs::path p = dir / name;
    openvdb::io::File(p.string()).write({g});
    return p.string();
  };
  EXPECT_EQ(code_of([&] { load_density_grid(write_one("nan.vdb", NAN, false), "", {}); }, &msg),
            VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(msg.find("NaN"), std::string::npos) << msg;
  EXPECT_EQ(code_of([&] { load_density_grid(write_one("neg.vdb", -1.0f, false), "", {}); }, &msg),
            VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(msg.find("negative"), std::string::npos) << msg;
  EXPECT_EQ(code_of([&] { load_density_grid(write_one("empty.vdb", 0.0f, false), "", {}); }, &msg),
            VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(msg.find("no active voxels"), std::string::npos) << msg;
  EXPECT_EQ(code_of([&] { load_density_grid(write_one("frustum.vdb", 1.0f, true), "", {}); }, &msg),
            VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(msg.find("affine"), std::string::npos) << msg;

  // Dense arrays: NaN, negative, zero size.
  std::vector<float> bad = v;
  bad[17] = NAN;
  EXPECT_EQ(code_of([&] { density_grid_from_dense(bad.data(), 8, 8, 8, vec3(0.0f), 0.1f, {}, "array"); }),
            VRC_ERROR_INVALID_ARGUMENT);
  bad[17] = -0.5f;
  EXPECT_EQ(code_of([&] { density_grid_from_dense(bad.data(), 8, 8, 8, vec3(0.0f), 0.1f, {}, "array"); }),
            VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(code_of([&] { density_grid_from_dense(v.data(), 0, 8, 8, vec3(0.0f), 0.1f, {}, "array"); }),
            VRC_ERROR_INVALID_ARGUMENT);
  std::vector<float> zeros(512, 0.0f);
  EXPECT_EQ(code_of([&] { density_grid_from_dense(zeros.data(), 8, 8, 8, vec3(0.0f), 0.1f, {}, "array"); }),
            VRC_ERROR_INVALID_ARGUMENT);

  // Through the scene format: the message names the file.
  Scene s;
  const std::string json = R"({"media": [{"type": "heterogeneous", "density": {"file": "nope.vdb"}}]})";
  EXPECT_EQ(code_of([&] { load_scene_json(s, json, dir.string()); }, &msg), VRC_ERROR_IO);
  EXPECT_NE(msg.find("nope.vdb"), std::string::npos) << msg;
}

namespace {

const char* kGridKernel = R"CL(
VRC_KERNEL void vrc_test_grid(VRC_SCENE_PARAMS, __global const float4* o, __global const float4* d,
                            __global float4* out, int n, int trials) {
  int i = get_global_id(0);
  if (i >= n) return;
  vrc_scene s = vrc_scene_make(VRC_SCENE_ARGS);
  __global const vrc_medium* M = &media[0];
  vrc_grid_sampler gs = vrc_grid_sampler_make(&s, M);
  float3 x = o[i].xyz, dir = d[i].xyz;
  float t1 = d[i].w;
  float dens = vrc_grid_density(&gs, x, 0);
  float3 tau = vrc_grid_optical_depth(&s, M, x, dir, 0.0f, t1, 0.0f, 0);
  float3 ratio = (float3)(0.0f), flight = (float3)(0.0f);
  for (int k = 0; k < trials; ++k) {
    vrc_rng rng = vrc_rng_seed((vrc_ulong)i, (vrc_ulong)k, 77u);
    ratio += vrc_grid_transmittance(&s, M, x, dir, 0.0f, t1, &rng);
    vrc_free_flight f = vrc_sample_free_flight(&s, 0, x, dir, t1, &rng);
    if (!f.scatter) flight += f.tr / f.p_pass;
  }
  out[3 * i] = (float4)(dens, 0.0f, 0.0f, 0.0f);
  out[3 * i + 1] = (float4)(tau, 0.0f);
  out[3 * i + 2] = (float4)(ratio / (float)trials, vrc_mean3(flight / (float)trials));
}
)CL";

struct GridProbe {
  float density;
  vec3 tau, ratio;
};

std::vector<GridProbe> probe_grid(const DeviceScene& scene, const std::vector<cl_float4>& o,
                                  const std::vector<cl_float4>& d, int trials, std::vector<vec3>* flight) {
  Device& dev = *shared_device();
  const std::string source = Device::expand_source("shared/types.h") + Device::expand_source("device/medium.h") + kGridKernel;
  cl_program program = dev.program_from_source(source, "", "test_grid");
  cl_int err = CL_SUCCESS;
  cl_kernel k = clCreateKernel(program, "vrc_test_grid", &err);
  check_cl(err, "clCreateKernel(vrc_test_grid)");
  Buffer info(dev, sizeof(vrc_scene_info), CL_MEM_READ_ONLY);
  info.write(dev, &scene.info(), sizeof(vrc_scene_info));
  Buffer ob = Buffer::upload(dev, o), db = Buffer::upload(dev, d);
  Buffer out(dev, 3 * o.size() * sizeof(cl_float4));
  cl_int n = cl_int(o.size()), tr = trials;
  int arg = 0;
  auto set = [&](size_t size, const void* v) { check_cl(clSetKernelArg(k, arg++, size, v), "clSetKernelArg"); };
  const std::vector<const Buffer*> args = {&info, &scene.triangles_buf, &scene.bvh_buf, &scene.materials_buf,
                                           &scene.media_buf, &scene.lights_buf, &scene.grids_buf, &scene.light_nodes_buf,
                                           &ob, &db, &out};
  for (const Buffer* b : args)
    set(sizeof(cl_mem), b->arg());
  set(sizeof(cl_int), &n);
  set(sizeof(cl_int), &tr);
  size_t local = dev.local_size(k), global = Device::global_size(o.size(), local);
  check_cl(clEnqueueNDRangeKernel(dev.queue(), k, 1, nullptr, &global, &local, 0, nullptr, nullptr), "enqueue");
  check_cl(clFinish(dev.queue()), "clFinish");
  std::vector<cl_float4> raw(3 * o.size());
  out.read(dev, raw.data(), raw.size() * sizeof(cl_float4));
  clReleaseKernel(k);
  std::vector<GridProbe> p(o.size());
  if (flight) flight->resize(o.size());
  for (size_t i = 0; i < o.size(); ++i) {
    p[i].density = raw[3 * i].s[0];
    p[i].tau = vec3(raw[3 * i + 1].s[0], raw[3 * i + 1].s[1], raw[3 * i + 1].s[2]);
    p[i].ratio = vec3(raw[3 * i + 2].s[0], raw[3 * i + 2].s[1], raw[3 * i + 2].s[2]);
    if (flight) (*flight)[i] = vec3(raw[3 * i + 2].s[3]);
  }
  return p;
}

}  // namespace

TEST(GridMedium, DeviceLookupsAndTrackingAgreeWithTheHost) {
  for (vec3 sigma_t : {vec3(1.5f), vec3(0.8f, 1.5f, 2.5f)}) {
    Scene s;
    add_grid_medium(s, sigma_t, vec3(0.9f), 0.0f);
    auto scene = std::make_shared<DeviceScene>(shared_device(), s);
    const DensityGrid& g = *s.media[0].density;
    std::vector<cl_float4> o, d;
    std::vector<vec3> ho, hd;
    std::vector<float> hl;
    for (int k = 0; k < 24; ++k) {
      const vec3 x(-0.8f + 0.07f * k, -0.6f + 0.05f * float(k % 7), 0.3f - 0.04f * float(k % 5));
      const vec3 dir = normalize(vec3(0.6f - 0.05f * k, 0.3f, -0.5f + 0.03f * k));
      const float len = 0.4f + 0.05f * k;
      o.push_back({{x.x, x.y, x.z, 0}});
      d.push_back({{dir.x, dir.y, dir.z, len}});
      ho.push_back(x);
      hd.push_back(dir);
      hl.push_back(len);
    }
    std::vector<vec3> flight;
    const int trials = 4000;
    auto p = probe_grid(*scene, o, d, trials, &flight);
    for (size_t i = 0; i < p.size(); ++i) {
      EXPECT_NEAR(p[i].density, sample_density(g, ho[i]), 1e-4f) << i;
      // The host's fine midpoint rule (1/8 voxel) against the device's (1/2 voxel): smooth density.
      double D = 0.0;
      const int n = 4096;
      for (int j = 0; j < n; ++j) D += sample_density(g, ho[i] + hd[i] * ((j + 0.5f) * hl[i] / n)) * (hl[i] / n);
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(p[i].tau[c], sigma_t[c] * D, 5e-3 * sigma_t[c] * D + 1e-5) << i;
        // Ratio tracking and weighted delta tracking are unbiased: within 4 standard errors of
        // exp(-tau) (a transmittance estimate in [0, 1] has variance at most T (1 - T)).
        const double T = std::exp(-sigma_t[c] * D), se = std::sqrt(std::max(T * (1 - T), 1e-4) / trials);
        EXPECT_NEAR(p[i].ratio[c], T, 4 * se + 1e-3) << "ratio tracking, ray " << i << " channel " << c;
      }
      double mean_T = 0.0;
      for (int c = 0; c < 3; ++c) mean_T += std::exp(-sigma_t[c] * D) / 3.0;
      // Passing weight: the mean over the channels of tr / p_pass has expectation mean(T); its
      // weights reach 3 for chromatic media, so the bound is wider.
      EXPECT_NEAR(flight[i].x, mean_T, 12 * std::sqrt(std::max(mean_T, 1e-3) / trials) + 2e-3)
          << "delta tracking, ray " << i;
    }
  }
}

TEST(GridMedium, SingleScatteringGradientMatchesFiniteDifferencesInsideTheGrid) {
  // One point light outside the grid: every sample of a point is the same connection, so the
  // kernel's value is a smooth function of x whose central differences the gradient must match.
  // Both come from the midpoint rule at half a voxel along the connection; the trilinear density's
  // gradient steps at every voxel-centre plane, which that rule integrates to within a few percent
  // (measured 0.1-3.5 % here, the same for h from 0.005 to 0.1): hence 5 %.
  Scene s;
  add_grid_medium(s, vec3(1.2f, 1.6f, 2.0f), vec3(0.9f), 0.3f, 16, false);
  Light l;
  l.type = LightType::Point;
  l.position = vec3(1.8f, 1.5f, 0.4f);
  l.intensity = vec3(10.0f);
  s.lights.push_back(l);
  auto scene = std::make_shared<DeviceScene>(shared_device(), s);
  const float dir[3] = {0.0f, 0.0f, -1.0f};
  auto eval = [&](const vec3& x, float* v, float* g) {
    float p[3] = {x.x, x.y, x.z};
    InScatterBatch b;
    b.points = p;
    b.directions = dir;
    b.count = 1;
    b.samples = 1;
    single_scatter_device(*scene, b, v, g, nullptr);
  };
  for (const vec3& x0 : {vec3(-0.1f, -0.1f, 0.1f), vec3(0.3f, -0.4f, -0.2f), vec3(-0.5f, 0.2f, 0.4f)}) {
    float v[3], g[9];
    eval(x0, v, g);
    const float h = 0.02f;
    for (int a = 0; a < 3; ++a) {
      vec3 xp = x0, xm = x0;
      xp[a] += h;
      xm[a] -= h;
      float vp[3], vm[3], gp[9], gm[9];
      eval(xp, vp, gp);
      eval(xm, vm, gm);
      for (int c = 0; c < 3; ++c) {
        const float fd = (vp[c] - vm[c]) / (2 * h);
        EXPECT_NEAR(g[3 * c + a], fd, 0.05f * std::fabs(fd) + 0.01f * v[c]) << "axis " << a << " channel " << c;
      }
    }
  }
}

TEST(GridMedium, CacheAgreesWithThePathTracerOnSmoke) {
  // rc (every cache) against pt on the committed smoke scene, at 32^2: the means agree within 3 %.
  Scene s;
  load_scene_file(s, std::string(VRC_SOURCE_DIR) + "/tests/scenes/smoke_point.json");
  s.camera.width = s.camera.height = 32;
  auto scene = std::make_shared<DeviceScene>(shared_device(), s);
  auto render = [&](const char* integrator, int spp) {
    Renderer r(shared_device(), integrator);
    r.set_int("spp", spp);
    r.set_scene(scene);
    r.render();
    return r.framebuffer();
  };
  std::vector<float> pt = render("pt", 512), rc = render("rc", 2);
  double mp = 0, mr = 0;
  for (size_t i = 0; i < pt.size(); ++i) {
    ASSERT_TRUE(std::isfinite(rc[i]));
    mp += pt[i];
    mr += rc[i];
  }
  EXPECT_NEAR(mr / mp, 1.0, 0.03);
  EXPECT_LT(rel_mse(rc, pt), 0.01);
}

TEST(GridMedium, CApiTakesDenseArraysAndOpenVdbFilesAlike) {
  // The same density through vrcSceneAddGridMedium (array) and vrcSceneAddGridMediumFile (the
  // array written as a .vdb): identical in-scattering; bad arrays are refused and change nothing.
  const int n = 10;
  std::vector<float> v = bump(n);
  const fs::path file = temp_dir() / "capi.vdb";
  const float origin[3] = {-1, -1, -1}, voxel = 0.2f;
  write_dense_vdb(file.string(), "density", v.data(), n, n, n, vec3(-1.0f), voxel);
  const float sigma_t[3] = {2, 2.5f, 3}, albedo[3] = {0.9f, 0.9f, 0.9f}, pos[3] = {0.3f, 2.0f, 0.1f}, I[3] = {5, 5, 5};
  VRCDevice dev = vrcNewDevice(nullptr);
  ASSERT_NE(dev, nullptr);
  float result[2][3];
  for (int k = 0; k < 2; ++k) {
    VRCScene s = vrcNewScene(dev);
    if (k == 0) {
      std::vector<float> bad = v;
      bad[5] = -1.0f;
      EXPECT_EQ(vrcSceneAddGridMedium(s, bad.data(), n, n, n, origin, voxel, sigma_t, albedo, 0.2f, nullptr, 0, nullptr, 0),
                VRC_ERROR_INVALID_ARGUMENT);
      EXPECT_EQ(vrcSceneAddGridMedium(s, v.data(), n, n, 0, origin, voxel, sigma_t, albedo, 0.2f, nullptr, 0, nullptr, 0),
                VRC_ERROR_INVALID_ARGUMENT);
      ASSERT_EQ(vrcSceneAddGridMedium(s, v.data(), n, n, n, origin, voxel, sigma_t, albedo, 0.2f, nullptr, 0, nullptr, 0),
                VRC_ERROR_NONE);
    } else {
      EXPECT_EQ(vrcSceneAddGridMediumFile(s, (file.string() + ".missing").c_str(), nullptr, sigma_t, albedo, 0.2f,
                                          nullptr, 0, nullptr, 0),
                VRC_ERROR_IO);
      ASSERT_EQ(vrcSceneAddGridMediumFile(s, file.string().c_str(), "density", sigma_t, albedo, 0.2f, nullptr, 0,
                                          nullptr, 0),
                VRC_ERROR_NONE);
    }
    ASSERT_EQ(vrcSceneAddPointLight(s, pos, I), VRC_ERROR_NONE);
    ASSERT_EQ(vrcCommitScene(s), VRC_ERROR_NONE);
    const float x[3] = {0.1f, -0.2f, 0.3f}, d[3] = {0, 0, -1};
    float grad[9];
    ASSERT_EQ(vrcQueryInScattering(s, x, d, 1, 1u, 16, 7u, result[k], grad), VRC_ERROR_NONE);
    vrcReleaseScene(s);
  }
  vrcReleaseDevice(dev);
  EXPECT_GT(result[0][0], 0.0f);
  for (int c = 0; c < 3; ++c) EXPECT_EQ(result[0][c], result[1][c]) << c;
}

TEST(GridAnimation, FramesLoadTheirOwnGridsAndTheCameraMoves) {
  const fs::path dir = temp_dir() / "frames";
  fs::create_directories(dir);
  for (int f = 0; f < 3; ++f) {
    std::vector<float> v = bump(8, 1.0f + f);
    char name[32];
    std::snprintf(name, sizeof name, "smoke_%02d.vdb", f);
    write_dense_vdb((dir / name).string(), "density", v.data(), 8, 8, 8, vec3(-1.0f), 0.25f);
  }
  const std::string json = R"({
    "camera": {"origin": [0, 0, 5], "target": [0, 0, 0], "width": 8, "height": 8},
    "media": [{"type": "heterogeneous", "density": {"frames": "smoke_%02d.vdb"}, "sigma_t": 2}],
    "lights": [{"type": "point", "position": [0, 3, 0], "intensity": 5}],
    "animation": {"frames": 3, "camera": {"origin": [2, 0, 5]}}})";
  Scene s0, s2;
  load_scene_json(s0, json, dir.string(), 0);
  load_scene_json(s2, json, dir.string(), 2);
  EXPECT_EQ(s0.frame_count, 3);
  EXPECT_GT(s2.media[0].density->max_value, 2.5f * s0.media[0].density->max_value);  // peaks 1 and 3
  EXPECT_NEAR(s2.camera.origin.x, 2.0f, 1e-6f);
  EXPECT_NEAR(s0.camera.origin.x, 0.0f, 1e-6f);
  std::string msg;
  Scene bad;
  EXPECT_EQ(code_of([&] { load_scene_json(bad, json, dir.string(), 3); }, &msg), VRC_ERROR_INVALID_ARGUMENT);
  std::string four = json;
  four.replace(four.find("\"frames\": 3"), 11, "\"frames\": 4");
  EXPECT_EQ(code_of([&] { load_scene_json(bad, four, dir.string(), 3); }, &msg), VRC_ERROR_IO);
  EXPECT_NE(msg.find("smoke_03.vdb"), std::string::npos) << msg;
  std::string no_conversion = json;
  no_conversion.replace(no_conversion.find("smoke_%02d.vdb"), 14, "smoke.vdb");
  EXPECT_EQ(code_of([&] { load_scene_json(bad, no_conversion, dir.string(), 0); }, &msg), VRC_ERROR_INVALID_ARGUMENT);
}

TEST(GridAnimation, RcKeepsItsRecordsWhileOnlyTheCameraMoves) {
  // A fly-through of the static cloud: frame 1 reuses frame 0's records (the grid is loaded once),
  // and its image agrees with a fresh render of frame 1; a changed medium starts afresh.
  auto load = [](int f) {
    Scene s;
    load_scene_file(s, std::string(VRC_SOURCE_DIR) + "/tests/scenes/smoke_flythrough.json", f);
    s.camera.width = s.camera.height = 24;
    return s;
  };
  Scene f0 = load(0), f1 = load(1);
  EXPECT_EQ(f0.media[0].density.get(), f1.media[0].density.get());
  auto d0 = std::make_shared<DeviceScene>(shared_device(), f0), d1 = std::make_shared<DeviceScene>(shared_device(), f1);
  EXPECT_EQ(d0->content_hash(), d1->content_hash());
  auto reused = [](const Renderer& r) {
    return nlohmann::json::parse(r.stats_json())["cache"]["reused_records"].get<double>();
  };
  Renderer kept(shared_device(), "rc");
  kept.set_scene(d0);
  kept.render();
  EXPECT_EQ(reused(kept), 0.0);
  kept.set_scene(d1);
  kept.render();
  EXPECT_GT(reused(kept), 0.0);
  Renderer fresh(shared_device(), "rc");
  fresh.set_scene(d1);
  fresh.render();
  double a = 0, b = 0;
  for (size_t i = 0; i < fresh.framebuffer().size(); ++i) {
    a += kept.framebuffer()[i];
    b += fresh.framebuffer()[i];
  }
  EXPECT_NEAR(a / b, 1.0, 0.02);
  // The medium changes (denser): nothing is reused.
  Scene denser = f1;
  Medium m = denser.media[0];
  denser.media[0].sigma_t = m.sigma_t * 1.5f;
  kept.set_scene(std::make_shared<DeviceScene>(shared_device(), denser));
  kept.render();
  EXPECT_EQ(reused(kept), 0.0);
}

TEST(DensityGrid, ATinyVoxelSizeIsAnInvalidArgumentNamingIt) {
  // Was VRC_ERROR_UNKNOWN, "ArithmeticError: Non-zero scale values required" (OpenVDB's scale map).
  std::vector<float> v = bump(8);
  const float origin[3] = {0, 0, 0}, sigma_t[3] = {1, 1, 1}, albedo[3] = {0.8f, 0.8f, 0.8f};
  VRCDevice dev = vrcNewDevice(nullptr);
  ASSERT_NE(dev, nullptr);
  VRCScene s = vrcNewScene(dev);
  EXPECT_EQ(vrcSceneAddGridMedium(s, v.data(), 8, 8, 8, origin, 1e-12f, sigma_t, albedo, 0.0f, nullptr, 0, nullptr, 0),
            VRC_ERROR_INVALID_ARGUMENT);
  const char* message = nullptr;
  vrcGetError(dev, &message);
  ASSERT_NE(message, nullptr);
  EXPECT_NE(std::string(message).find("voxel size 1e-12 is below 1.5e-05"), std::string::npos) << message;
  // The smallest size allowed loads.
  EXPECT_EQ(vrcSceneAddGridMedium(s, v.data(), 8, 8, 8, origin, 1.5e-5f, sigma_t, albedo, 0.0f, nullptr, 0, nullptr, 0),
            VRC_ERROR_NONE);
  vrcReleaseScene(s);
  vrcReleaseDevice(dev);
}

TEST(DensityGrid, AnUnresolvableDensityNamesTheGridsMaximumWithAFixThatWorks) {
  // One voxel at 1e30 with sigma_t 4 said "lower sigma_t to at most 135300.12", which still failed.
  std::vector<float> v(8 * 8 * 8, 0.5f);
  v[100] = 1e30f;
  auto make = [&](float sigma, float clamp) {
    std::vector<float> d = v;
    for (float& x : d) x = std::min(x, clamp);
    Scene s;
    Medium m;
    m.kind = MediumKind::Heterogeneous;
    m.sigma_t = vec3(sigma);
    m.albedo = vec3(0.8f);
    m.density = density_grid_from_dense(d.data(), 8, 8, 8, vec3(-1.0f), 0.25f, {}, "spike");
    Mesh box = make_box(vec3(-1.0f), vec3(1.0f));
    m.boundary = 0;
    box.medium = 0;
    box.material = -1;
    s.meshes.push_back(std::move(box));
    s.media.push_back(m);
    return s;
  };
  std::string msg;
  EXPECT_EQ(code_of([&] { make(4.0f, 1e30f).validate(); }, &msg), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(msg.find("the grid's largest density 1e+30"), std::string::npos) << msg;
  // Both suggestions, taken at their word, validate.
  const size_t clamp_at = msg.find("clamp the grid's densities to at most "), sigma_at = msg.find("lower sigma_t to at most ");
  ASSERT_NE(clamp_at, std::string::npos) << msg;
  ASSERT_NE(sigma_at, std::string::npos) << msg;
  const float clamp = std::strtof(msg.c_str() + clamp_at + 38, nullptr), sigma = std::strtof(msg.c_str() + sigma_at + 25, nullptr);
  EXPECT_GT(clamp, 1000.0f) << msg;
  EXPECT_EQ(code_of([&] { make(4.0f, clamp * 0.999f).validate(); }), VRC_ERROR_NONE) << clamp;
  EXPECT_EQ(code_of([&] { make(sigma * 0.999f, 1e30f).validate(); }), VRC_ERROR_NONE) << sigma;
}

TEST(GridAnimation, FramePatternsAreBounded) {
  // %2147483647d took 10.7 s before failing; %99999d was accepted; a trailing lone % was dropped.
  const fs::path dir = temp_dir() / "patterns";
  fs::create_directories(dir);
  auto pattern_error = [&](const std::string& pattern, std::string* msg) {
    const std::string json = R"({"media": [{"type": "heterogeneous", "density": {"frames": ")" + pattern +
                             R"("}, "sigma_t": 2}], "animation": {"frames": 1}})";
    Scene s;
    const auto start = std::chrono::steady_clock::now();
    const VRCError code = code_of([&] { load_scene_json(s, json, dir.string(), 0); }, msg);
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 1.0) << pattern;
    return code;
  };
  std::string msg;
  for (const char* p : {"f%2147483647d.vdb", "f%99999d.vdb", "f%33d.vdb"}) {
    EXPECT_EQ(pattern_error(p, &msg), VRC_ERROR_INVALID_ARGUMENT) << p;
    EXPECT_NE(msg.find("width"), std::string::npos) << msg;
  }
  EXPECT_EQ(pattern_error("f%04d.vdb%", &msg), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(msg.find("lone '%'"), std::string::npos) << msg;
  EXPECT_EQ(pattern_error("f%04d%%.vdb", &msg), VRC_ERROR_IO);  // a valid pattern: the file is missing
  EXPECT_NE(msg.find("f0000%.vdb"), std::string::npos) << msg;
  EXPECT_EQ(pattern_error("f%032d.vdb", &msg), VRC_ERROR_IO);  // the widest allowed
}
