// Regression tests of the defects a reliability probe found (issue 14): bad input is refused
// safely with one readable line, and inputs that rendered wrong without a word now render right or
// are refused. docs/robustness.md lists each case and its test.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <nlohmann/json.hpp>
#include "core/error.h"
#include "device/device.h"
#include "render/memory_budget.h"
#include "render/renderer.h"
#include "scene/checks.h"
#include "scene/device_scene.h"
#include "scene/scene.h"
#include "scene_builders.h"
#include "vrc.h"

using namespace vrc;
using namespace vrc::test;

namespace {

// The vrc::Error a call throws (code NONE and "" when it does not throw).
template <class F>
Error error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e;
  }
  return Error(VRC_ERROR_NONE, "");
}

std::string temp_dir() {
  static const std::string dir = [] {
    std::string d = (std::filesystem::temp_directory_path() / ("vrc-robustness-" + std::to_string(getpid()))).string();
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

std::string write_file(const std::string& name, const std::string& text) {
  const std::string path = temp_dir() + "/" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

const char* kTinyScene = R"({
  "camera": {"origin": [0, 1, 4], "target": [0, 0.5, 0], "fov": 40, "width": 16, "height": 16},
  "shapes": [{"type": "rectangle", "center": [0, 0, 0], "u": [2, 0, 0], "v": [0, 0, -2], "albedo": 0.6}],
  "media": [{"sigma_t": 0.5, "albedo": 0.9, "shape": {"type": "box", "min": [-1, 0, -1], "max": [1, 1.5, 1]}}]
})";

Scene tiny_scene_with_light(float intensity) {
  Scene s;
  load_scene_json(s, kTinyScene, ".");
  s.lights.push_back(point_light(vec3(0, 1.2f, 0), vec3(intensity)));
  return s;
}

std::vector<float> render(const Scene& s, const std::string& integrator, int spp, int seed = 1) {
  Renderer r(shared_device(), integrator);
  r.set_int("spp", spp);
  r.set_int("seed", seed);
  r.set_scene(std::make_shared<DeviceScene>(shared_device(), s));
  r.render();
  return r.framebuffer();
}

}  // namespace

// ---- special and oversized files ----------------------------------------------------------------

TEST(Robustness, SpecialFilesAreRefusedByTypeWithoutReading) {
  // A FIFO used to block forever on open; /dev/zero as an OBJ ran for 25 s to 4 GB and "out of
  // memory" without naming the file. Both are refused by their type, naming the file.
  const std::string fifo = temp_dir() + "/scene.fifo";
  ::unlink(fifo.c_str());
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  Scene s;
  Error e = error_of([&] { load_scene_file(s, fifo); });
  EXPECT_EQ(e.code, VRC_ERROR_IO);
  EXPECT_NE(std::string(e.what()).find("'" + fifo + "'"), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find("a FIFO, not a regular file"), std::string::npos) << e.what();

  e = error_of([&] { load_scene_json(s, R"({"shapes": [{"type": "obj", "file": "/dev/zero"}]})", "."); });
  EXPECT_EQ(e.code, VRC_ERROR_IO);
  EXPECT_NE(std::string(e.what()).find("OBJ file '/dev/zero'"), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find("a character device"), std::string::npos) << e.what();

  e = error_of([&] { load_scene_file(s, temp_dir()); });
  EXPECT_EQ(e.code, VRC_ERROR_IO);
  EXPECT_NE(std::string(e.what()).find("a directory"), std::string::npos) << e.what();
  EXPECT_TRUE(s.meshes.empty());
}

TEST(Robustness, FilesAboveTheSizeBoundAreRefusedBeforeReading) {
  const std::string path = write_file("seventeen.json", "{\"camera\": {}}   ");
  EXPECT_EQ(scene_detail::read_text_file(path, "scene file", 17).size(), 17u);
  const Error e = error_of([&] { scene_detail::read_text_file(path, "scene file", 16); });
  EXPECT_EQ(e.code, VRC_ERROR_IO);
  EXPECT_NE(std::string(e.what()).find("has 17 bytes, more than the 16 bytes a scene file may have"), std::string::npos)
      << e.what();
  // The bounds themselves: far above any real scene, far below what exhausts a machine.
  EXPECT_EQ(scene_detail::kMaxSceneFileBytes, size_t(256) << 20);
  EXPECT_EQ(scene_detail::kMaxObjFileBytes, size_t(2) << 30);
}

