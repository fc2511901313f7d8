// The effects planner (lib/plan, docs/plan.md) on scenes built for each decision
// (tests/scenes/plan_*.json): what it skips changes the image by less than the tolerance when
// forced on, what it keeps changes it by more when forced off; the C API's plan query and forces.
#include <gtest/gtest.h>
#include "cache/sh_convolution.h"

#include <cmath>
#include <map>
#include <string>
#include <nlohmann/json.hpp>
#include "core/error.h"
#include "plan/light_reach.h"
#include "plan/plan.h"
#include "render/renderer.h"
#include "scene/device_scene.h"
#include "scene/scene.h"
#include "scene_builders.h"
#include "vrc.h"

using namespace vrc;

namespace {

std::shared_ptr<DeviceScene> load(const std::string& name, int size = 64) {
  Scene s;
  load_scene_file(s, std::string(VRC_SOURCE_DIR) + "/tests/scenes/" + name + ".json");
  s.camera.width = s.camera.height = size;
  return std::make_shared<DeviceScene>(test::shared_device(), s);
}

struct Result {
  std::vector<float> rgb;
  nlohmann::json stats, plan;
  double sum() const {
    double s = 0.0;
    for (float v : rgb) s += v;
    return s;
  }
};

Result render(const std::shared_ptr<DeviceScene>& scene, const std::string& integrator,
           const std::map<std::string, Force>& forces = {}, const std::map<std::string, double>& options = {}) {
  Renderer r(test::shared_device(), integrator);
  for (const auto& [k, v] : options) {
    if (r.is_int_option(k)) r.set_int(k, int(v));
    else r.set_float(k, float(v));
  }
  for (const auto& [k, f] : forces) r.set_force(k, f);
  r.set_scene(scene);
  r.render();
  Result out{r.framebuffer(), nlohmann::json::parse(r.stats_json()), {}};
  out.plan = out.stats["plan"];
  return out;
}

const nlohmann::json& effect(const nlohmann::json& plan, const std::string& name) {
  for (const auto& e : plan["effects"])
    if (e["name"] == name) return e;
  static const nlohmann::json none;
  ADD_FAILURE() << "no effect " << name << " in " << plan.dump();
  return none;
}

// The change of the image a force makes: |sum(forced) - sum(planned)| / sum(planned), the same
// measure as the planner's shares.
double change(const Result& planned, const Result& forced) { return std::fabs(forced.sum() - planned.sum()) / planned.sum(); }

// Every forceable effect of the plan: a skipped one forced on changes the image by less than the
// tolerance, a kept one forced off by more (the planner is not "all on").
void check_every_decision(const std::shared_ptr<DeviceScene>& scene, const std::string& integrator,
                          const std::map<std::string, double>& options = {}) {
  const Result planned = render(scene, integrator, {}, options);
  ASSERT_GT(planned.sum(), 0.0);
  const double tol = planned.plan["tolerance"].get<double>();
  for (const auto& e : planned.plan["effects"]) {
    const std::string name = e["name"];
    int light = -1;
    if (!parse_effect_name(name, light) || (integrator == "pt" && light < 0)) continue;
    const bool kept = e["enabled"];
    std::map<std::string, Force> forces = {{name, kept ? Force::Off : Force::On}};
    // Kept only because the skips together would reach the tolerance (its own share is below it):
    // forced off, it changes the image by its estimated share.
    const bool by_budget = e.contains("numbers") && e["numbers"].contains("kept_by_budget");
    const Result forced = render(scene, integrator, forces, options);
    const double c = change(planned, forced);
    if (by_budget) {
      const double est = e["estimate"].get<double>();
      EXPECT_GT(c, 0.3 * est) << name << " kept by the budget: forced off it changes the image by " << c;
      EXPECT_LT(c, 3.0 * est) << name << " kept by the budget: forced off it changes the image by " << c;
    } else if (kept)
      EXPECT_GT(c, tol) << name << " kept (" << e["reason"] << "), but forcing it off changes the image by " << c;
    else
      EXPECT_LT(c, tol) << name << " skipped (" << e["reason"] << "), but forcing it on changes the image by " << c;
  }
}

TEST(Planner, LowAlbedoSkipsMultipleScattering) {
  auto scene = load("plan_low_albedo");
  const Result run = render(scene, "rc");
  EXPECT_FALSE(effect(run.plan, "ms")["enabled"].get<bool>()) << run.plan.dump();
  EXPECT_LT(effect(run.plan, "ms")["estimate"].get<double>(), 0.01);
  EXPECT_TRUE(effect(run.plan, "ss_lights")["enabled"].get<bool>());
  // The albedo bound the plan reports: a / (1 - a) for albedo 0.02.
  EXPECT_NEAR(effect(run.plan, "ms")["numbers"]["albedo_bound_ms_over_ss"].get<double>(), 0.02 / 0.98, 1e-4);
  check_every_decision(scene, "rc");
}

TEST(Planner, BlackSurfacesSkipSurfaceScattering) {
  auto scene = load("plan_black_surfaces");
  const Result run = render(scene, "rc");
  for (const char* name : {"ss_surfaces", "surface_cache"}) {
    EXPECT_FALSE(effect(run.plan, name)["enabled"].get<bool>()) << name;
    EXPECT_EQ(effect(run.plan, name)["estimate"].get<double>(), 0.0) << name;
  }
  EXPECT_TRUE(effect(run.plan, "ms")["enabled"].get<bool>());
  check_every_decision(scene, "rc");
}

TEST(Planner, IsotropicMediaGetRgbRecords) {
  const Result run = render(load("plan_thin_point", 32), "rc");
  const auto& sh = effect(run.plan, "sh");
  EXPECT_EQ(sh["method"], "rgb");
  EXPECT_EQ(sh["estimate"].get<double>(), 0.0);
  EXPECT_NE(sh["reason"].get<std::string>().find("g = 0"), std::string::npos) << sh.dump();
  // Anisotropic: SH records of the order the renderer uses, and the plan says so; sh_order = -1
  // keeps camera-direction RGB records.
  Scene s = load("plan_thin_point", 32)->scene();
  s.media[0].g = 0.5f;
  Renderer r(test::shared_device(), "rc");
  r.set_scene(std::make_shared<DeviceScene>(test::shared_device(), s));
  const nlohmann::json plan = nlohmann::json::parse(r.plan().json());
  EXPECT_TRUE(effect(plan, "sh")["enabled"].get<bool>());
  EXPECT_EQ(effect(plan, "sh")["method"], "sh order " + std::to_string(rc_sh_order(0.5f, 0, 0.05f)));
  EXPECT_NEAR(effect(plan, "sh")["estimate"].get<double>(), 0.5, 1e-6);
  r.set_int("sh_order", -1);
  const nlohmann::json rgb = nlohmann::json::parse(r.plan().json());
  EXPECT_EQ(effect(rgb, "sh")["method"], "rgb");
  EXPECT_NE(effect(rgb, "sh")["reason"].get<std::string>().find("sh_order = -1"), std::string::npos);
}

// Issue 30, item 11: g = 0.95 cached with cache_max_g 0.99 read +4.6 % against pt at SH order 8,
// -9 % at orders 1 and 3. A medium more anisotropic than the records resolve within the tolerance
// is path traced whatever cache_max_g asks, and the plan says why.
TEST(Planner, MediaBeyondWhatRecordsResolveArePathTraced) {
  EXPECT_NEAR(cacheable_max_g(0.99, 0, 0.05), std::pow(std::pow(0.05, 2.0 / 3.0), 1.0 / 9.0), 1e-12);
  EXPECT_NEAR(cacheable_max_g(0.99, 3, 0.05), std::pow(std::pow(0.05, 2.0 / 3.0), 1.0 / 4.0), 1e-12);
  EXPECT_EQ(cacheable_max_g(0.5, 0, 0.05), 0.5);   // a lower cache_max_g stays
  EXPECT_EQ(cacheable_max_g(0.99, -1, 0.05), 0.99);  // RGB records by request
  // g = 0.8 (spot_forward_fog, cached at order 8) stays cached at the defaults.
  EXPECT_GT(cacheable_max_g(0.9, 0, 0.05), 0.8);
  Scene s = load("plan_thin_point", 32)->scene();
  s.media[0].g = 0.95f;
  Renderer r(test::shared_device(), "rc");
  r.set_float("cache_max_g", 0.99f);
  r.set_scene(std::make_shared<DeviceScene>(test::shared_device(), s));
  const nlohmann::json plan = nlohmann::json::parse(r.plan().json());
  const std::string why = effect(plan, "sh")["reason"];
  EXPECT_NE(why.find("path traced"), std::string::npos) << why;
  EXPECT_NE(why.find("cache_max_g 0.99 lowered"), std::string::npos) << why;
  EXPECT_NE(effect(plan, "ms")["method"].get<std::string>().find("path traced"), std::string::npos);
  r.set_int("sh_order", 3);
  const std::string why3 = effect(nlohmann::json::parse(r.plan().json()), "sh")["reason"];
  EXPECT_NE(why3.find("order-3 records resolve"), std::string::npos) << why3;
}

TEST(Planner, NoMediaNoCaches) {
  auto scene = load("plan_no_media");
  const Result run = render(scene, "rc");
  for (const char* name : {"ss_lights", "ss_surfaces", "ms", "transmittance"})
    EXPECT_FALSE(effect(run.plan, name)["enabled"].get<bool>()) << name;
  EXPECT_EQ(effect(run.plan, "surface_cache")["method"], "path traced");
  // No cache ran: no records, no waves.
  EXPECT_FALSE(run.stats.contains("cache") && run.stats["cache"].contains("records") &&
               !run.stats["cache"]["records"].empty())
      << run.stats["cache"].dump();
  EXPECT_EQ(run.stats["cache"]["waves"].get<double>(), 0.0);
  // The same image as pt's, within noise.
  const Result pt = render(scene, "pt", {}, {{"spp", 64}});
  EXPECT_NEAR(run.sum() / pt.sum(), 1.0, 0.02);
  check_every_decision(scene, "rc");
}

TEST(Planner, BoxedInLightIsDropped) {
  auto scene = load("plan_boxed_light");
  for (const char* integrator : {"rc", "pt"}) {
    const Result run = render(scene, integrator, {}, {{"spp", integrator == std::string("pt") ? 16 : 2}});
    EXPECT_FALSE(effect(run.plan, "light:0")["enabled"].get<bool>()) << integrator;
    EXPECT_EQ(effect(run.plan, "light:0")["numbers"]["vertices_seeing_camera"].get<double>(), 0.0);
    EXPECT_TRUE(effect(run.plan, "light:1")["enabled"].get<bool>()) << integrator;
  }
  check_every_decision(scene, "rc");
  // Forcing a light on changes the light choice, hence every random stream: pt's image mean varies
  // by ~1 % between seeds at 128 spp (the point light inside the fog), so the pt check takes 512.
  check_every_decision(scene, "pt", {{"spp", 512}});
}

TEST(Planner, BoxedInAreaLightIsDropped) {
  // Emissive meshes are lights too (plan order: the scene's lights, then emissive meshes): a panel
  // inside the closed box is dropped, one in the open kept.
  Scene s = load("plan_boxed_light")->scene();
  test::add_surface(s, make_rectangle(vec3(-0.9f, 1.3f, 0), vec3(0.1f, 0, 0), vec3(0, 0, 0.1f)), vec3(0), vec3(5));
  test::add_surface(s, make_rectangle(vec3(0.5f, 1.9f, 0), vec3(0.1f, 0, 0), vec3(0, 0, -0.1f)), vec3(0), vec3(5));
  for (const char* integrator : {"rc", "pt"}) {
    Renderer r(test::shared_device(), integrator);
    r.set_scene(std::make_shared<DeviceScene>(test::shared_device(), s));
    const nlohmann::json plan = nlohmann::json::parse(r.plan().json());
    EXPECT_FALSE(effect(plan, "light:2")["enabled"].get<bool>()) << integrator;
    EXPECT_EQ(effect(plan, "light:2")["method"], "area 'rectangle'");
    EXPECT_TRUE(effect(plan, "light:3")["enabled"].get<bool>()) << integrator;
    EXPECT_GT(effect(plan, "light:3")["estimate"].get<double>(), 0.0) << integrator;  // it faces the camera
  }
}

// Closed shapes around every light kind, in vacuum, in fog around them and in fog inside them:
// every walk vertex is on the inside, so no light may be kept (directional lights are untested).
// Before the walks left surfaces with a tmin along the ray (32 ulps / |cos|), a vertex near a
// corner stepped over the next wall: box_cos at seed 0 kept its cosine light, "1 of 1062 walk
// vertices see the camera", the sphere of radius 0.3 "1 of 1998". The same shapes with the camera
// inside, or with a face missing, keep every light.
namespace {

struct Enclosure {
  std::string name;
  vec3 centre;
  float inner;                // the lights, the panel and the inner fog lie within `inner` of the centre
  std::vector<Mesh> meshes;   // closed together
};

std::vector<Enclosure> enclosures(bool open) {
  std::vector<Enclosure> out;
  const vec3 c(0, 1, 0);
  auto box_faces = [&](float h) {
    // Six rectangles with outward fronts (the box of make_box, as separate meshes).
    std::vector<Mesh> f = {make_rectangle(c + vec3(0, -h, 0), vec3(h, 0, 0), vec3(0, 0, h)),
                           make_rectangle(c + vec3(0, h, 0), vec3(h, 0, 0), vec3(0, 0, -h)),
                           make_rectangle(c + vec3(-h, 0, 0), vec3(0, 0, h), vec3(0, h, 0)),
                           make_rectangle(c + vec3(h, 0, 0), vec3(0, h, 0), vec3(0, 0, h)),
                           make_rectangle(c + vec3(0, 0, -h), vec3(0, h, 0), vec3(h, 0, 0)),
                           make_rectangle(c + vec3(0, 0, h), vec3(h, 0, 0), vec3(0, h, 0))};
    if (open) f.pop_back();  // the face toward the camera
    return f;
  };
  if (!open) {
    for (float r : {0.1f, 0.3f, 0.5f}) out.push_back({"sphere r=" + std::to_string(r), c, r, {make_sphere(c, r)}});
    out.push_back({"sphere of 6 segments", c, 0.18f, {make_sphere(c, 0.3f, 6)}});  // inradius 0.75 r
    out.push_back({"box", c, 0.2f, {make_box(c - vec3(0.2f), c + vec3(0.2f))}});
    // A closed triangle mesh as an OBJ gives one: a regular tetrahedron (circumradius 0.4, inradius
    // 0.133), outward winding.
    Mesh tet;
    tet.name = "tetrahedron";
    const float k = 0.4f / std::sqrt(3.0f);
    tet.positions = {c + vec3(k, k, k), c + vec3(k, -k, -k), c + vec3(-k, k, -k), c + vec3(-k, -k, k)};
    tet.indices = {0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2};
    out.push_back({"tetrahedron", c, 0.1f, {tet}});
    out.push_back({"thin box", c, 0.04f, {make_box(c - vec3(0.5f, 0.05f, 0.5f), c + vec3(0.5f, 0.05f, 0.5f))}});
  }
  out.push_back({"box of six rectangles", c, 0.2f, box_faces(0.2f)});
  return out;
}

// One scene per enclosure, light position and fog: a point, a spot, a cosine light, an emissive
// panel inside facing the camera's side, and a directional light.
Scene enclosed_scene(const Enclosure& e, const vec3& offset, int fog) {
  Scene s;
  s.camera.origin = vec3(0, 1, 4);
  s.camera.target = vec3(0, 0.8f, 0);
  s.camera.width = s.camera.height = 16;
  for (const Mesh& m : e.meshes) test::add_surface(s, m, vec3(0.5f), vec3(0.0f));
  if (fog == 1) test::add_medium(s, make_box(vec3(-2, 0, -2), vec3(2, 2, 2)), vec3(0.5f), vec3(0.9f), 0.0f);
  const float inner = e.inner;
  if (fog == 2) test::add_medium(s, make_sphere(e.centre, 0.5f * inner), vec3(2.0f), vec3(0.9f), 0.0f);
  const vec3 p = e.centre + offset * inner;
  s.lights.push_back(test::point_light(p, vec3(10)));
  s.lights.push_back(test::spot_light(p, normalize(vec3(1, -1, 1)), vec3(10), 30.0f, 20.0f));
  s.lights.push_back(test::cosine_light(p, vec3(0, 0, 1), vec3(10)));
  s.lights.push_back(test::directional_light(vec3(0, -1, 0), vec3(1)));
  const float a = 0.08f * inner;
  test::add_surface(s, make_rectangle(p + vec3(0, 0, 0.15f * inner), vec3(a, 0, 0), vec3(0, a, 0)), vec3(0), vec3(5));
  return s;
}

const vec3 kOffsets[] = {vec3(0.0f), vec3(0.35f, -0.2f, 0.3f)};  // the centre, and off it toward a wall

}  // namespace

TEST(Planner, LightsShutInClosedShapesAreDropped) {
  for (const Enclosure& e : enclosures(false))
    for (const vec3& offset : kOffsets)
      for (int fog = 0; fog < 3; ++fog) {
        auto scene = std::make_shared<DeviceScene>(test::shared_device(), enclosed_scene(e, offset, fog));
        for (uint32_t seed = 0; seed < 4; ++seed) {
          const std::vector<LightReach> reach = light_reach(*scene, 256, 8, seed);
          ASSERT_EQ(reach.size(), 5u);
          for (const LightReach& r : reach) {
            const std::string what = e.name + ", light " + r.label + (offset.x != 0 ? " off centre" : " at the centre") +
                                     (fog == 1 ? ", fog around" : fog == 2 ? ", fog inside" : ", vacuum") +
                                     ", seed " + std::to_string(seed);
            if (r.label == "directional") {
              EXPECT_FALSE(r.tested) << what;
              continue;
            }
            EXPECT_FALSE(r.reaches()) << what << ": " << r.seen << " of " << r.vertices
                                      << " walk vertices see the camera, " << r.escaped << " walks escaped";
          }
        }
      }
}

TEST(Planner, LightsInOpenOrSharedEnclosuresAreKept) {
  // A face missing (the one toward the camera), or the camera inside the closed shape: every
  // light reaches the camera's free space.
  for (bool open : {true, false})
    for (const Enclosure& e : enclosures(open))
      for (int fog = 0; fog < 3; fog += 2) {
        Scene s = enclosed_scene(e, kOffsets[1], fog);
        if (!open) {
          s.camera.origin = e.centre + vec3(-0.5f, 0.4f, -0.5f) * e.inner;
          s.camera.target = e.centre;
        }
        auto scene = std::make_shared<DeviceScene>(test::shared_device(), s);
        for (const LightReach& r : light_reach(*scene, 256, 8, 0))
          EXPECT_TRUE(r.reaches()) << e.name << (open ? " open" : " with the camera inside") << ", light " << r.label;
      }
  // A point-like light on a closed shape's wall, or inside it by less than its clearance (here
  // 1e-5 of 5.9e-4), lights both sides of it (the kernels' shadow rays stop that short of it,
  // docs/robustness.md): the point and the cosine light
  // (facing +z, half of it above the top face) are kept; the spot, whose cone points into the box,
  // is not.
  for (const Enclosure& e : enclosures(false)) {
    if (e.name.find("box") == std::string::npos) continue;  // the boxes: their top face is at y = half
    Scene s = enclosed_scene(e, vec3(0.0f), 0);
    const float half = e.name == "thin box" ? 0.05f : 0.2f;  // the boxes' half-height
    for (Light& l : s.lights)
      if (l.type != LightType::Directional) l.position = e.centre + vec3(0, half - 1e-5f, 0);  // under the top face
    auto scene = std::make_shared<DeviceScene>(test::shared_device(), s);
    const std::vector<LightReach> reach = light_reach(*scene, 256, 8, 0);
    EXPECT_TRUE(reach[0].reaches()) << e.name << ", point light under its top face";
    EXPECT_FALSE(reach[1].reaches()) << e.name << ", spot light under its top face, into the box";
    EXPECT_TRUE(reach[2].reaches()) << e.name << ", cosine light under its top face";
  }
}

TEST(Planner, ThinMediumEvaluatesSingleScatteringDirectly) {
  auto scene = load("plan_thin_point");
  const Result run = render(scene, "rc");
  const auto& ss = effect(run.plan, "ss_lights");
  EXPECT_TRUE(ss["enabled"].get<bool>());
  EXPECT_EQ(ss["method"].get<std::string>().rfind("direct", 0), 0u) << ss.dump();
  EXPECT_GT(ss["estimate"].get<double>(), 0.5);
  check_every_decision(scene, "rc");
}

TEST(Planner, SkipsTogetherStayBelowTheTolerance) {
  // With a floor of albedo 0.02 under the thin haze, single scattering from the floor and the light
  // it sends to the surfaces are each below 1 % but not together: one of them stays.
  Scene s = load("plan_thin_point")->scene();
  s.materials[size_t(s.meshes[0].material)].albedo = vec3(0.02f);
  auto scene = std::make_shared<DeviceScene>(test::shared_device(), s);
  const Result planned = render(scene, "rc");
  const double tol = planned.plan["tolerance"].get<double>();
  int by_budget = 0;
  for (const auto& e : planned.plan["effects"])
    by_budget += e.contains("numbers") && e["numbers"].contains("kept_by_budget");
  EXPECT_EQ(by_budget, 1) << planned.plan.dump();
  EXPECT_LT(planned.plan["numbers"]["skipped_share_bound"].get<double>(), tol);
  // Everything the plan skipped together changes the image by less than the tolerance.
  const Result all_on = render(scene, "rc", {}, {{"planner", 0}});
  EXPECT_LT(change(all_on, planned), tol);
  check_every_decision(scene, "rc");
}

TEST(Planner, ExistingScenesKeepEveryComponent) {
  // Scenes the radiance cache was built on: every component matters at 1 %, so the default
  // render is today's (nothing skipped, no light dropped).
  for (const char* name : {"fog_point", "cornell_box_g07", "dense_block"}) {
    Renderer r(test::shared_device(), "rc");
    r.set_scene(load(name, 32));
    const nlohmann::json plan = nlohmann::json::parse(r.plan().json());
    for (const char* e : {"light:0", "ss_lights", "ss_surfaces", "ms", "surface_cache"})
      EXPECT_TRUE(effect(plan, e)["enabled"].get<bool>()) << name << " " << e;
  }
}

TEST(Planner, PlannerOffAndForcesAreReported) {
  auto scene = load("plan_low_albedo", 32);
  Renderer r(test::shared_device(), "rc");
  r.set_scene(scene);
  r.set_int("planner", 0);
  nlohmann::json plan = nlohmann::json::parse(r.plan().json());
  EXPECT_TRUE(effect(plan, "ms")["enabled"].get<bool>());
  EXPECT_EQ(effect(plan, "ms")["reason"], "planner off");
  r.set_int("planner", 1);
  r.set_force("ss_lights", Force::Off);
  plan = nlohmann::json::parse(r.plan().json());
  EXPECT_FALSE(effect(plan, "ss_lights")["enabled"].get<bool>());
  EXPECT_EQ(effect(plan, "ss_lights")["reason"], "forced off");
  EXPECT_THROW(r.set_force("sh", Force::On), Error);
  EXPECT_THROW(r.set_force("light:x", Force::On), Error);
  r.set_force("light:3", Force::Off);  // the scene has one light: reported when planning
  EXPECT_THROW(r.plan(), Error);
  Renderer pt(test::shared_device(), "pt");
  EXPECT_THROW(pt.set_force("ms", Force::Off), Error);
}

// ---- the C API --------------------------------------------------------------------------------

std::string take_error(VRCError& code) {
  const char* m = nullptr;
  code = vrcGetError(nullptr, &m);
  return m ? m : "";
}

TEST(PlannerApi, ValidatesArgumentsAndReportsErrors) {
  vrcGetError(nullptr, nullptr);
  VRCError code;
  EXPECT_EQ(vrcGetRendererPlan(nullptr), nullptr);
  EXPECT_NE(take_error(code).find("renderer is NULL"), std::string::npos);
  EXPECT_EQ(code, VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(vrcSetRendererForce(nullptr, "ms", "on"), VRC_ERROR_INVALID_ARGUMENT);
  take_error(code);

  VRCDevice device = vrcNewDevice(nullptr);
  ASSERT_NE(device, nullptr);
  VRCRenderer renderer = vrcNewRenderer(device, "rc");
  ASSERT_NE(renderer, nullptr);
  EXPECT_EQ(vrcGetRendererPlan(renderer), nullptr);  // no scene yet
  EXPECT_NE(take_error(code).find("no scene"), std::string::npos);
  EXPECT_EQ(code, VRC_ERROR_INVALID_OPERATION);
  EXPECT_EQ(vrcSetRendererForce(renderer, nullptr, "on"), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(take_error(code).find("effect is NULL"), std::string::npos);
  EXPECT_EQ(vrcSetRendererForce(renderer, "ms", "maybe"), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(take_error(code).find("\"on\", \"off\" or \"auto\""), std::string::npos);
  EXPECT_EQ(vrcSetRendererForce(renderer, "fog", "on"), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(take_error(code).find("unknown effect 'fog'"), std::string::npos);

  VRCScene scene = vrcNewScene(device);
  ASSERT_EQ(vrcSceneLoadFile(scene, (std::string(VRC_SOURCE_DIR) + "/tests/scenes/plan_boxed_light.json").c_str()),
            VRC_ERROR_NONE);
  ASSERT_EQ(vrcCommitScene(scene), VRC_ERROR_NONE);
  ASSERT_EQ(vrcSetRendererScene(renderer, scene), VRC_ERROR_NONE);
  const char* text = vrcGetRendererPlan(renderer);
  ASSERT_NE(text, nullptr) << take_error(code);
  nlohmann::json plan = nlohmann::json::parse(text);
  ASSERT_TRUE(plan["effects"].is_array());
  for (const auto& e : plan["effects"])
    for (const char* key : {"name", "enabled", "method", "estimate", "reason"}) EXPECT_TRUE(e.contains(key)) << key;
  EXPECT_FALSE(effect(plan, "light:0")["enabled"].get<bool>());
  // Forcing it back on is visible in the next plan; a light the scene lacks is an error there.
  EXPECT_EQ(vrcSetRendererForce(renderer, "light:0", "on"), VRC_ERROR_NONE);
  text = vrcGetRendererPlan(renderer);
  ASSERT_NE(text, nullptr);
  EXPECT_TRUE(effect(nlohmann::json::parse(text), "light:0")["enabled"].get<bool>());
  EXPECT_EQ(vrcSetRendererForce(renderer, "light:7", "off"), VRC_ERROR_NONE);
  EXPECT_EQ(vrcGetRendererPlan(renderer), nullptr);
  EXPECT_NE(take_error(code).find("2 light(s)"), std::string::npos);
  EXPECT_EQ(code, VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(vrcSetRendererForce(renderer, "light:7", "auto"), VRC_ERROR_NONE);
  EXPECT_NE(vrcGetRendererPlan(renderer), nullptr);

  VRCRenderer pt = vrcNewRenderer(device, "pt");
  EXPECT_EQ(vrcSetRendererForce(pt, "ms", "off"), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(take_error(code).find("only light:N"), std::string::npos);
  vrcReleaseRenderer(pt);
  vrcReleaseRenderer(renderer);
  vrcReleaseScene(scene);
  vrcReleaseDevice(device);
}

}  // namespace