TEST(Robustness, ANulByteInASceneIsNamedWithItsPlace) {
  // nlohmann read it as the end of the input: "unexpected end of input".
  std::string text = "{\"camera\":\n {\"width\": 16,";
  text.push_back('\0');
  text += " \"height\": 16}}";
  Scene s;
  const Error e = error_of([&] { load_scene_json(s, text, "."); });
  EXPECT_EQ(e.code, VRC_ERROR_PARSE);
  EXPECT_NE(std::string(e.what()).find("line 2, column 15 (byte 26): a NUL byte"), std::string::npos) << e.what();
}

// ---- values that overflow float32 ---------------------------------------------------------------

TEST(Robustness, EmissionAboveTheBoundIsRefusedAtValidation) {
  // Intensity 1e38 was accepted: pt wrote a black image (891 of 1024 samples dropped) and exited 0.
  for (const char* light : {R"({"type": "point", "position": [0, 1, 0], "intensity": 1e38})",
                            R"({"type": "spot", "position": [0, 1, 0], "direction": [0, -1, 0], "intensity": [1, 1e21, 1]})",
                            R"({"type": "directional", "direction": [0, -1, 0], "irradiance": 1e30})"}) {
    Scene s;
    const Error e = error_of([&] { load_scene_json(s, std::string("{\"lights\": [") + light + "]}", "."); });
    EXPECT_EQ(e.code, VRC_ERROR_INVALID_ARGUMENT) << light;
    EXPECT_NE(std::string(e.what()).find("is above 1e+20"), std::string::npos) << e.what();
  }
  Scene s;
  const Error e = error_of([&] {
    load_scene_json(s, R"({"shapes": [{"type": "rectangle", "center": [0, 2, 0], "u": [1, 0, 0], "v": [0, 0, 1],
                                       "emission": 5e37}]})", ".");
  });
  EXPECT_EQ(e.code, VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(e.what()).find("emission = 5e+37 is above 1e+20"), std::string::npos) << e.what();
  // The same check guards scenes built through the C API (Scene::validate at commit).
  Scene built = tiny_scene_with_light(1.0f);
  built.lights[0].intensity = vec3(1e38f);
  EXPECT_EQ(error_of([&] { built.validate(); }).code, VRC_ERROR_INVALID_ARGUMENT);
  built.lights[0].intensity = vec3(scene_detail::kMaxEmission);
  EXPECT_EQ(error_of([&] { built.validate(); }).code, VRC_ERROR_NONE);
}

TEST(Robustness, TheBrightestAllowedLightRendersTheSameImageScaled) {
  // At the bound, pt's image is the dim one times the ratio (light transport is linear and the
  // same seed draws the same paths): nothing overflows on the way.
  const std::vector<float> dim = render(tiny_scene_with_light(1.0f), "pt", 4);
  const std::vector<float> bright = render(tiny_scene_with_light(scene_detail::kMaxEmission), "pt", 4);
  ASSERT_EQ(dim.size(), bright.size());
  double worst = 0, sum = 0;
  for (size_t i = 0; i < dim.size(); ++i) {
    ASSERT_TRUE(std::isfinite(bright[i]));
    sum += dim[i];
    worst = std::max(worst, std::fabs(double(bright[i]) / scene_detail::kMaxEmission - dim[i]));
  }
  ASSERT_GT(sum, 0.0);
  EXPECT_LT(worst, 1e-5 * sum / dim.size()) << "largest difference after scaling";
  // rc too: finite, and as bright in proportion (its absolute guards may move a record or two).
  const std::vector<float> rc_dim = render(tiny_scene_with_light(1.0f), "rc", 2);
  const std::vector<float> rc_bright = render(tiny_scene_with_light(scene_detail::kMaxEmission), "rc", 2);
  double a = 0, b = 0;
  for (size_t i = 0; i < rc_dim.size(); ++i) {
    ASSERT_TRUE(std::isfinite(rc_bright[i]));
    a += rc_dim[i];
    b += rc_bright[i] / scene_detail::kMaxEmission;
  }
  EXPECT_NEAR(b / a, 1.0, 0.01);
}

TEST(Robustness, ANonFiniteSampleOrPixelFailsTheRenderNamingIt) {
  RenderStats stats;
  stats.samples = 1024;
  std::vector<float> rgb(3 * 4, 0.5f);
  EXPECT_EQ(error_of([&] { require_finite_render("pt", rgb, 2, stats); }).code, VRC_ERROR_NONE);
  stats.invalid_samples = 891;
  Error e = error_of([&] { require_finite_render("pt", rgb, 2, stats); });
  EXPECT_EQ(e.code, VRC_ERROR_INVALID_OPERATION);
  EXPECT_NE(std::string(e.what()).find("pt: 891 of 1024 samples were not finite"), std::string::npos) << e.what();
  stats.invalid_samples = 0;
  rgb[3 * 3 + 1] = std::numeric_limits<float>::infinity();
  e = error_of([&] { require_finite_render("rc", rgb, 2, stats); });
  EXPECT_EQ(e.code, VRC_ERROR_INVALID_OPERATION);
  EXPECT_NE(std::string(e.what()).find("rc: pixel (1, 1) is not finite"), std::string::npos) << e.what();
}

// ---- narrow spot lights -----------------------------------------------------------------------

namespace {

// A spot 1 m above a grey floor, straight down, seen from its own position with a field of view of
// 4 x the cutoff: the lit disc is the same share of the image at every cutoff.
Scene spot_over_floor(float cutoff_degrees) {
  Scene s;
  s.camera.origin = vec3(0, 1, 0);
  s.camera.target = vec3(0, 0, 0);
  s.camera.up = vec3(0, 0, -1);
  s.camera.fov_degrees = 4 * cutoff_degrees;
  s.camera.width = s.camera.height = 32;
  add_surface(s, make_rectangle(vec3(0), vec3(10, 0, 0), vec3(0, 0, -10)), vec3(0.5f), vec3(0));
  s.lights.push_back(spot_light(vec3(0, 1, 0), vec3(0, -1, 0), vec3(1), cutoff_degrees, 0.75f * cutoff_degrees));
  return s;
}

}  // namespace

TEST(Robustness, NarrowSpotConesStayLit) {
  // The cone was compared by cosine in float32: 82 lit pixels at 1 deg, 16 at 0.015, none at or
  // below 0.0125 deg. Compared as an angle, every cutoff lights the same disc, as bright.
  const double centre = 0.5 / M_PI;  // albedo / pi * I / h^2, straight below the spot
  int lit_at_one_degree = 0;
  for (float cutoff : {1.0f, 0.1f, 0.0125f, 0.005f}) {
    const std::vector<float> rgb = render(spot_over_floor(cutoff), "pt", 4);
    int lit = 0;
    for (size_t i = 0; i < rgb.size(); i += 3) lit += rgb[i] > 0.0f;
    if (cutoff == 1.0f) lit_at_one_degree = lit;
    EXPECT_GT(lit, 0) << "cutoff " << cutoff;
    EXPECT_NEAR(double(lit) / lit_at_one_degree, 1.0, 0.1) << "cutoff " << cutoff;
    const size_t mid = 3 * (16 * 32 + 16);
    EXPECT_NEAR(rgb[mid] / centre, 1.0, 0.02) << "cutoff " << cutoff;
  }
  EXPECT_GT(lit_at_one_degree, 100);  // a disc of radius 8 pixels: ~200 pixels with the fall-off
}

// ---- media that overlap partially ----------------------------------------------------------------

namespace {

Error media_error(const Mesh& a, const Mesh& b) {
  Scene s;
  s.camera.origin = vec3(0, 1, 8);
  add_medium(s, a, vec3(1), vec3(0.5f), 0.0f);
  add_medium(s, b, vec3(1), vec3(0.5f), 0.0f);
  return error_of([&] { s.validate(); });
}

}  // namespace

TEST(Robustness, MediaThatOverlapPartiallyAreRefused) {
  // docs/scene-format.md forbids it; it rendered (pt 1.057, rc 1.152 of Mitsuba).
  const Error e = media_error(make_box(vec3(-1, 0, -1), vec3(1, 1, 1)), make_box(vec3(0, 0.5f, 0), vec3(2, 2, 2)));
  EXPECT_EQ(e.code, VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(e.what()).find("media[0] and media[1] overlap partially"), std::string::npos) << e.what();
  // Two long boxes crossing like a plus sign: no vertex of one inside the other, but their faces cross.
  EXPECT_EQ(media_error(make_box(vec3(-2, 0, -0.5f), vec3(2, 1, 0.5f)), make_box(vec3(-0.5f, 0.2f, -2), vec3(0.5f, 0.8f, 2))).code,
            VRC_ERROR_INVALID_ARGUMENT);
  // Boxes that share side planes and overlap in a slab (every crossing degenerate).
  EXPECT_EQ(media_error(make_box(vec3(0), vec3(1)), make_box(vec3(0, 0, 0.5f), vec3(1, 1, 1.5f))).code,
            VRC_ERROR_INVALID_ARGUMENT);
  // A sphere poking out of a box.
  EXPECT_EQ(media_error(make_box(vec3(-1), vec3(1)), make_sphere(vec3(1, 0, 0), 0.5f, 24)).code,
            VRC_ERROR_INVALID_ARGUMENT);
  // Allowed: nested (also sharing the floor plane), apart, touching from outside.
  EXPECT_EQ(media_error(make_box(vec3(-2, 0, -2), vec3(2, 2, 2)), make_box(vec3(-1, 0, -1), vec3(1, 1, 1))).code,
            VRC_ERROR_NONE);
  EXPECT_EQ(media_error(make_box(vec3(-2), vec3(2)), make_sphere(vec3(0), 1.0f, 24)).code, VRC_ERROR_NONE);
  EXPECT_EQ(media_error(make_box(vec3(0), vec3(1)), make_box(vec3(2, 0, 0), vec3(3, 1, 1))).code, VRC_ERROR_NONE);
  EXPECT_EQ(media_error(make_box(vec3(0), vec3(1)), make_box(vec3(1, 0, 0), vec3(2, 1, 1))).code, VRC_ERROR_NONE);
}

TEST(Robustness, MediaThatOverlapAtACornerAreRefused) {
  // Accepted before (either order): no centroid of one box lies inside the other, and each edge meets
  // the other box's faces on their diagonals, which the strict crossing test does not count. The
  // first pair is a grid medium's default boundary ([-0.031, 0.969]^3) beside a homogeneous box.
  const std::pair<Mesh, Mesh> pairs[] = {{make_box(vec3(-0.031f), vec3(0.969f)), make_box(vec3(0.5f), vec3(1.5f))},
                                         {make_box(vec3(0), vec3(1)), make_box(vec3(0.5f), vec3(1.5f))},
                                         {make_box(vec3(0), vec3(1)), make_box(vec3(0.9f, 0.9f, -0.5f), vec3(2, 2, 0.1f))}};
  for (const auto& [a, b] : pairs) {
    for (int order = 0; order < 2; ++order) {
      const Error e = order == 0 ? media_error(a, b) : media_error(b, a);
      EXPECT_EQ(e.code, VRC_ERROR_INVALID_ARGUMENT) << e.what();
      EXPECT_NE(std::string(e.what()).find("overlap partially"), std::string::npos) << e.what();
    }
  }
  // Touching at a corner or an edge only is still allowed.
  EXPECT_EQ(media_error(make_box(vec3(0), vec3(1)), make_box(vec3(1), vec3(2))).code, VRC_ERROR_NONE);
  EXPECT_EQ(media_error(make_box(vec3(0), vec3(1)), make_box(vec3(1, 1, 0), vec3(2, 2, 1))).code, VRC_ERROR_NONE);
}

// ---- resources ----------------------------------------------------------------------------------

TEST(Robustness, RendersThatCannotFitAreRefusedBeforeAllocating) {
  // An empty 16384^2 scene took 67 s and 11.6 GB with pt.
  Scene s;
  s.camera.width = s.camera.height = 16384;
  auto scene = std::make_shared<DeviceScene>(shared_device(), s);
  for (const char* integrator : {"pt", "rc"}) {
    Renderer r(shared_device(), integrator);
    r.set_scene(scene);
    const auto start = std::chrono::steady_clock::now();
    const Error e = error_of([&] { r.render(); });
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (e.code == VRC_ERROR_NONE) {
      // A machine with the memory for it renders it; then the estimate says why.
      const MemoryEstimate m = estimate_render_memory(integrator, 16384, 16384, {{"spp", 1}, {"march_points", 8}});
      GTEST_SKIP() << "this machine has room for " << m.host_bytes / 1e9 << " GB";
    }
    EXPECT_EQ(e.code, VRC_ERROR_OUT_OF_MEMORY) << e.what();
    EXPECT_NE(std::string(e.what()).find(std::string(integrator) + ": a 16384x16384 render needs"), std::string::npos)
        << e.what();
    EXPECT_LT(seconds, 1.0) << "refused before any work";
  }
  // The estimate grows with what the render keeps per pixel.
  const MemoryEstimate pt = estimate_render_memory("pt", 100, 100, {{"spp", 16}});
  const MemoryEstimate rc = estimate_render_memory("rc", 100, 100, {{"spp", 2}, {"march_points", 8}});
  EXPECT_DOUBLE_EQ(pt.device_bytes, 100 * 100 * 16.0);
  EXPECT_GT(rc.host_bytes, pt.host_bytes + 100 * 100 * 16 * 48.0);
}

// ---- messages -----------------------------------------------------------------------------------

TEST(Robustness, OutsideTextInAMessageIsEscapedAndShortened) {
  // An option name with a newline gave a two-line message, a 20 k name a 20 KB one.
  VRCDevice device = vrcNewDevice("cpu");
  ASSERT_NE(device, nullptr);
  VRCRenderer renderer = vrcNewRenderer(device, "pt");
  ASSERT_NE(renderer, nullptr);
  const char* message = nullptr;
  EXPECT_EQ(vrcSetRenderer1i(renderer, "a\nb\x01", 1), VRC_ERROR_INVALID_ARGUMENT);
  ASSERT_EQ(vrcGetError(device, &message), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(std::string(message).find('\n'), std::string::npos) << message;
  EXPECT_NE(std::string(message).find("'a\\nb\\x01'"), std::string::npos) << message;
  const std::string long_name(20000, 'x');
  EXPECT_EQ(vrcSetRenderer1f(renderer, long_name.c_str(), 1.0f), VRC_ERROR_INVALID_ARGUMENT);
  ASSERT_EQ(vrcGetError(device, &message), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_LT(std::string(message).size(), 1024u);
  EXPECT_NE(std::string(message).find("xxx...'"), std::string::npos);
  EXPECT_EQ(vrcGetDeviceString(device, "na\tme"), nullptr);
  ASSERT_EQ(vrcGetError(device, &message), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(message).find("'na\\tme'"), std::string::npos) << message;
  vrcReleaseRenderer(renderer);
  vrcReleaseDevice(device);
}

// ---- a point light on a surface ---------------------------------------------------------------

namespace {

// Fog in [-1, 1]^3 seen edge-on along a black plane y = 0 through a point light at its centre.
Scene light_in_plane(bool with_plane) {
  Scene s;
  s.camera.origin = vec3(0, 0, 4);
  s.camera.target = vec3(0, 0, 0);
  s.camera.fov_degrees = 40;
  s.camera.width = s.camera.height = 16;
  add_medium(s, make_box(vec3(-1), vec3(1)), vec3(0.5f), vec3(0.9f), 0.0f);
  if (with_plane) add_surface(s, make_rectangle(vec3(0), vec3(1.5f, 0, 0), vec3(0, 0, -1.5f)), vec3(0), vec3(0));
  s.lights.push_back(point_light(vec3(0), vec3(5)));
  return s;
}

}  // namespace

TEST(Robustness, APointLightOnASurfaceLightsBothSidesFully) {
  // Defined meaning (docs/robustness.md): shadow rays stop short of a point-like light by its
  // clearance, so the surface through it occludes nothing. Single scattering with the black plane
  // is then exactly single scattering without it (no camera ray meets the edge-on plane); before,
  // the rounding of each shadow ray's end decided (pt 0.83, rc 0.67 of Mitsuba).
  Renderer with(shared_device(), "pt"), without(shared_device(), "pt");
  for (Renderer* r : {&with, &without}) {
    r->set_int("spp", 8);
    r->set_int("max_scatter", 1);
  }
  with.set_scene(std::make_shared<DeviceScene>(shared_device(), light_in_plane(true)));
  without.set_scene(std::make_shared<DeviceScene>(shared_device(), light_in_plane(false)));
  with.render();
  without.render();
  double a = 0, b = 0, worst = 0;
  for (size_t i = 0; i < with.framebuffer().size(); ++i) {
    a += with.framebuffer()[i];
    b += without.framebuffer()[i];
    worst = std::max(worst, double(std::fabs(with.framebuffer()[i] - without.framebuffer()[i])));
  }
  ASSERT_GT(b, 0.0);
  EXPECT_NEAR(a / b, 1.0, 1e-4);
  EXPECT_LT(worst, 1e-3 * b / with.framebuffer().size());
}

// ---- interop: the caller's queue ----------------------------------------------------------------

TEST(Robustness, VrcHoldsNoReferenceToTheCallersQueueAfterACallReturns) {
  // ApiInterop.TheCallersContextOutlivesTheVrcDevice saw a queue reference count of 2 (1 in 40
  // runs under load): PoCL drops a finished command's buffer and event references on its worker
  // thread after waking the caller, and a buffer's last event holds the queue. vrc now waits for
  // that (Device::wait, Buffer's release); the race, made likely by 2000 tries, never shows.
  cl_platform_id platform = nullptr;
  cl_device_id id = nullptr;
  ASSERT_EQ(clGetPlatformIDs(1, &platform, nullptr), CL_SUCCESS);
  ASSERT_EQ(clGetDeviceIDs(platform, CL_DEVICE_TYPE_ALL, 1, &id, nullptr), CL_SUCCESS);
  cl_int err = CL_SUCCESS;
  cl_context context = clCreateContext(nullptr, 1, &id, nullptr, nullptr, &err);
  ASSERT_EQ(err, CL_SUCCESS);
  cl_command_queue queue = clCreateCommandQueue(context, id, 0, &err);
  ASSERT_EQ(err, CL_SUCCESS);
  auto refs = [&] {
    cl_uint n = 0;
    clGetCommandQueueInfo(queue, CL_QUEUE_REFERENCE_COUNT, sizeof n, &n, nullptr);
    return n;
  };
  const cl_uint before = refs();
  int held = 0;
  {
    std::shared_ptr<Device> device = Device::from_cl(context, id, queue);
    const cl_uint with_device = refs();
    std::vector<float> data(16, 1.0f);
    for (int i = 0; i < 2000; ++i) {
      {
        Buffer b(*device, data.size() * sizeof(float));
        b.write(*device, data.data(), data.size() * sizeof(float));
        b.fill_zero(*device);
        b.read(*device, data.data(), data.size() * sizeof(float));
      }
      held += refs() != with_device;
    }
  }
  EXPECT_EQ(held, 0) << "of 2000 buffer lifetimes left a reference to the queue behind";
  EXPECT_EQ(refs(), before);
  clReleaseCommandQueue(queue);
  clReleaseContext(context);
}
