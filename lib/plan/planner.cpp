#include "plan/planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include "core/error.h"
#include "cache/sh_convolution.h"
#include "plan/light_reach.h"
#include "plan/pilot.h"
#include "render/camera_pass.h"  // pixel_angle
#include "render/integrators.h"
#include "render/path_tracer.h"  // kDirectAtFirstSurface
#include "scene/device_scene.h"
#include "scene/host_medium.h"
#include "scene/light_volumes.h"

namespace vrc {
namespace {

vec3 v3(const cl_float4& v) { return vec3(v.s[0], v.s[1], v.s[2]); }

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

// The committed scene without the dropped lights: point-like lights removed, dropped emissive
// meshes given a copy of their material without emission (their triangles stay: they still block).
std::shared_ptr<const DeviceScene> without_lights(const std::shared_ptr<Device>& device, const DeviceScene& committed,
                                                  const std::vector<int>& lights, const std::vector<int>& meshes) {
  Scene s = committed.scene();
  std::vector<int> sorted = lights;
  std::sort(sorted.rbegin(), sorted.rend());
  for (int i : sorted) s.lights.erase(s.lights.begin() + i);
  for (int m : meshes) {
    Material dark = s.materials[size_t(s.meshes[size_t(m)].material)];
    dark.emission = vec3(0.0f);
    s.materials.push_back(dark);
    s.meshes[size_t(m)].material = int(s.materials.size()) - 1;
  }
  return std::make_shared<DeviceScene>(device, s);
}

Force force_of(const std::map<std::string, Force>& forces, const std::string& name) {
  auto it = forces.find(name);
  return it == forces.end() ? Force::Auto : it->second;
}

// ---- the stages of make_plan: each reads typed inputs and returns what the next one needs ----

// What the planner reads from the renderer's options and forces.
struct PlanInputs {
  std::string integrator;
  const IntegratorEntry* entry = nullptr;
  bool rc = false;       // the integrator's components are planned (rc)
  bool planner = false;  // option planner: decide, or keep what the options say
  double tol = 0.01;     // plan_tolerance
  uint32_t seed = 0;
  RcOptions rco;  // rc's options, typed (render/options.h); unused for the others
  const std::map<std::string, Force>* forces = nullptr;
  Force force(const std::string& name) const { return force_of(*forces, name); }
};

PlanInputs read_inputs(const std::string& integrator, const OptionMap& options,
                       const std::map<std::string, Force>& forces) {
  // An integrator without the planner's options (none yet besides pt and rc) gets only the forces.
  auto option = [&](const char* name, double fallback) {
    auto it = options.find(name);
    return it == options.end() ? fallback : it->second;
  };
  PlanInputs in;
  in.integrator = integrator;
  in.tol = option("plan_tolerance", 0.01);
  in.rco = RcOptions::from(options);
  in.planner = option("planner", 0) != 0;
  in.entry = &integrator_entry(integrator);
  in.rc = in.entry->plans_components;
  in.seed = uint32_t(int(option("seed", 0)));
  in.forces = &forces;
  return in;
}

// Every force names an effect the scene and the integrator have.
void check_forces(const PlanInputs& in, size_t lights) {
  for (const auto& [name, f] : *in.forces) {
    int light = -1;
    require(parse_effect_name(name, light), "unknown effect '" + name +
                                                "' to force (ss_lights, ss_surfaces, ms, surface_cache, light:N)");
    require(light < 0 || light < int(lights),
            "cannot force '" + name + "': the scene has " + std::to_string(lights) + " light(s)");
    require(in.rc || light >= 0, "cannot force '" + name + "' for integrator '" + in.integrator + "' (only lights)");
  }
}

// ---- lights: reach walks -------------------------------------------------------------------
constexpr int kReachWalks = 256, kReachBounces = 8;

Effect light_effect(size_t index, const LightReach& r, Force f, bool planner) {
  Effect e;
  e.name = "light:" + std::to_string(index);
  e.method = r.label;
  e.estimate = r.tested && r.vertices > 0 ? double(r.seen) / r.vertices : NAN;
  e.numbers["walk_vertices"] = r.vertices;
  e.numbers["vertices_seeing_camera"] = r.seen;
  e.numbers["walks_leaving_scene"] = r.escaped;
  if (f != Force::Auto) {
    e.enabled = f == Force::On;
    e.reason = std::string("forced ") + (e.enabled ? "on" : "off");
  } else if (!planner) {
    e.reason = "planner off";
  } else if (!r.tested) {
    e.reason = "arrives from outside the scene: not tested, kept";
  } else if (r.reaches()) {
    e.reason = r.seen > 0 ? "reaches the camera's free space (" + std::to_string(r.seen) + " of " +
                                std::to_string(r.vertices) + " walk vertices see the camera)"
                          : "a walk leaves the scene: not shut in, kept";
  } else {
    e.enabled = false;
    e.reason = "shut in: none of " + std::to_string(r.vertices) + " walk vertices (" + std::to_string(kReachWalks) +
               " walks, " + std::to_string(kReachBounces) + " bounces) sees the camera, none leaves the scene";
  }
  return e;
}

// The lights' effects into the plan, the dropped ones listed; returns the scene to render.
std::shared_ptr<const DeviceScene> plan_lights(const std::shared_ptr<Device>& device,
                                               const std::shared_ptr<const DeviceScene>& committed,
                                               const PlanInputs& in, Plan& plan) {
  const std::vector<LightReach> reach = in.planner ? light_reach(*committed, kReachWalks, kReachBounces, in.seed)
                                                   : light_reach(*committed, 0, 0, in.seed);
  check_forces(in, reach.size());
  for (size_t i = 0; i < reach.size(); ++i) {
    const LightReach& r = reach[i];
    const Effect e = light_effect(i, r, in.force("light:" + std::to_string(i)), in.planner);
    if (!e.enabled) (r.scene_light >= 0 ? plan.dropped_lights : plan.dropped_area_meshes).push_back(
        r.scene_light >= 0 ? r.scene_light : r.mesh);
    plan.effects.push_back(e);
  }
  if (plan.dropped_lights.empty() && plan.dropped_area_meshes.empty()) return committed;
  return without_lights(device, *committed, plan.dropped_lights, plan.dropped_area_meshes);
}

// ---- what the scene holds --------------------------------------------------------------------
struct SceneSurvey {
  bool lights = false, media = false;
  bool scattering = false;          // some medium scatters
  bool path_traced_medium = false;  // some medium is outside what rc's caches hold (|g| > cache_max_g)
  double max_medium_albedo = 0.0, max_surface_albedo = 0.0;
  double max_g = 0.0, max_cached_g = 0.0;  // |g| over all media, over the cached ones
  double cacheable_g = 2.0;                // rc's cache_max_g lowered to what its records resolve
  float cache_max_g = 2.0f;
};

SceneSurvey survey(const DeviceScene& scene, const PlanInputs& in) {
  SceneSurvey s;
  s.lights = scene.info().light_count > 0;
  // What rc caches: cache_max_g lowered to what its records resolve (cache/sh_convolution.h).
  s.cacheable_g = in.rc ? cacheable_max_g(in.rco.cache_max_g, in.rco.sh_order, in.rco.tolerance) : 2.0;
  s.cache_max_g = float(s.cacheable_g);
  // rc's caches hold the media its split caches (shared/cache_split.h); the others are path traced.
  const fp64::vrc_cache_split eye = fp64::vrc_cache_split_make(VRC_SPLIT_CAMERA, s.cache_max_g);
  for (const vrc_medium& m : scene.media) {
    const vec3 st = v3(m.sigma_t), ss = v3(m.sigma_s);
    for (int c = 0; c < 3; ++c)
      if (st[c] > 0.0f) s.max_medium_albedo = std::max(s.max_medium_albedo, double(ss[c] / st[c]));
    s.scattering |= max_component(ss) > 0.0f;
    s.max_g = std::max(s.max_g, double(std::fabs(m.g)));
    if (!fp64::vrc_split_caches_medium(eye, m.g))
      s.path_traced_medium = true;
    else
      s.max_cached_g = std::max(s.max_cached_g, double(std::fabs(m.g)));
  }
  for (const Mesh& mesh : scene.scene().meshes)
    if (mesh.material >= 0)
      s.max_surface_albedo = std::max(s.max_surface_albedo,
                                      double(max_component(scene.scene().materials[size_t(mesh.material)].albedo)));
  s.media = !scene.media.empty();
  return s;
}

Effect transmittance_effect(const DeviceScene& scene, const PlanInputs& in, bool media) {
  Effect e;
  e.name = "transmittance";
  e.enabled = media;
  const int grids = heterogeneous_media(scene);
  e.method = !media ? "none" : grids ? "tracking (grid media) and closed form" : "closed-form";
  e.estimate = 0.0;
  e.numbers["media"] = double(scene.media.size());
  e.numbers["heterogeneous_media"] = double(grids);
  e.reason = !media ? "no media: rays do no medium work"
             : grids ? std::to_string(grids) + " grid medium(s): ratio tracking for shadow rays and delta tracking "
                       "for free flights against block majorants (pt, walks); a midpoint quadrature of the optical "
                       "depth and its gradient for cached connections (rc); homogeneous media in closed form"
                     : "homogeneous media only: Tr = exp(-sigma_t d)";
  // rc's connections to the lights that have transmittance volumes (scene/light_volumes.h).
  int volumes = 0;
  for (int l = 0; l < scene.info().light_count; ++l)
    for (int m = 0; m < scene.info().medium_count; ++m)
      volumes += light_volume_of(scene.grids, scene.info(), l, m) >= 0 ? 1 : 0;
  if (volumes > 0) {
    e.numbers["light_volumes"] = volumes;
    e.reason += "; " + std::to_string(volumes) + " light transmittance volume(s): rc's light connections cross "
                "grids by them (option light_volumes " + std::to_string(in.rc ? in.rco.light_volumes : 0) + ")";
  }
  return e;
}

// pt (and the other unplanned integrators) are the reference: they skip only what is exactly zero.
void plan_unplanned_components(const SceneSurvey& s, const IntegratorEntry& entry, Plan& plan) {
  for (const char* name : {"ss_lights", "ss_surfaces", "ms"}) {
    Effect e;
    e.name = name;
    // Without a medium pt's paths do no medium work; otherwise it traces everything, and a zero
    // is only reported.
    const bool none = !s.media;
    const bool zero = none || !s.scattering || !s.lights || (e.name == "ss_surfaces" && s.max_surface_albedo <= 0.0);
    e.enabled = !none;
    e.method = none ? "none" : entry.component_method;
    e.estimate = zero ? 0.0 : NAN;
    e.reason = none ? "no media" : !s.scattering ? "exactly 0: no medium scatters (traced anyway)"
               : !s.lights ? "exactly 0: no lights (traced anyway)"
               : zero ? "exactly 0: black surfaces reflect nothing (traced anyway)"
                                    : entry.component_reason;
    plan.effects.push_back(e);
  }
}

// ---- rc: the components ------------------------------------------------------------------------

// Per component: what the user's options ask for, and why it is exactly zero (null: it is not).
struct ComponentAsk {
  bool user = false;
  const char* zero = nullptr;
};
struct RcComponents {
  int direct_lights = 0;
  ComponentAsk ss_lights, ss_surfaces, ms, surface;
  bool user_surface_cache = false;  // the surface records are on in the options (surface_depth >= 2)
};

RcComponents rc_components(const RcOptions& rco, const SceneSurvey& s) {
  RcComponents c;
  c.direct_lights = rco.direct_lights;
  c.ss_lights.user = c.direct_lights > 0 || rco.ss_lights != 0;
  c.ss_surfaces.user = rco.ss_surfaces != 0;
  c.ms.user = rco.ms != 0;
  c.surface.user = true;
  c.user_surface_cache = rco.surface_cache != 0 && rco.surface_depth >= 2;
  const char* zero_ss = !s.media        ? "no media"
                        : !s.scattering ? "no medium scatters"
                        : !s.lights     ? "no lights"
                                        : nullptr;
  c.ss_lights.zero = zero_ss;
  c.ss_surfaces.zero = zero_ss ? zero_ss : s.max_surface_albedo <= 0.0 ? "black surfaces: nothing reflects" : nullptr;
  c.ms.zero = zero_ss ? zero_ss : s.max_medium_albedo <= 0.0 ? "media absorb only" : nullptr;
  c.surface.zero = !s.lights ? "no lights" : s.max_surface_albedo <= 0.0 ? "black surfaces: nothing reflects" : nullptr;
  return c;
}

// The pilot measures the components the planner may skip, with rc's estimators and radius limits.
PilotOptions pilot_options(const DeviceScene& scene, const PlanInputs& in, const SceneSurvey& s,
                           const RcComponents& c) {
  auto wanted = [&](const char* name, const ComponentAsk& ask) {
    const Force f = in.force(name);
    return in.planner && !ask.zero && (f == Force::On || (f == Force::Auto && ask.user));
  };
  const RcOptions& rco = in.rco;
  PilotOptions po;
  po.seed = in.seed;
  po.points_per_ray = rco.march_points;
  po.cache_max_g = s.cache_max_g;
  po.ss_lights = wanted("ss_lights", c.ss_lights);
  po.ss_surfaces = wanted("ss_surfaces", c.ss_surfaces);
  po.ms = wanted("ms", c.ms);
  po.surface = wanted("surface_cache", c.surface);
  po.radius_scale = float(rco.radius_scale);
  po.surface_radius_scale = float(rco.surface_radius_scale);
  const vrc_scene_info& info = scene.info();
  const vec3 extent = v3(info.bounds_hi) - v3(info.bounds_lo);
  RadiusLimits l;
  l.min_world = float(rco.min_radius);
  l.max_world = float(rco.max_radius);
  l.min_px = float(rco.min_radius_px);
  l.max_px = 1e30f;  // as rc's world-space caches (radiance_cache.cpp)
  l.pixel_angle = pixel_angle(info);
  l.max_world = std::min(l.max_world, 0.1f * max_component(extent));
  po.limits = l;
  l.min_world = std::max(l.min_world, 0.005f * max_component(extent));
  po.surface_limits = l;
  return po;
}

// Force, then the user's switch, then the planner's threshold on the pilot share. Skips the pilot
// proposes are collected as candidates: SkipBudget grants them while the upper bound of their sum
// stays under the tolerance, so that everything skipped together matters less than it.
struct SkipCandidate {
  std::string name;
  double share, stderr_;
};

class Decider {
 public:
  explicit Decider(const PlanInputs& in) : in_(in) {}
  void decide(Effect& e, const PilotShare& s, const ComponentAsk& ask, const std::string& user_off) {
    const Force f = in_.force(e.name);
    if (s.measured) {
      e.estimate = s.share;
      e.numbers["stderr"] = s.stderr_;
      e.numbers["pilot_points"] = s.points;
      e.numbers["pilot_samples"] = s.samples;
      e.numbers["pilot_kernel_s"] = s.seconds;
      if (std::isfinite(s.ns_per_sample)) e.numbers["ns_per_sample"] = s.ns_per_sample;
    } else {
      e.estimate = ask.zero ? 0.0 : NAN;
    }
    if (f != Force::Auto) {
      e.enabled = f == Force::On;
      e.reason = std::string("forced ") + (e.enabled ? "on" : "off");
    } else if (!ask.user) {
      e.enabled = false;
      e.reason = "off by option " + user_off;
    } else if (!in_.planner) {
      e.enabled = true;
      e.reason = "planner off";
    } else if (ask.zero) {
      e.enabled = false;
      e.reason = std::string(ask.zero) + ": exactly 0";
    } else {
      const double upper = s.share + 2.0 * s.stderr_;
      e.enabled = !(upper < in_.tol);
      if (!e.enabled) candidates_.push_back({e.name, s.share, s.stderr_});
      e.reason = "share " + num(s.share) + " +- " + num(s.stderr_) + " of the image (pilot: " +
                 std::to_string(s.points) + " points x " + std::to_string(s.samples) + ")" +
                 (e.enabled ? " >= " : " < ") + "tolerance " + num(in_.tol);
    }
  }
  void withdraw(const std::string& name) {
    candidates_.erase(std::remove_if(candidates_.begin(), candidates_.end(),
                                     [&](const SkipCandidate& c) { return c.name == name; }),
                      candidates_.end());
  }
  const std::vector<SkipCandidate>& candidates() const { return candidates_; }

 private:
  const PlanInputs& in_;
  std::vector<SkipCandidate> candidates_;
};

Effect ss_lights_effect(Decider& d, const Pilot& pilot, const RcComponents& c) {
  Effect e;
  e.name = "ss_lights";
  d.decide(e, pilot.ss_lights, c.ss_lights, "direct_lights = 0, ss_lights = 0");
  e.method = c.direct_lights > 0 ? "direct (" + std::to_string(c.direct_lights) + " connections per camera segment)"
                                 : "cache (ss_lights records)";
  if (e.enabled && c.direct_lights > 0)
    e.reason += "; direct (heuristic kept, docs/rc.md: a light connection costs less than a cache lookup)";
  return e;
}

// ss_surfaces and ms: the indirect cache, its predicted records against the camera rays it serves
// (the cost model: at equal samples per estimate, the cache evaluates records, direct evaluation
// one per ray).
Effect indirect_effect(const char* name, Decider& d, const Pilot& pilot, const RcComponents& c, const SceneSurvey& s,
                       double camera_rays) {
  Effect e;
  e.name = name;
  const bool ms = e.name == "ms";
  d.decide(e, ms ? pilot.ms : pilot.ss_surfaces, ms ? c.ms : c.ss_surfaces, ms ? "ms = 0" : "ss_surfaces = 0");
  if (ms && s.media) {
    // In power, each scattering order is at most albedo x the one before it (the rest is absorbed or
    // escapes), so multiple scattering is at most a / (1 - a) of single scattering.
    const double a = std::min(s.max_medium_albedo, 0.999999);
    e.numbers["max_albedo"] = s.max_medium_albedo;
    e.numbers["albedo_bound_ms_over_ss"] = a / (1.0 - a);
  }
  const double records = std::max(std::isfinite(pilot.ms.predicted_records) ? pilot.ms.predicted_records : 0.0,
                                  std::isfinite(pilot.ss_surfaces.predicted_records) ? pilot.ss_surfaces.predicted_records : 0.0);
  e.method = s.path_traced_medium ? "cache; path traced where |g| > cache_max_g" : "cache (indirect records)";
  if (records > 0.0) {
    e.numbers["predicted_records"] = records;
    e.numbers["camera_rays"] = camera_rays;
    if (e.enabled)
      e.reason += "; cached (heuristic kept): ~" + num(records) + " records for " + num(camera_rays) + " camera rays";
  }
  return e;
}

// The indirect light at the first surfaces; `cached`: rc renders it from surface records.
Effect surface_cache_effect(Decider& d, const Pilot& pilot, const PlanInputs& in, const RcComponents& c,
                            const SceneSurvey& s, double camera_rays, bool& cached) {
  Effect e;
  e.name = "surface_cache";
  d.decide(e, pilot.surface, c.surface, "");
  if (s.path_traced_medium && !e.enabled && in.force(e.name) == Force::Auto) {
    // Its paths also carry the path-traced media's scattering: stopping them at the first surface
    // would cut that, which the pilot (cached media only) does not see.
    e.enabled = true;
    e.reason += "; kept: a medium with |g| > cache_max_g is path traced in these paths to full depth";
    d.withdraw(e.name);
  }
  // Without media rc runs pt's estimator for the surfaces (no caches); with the planner off, the
  // options decide as before the planner.
  cached = (s.media || !in.planner) && !s.path_traced_medium &&
           (c.user_surface_cache || in.force(e.name) == Force::On);
  e.method = cached ? "cache (surface records)" : "path traced";
  if (e.enabled && !cached)
    e.reason += !s.media ? "; path traced: no media, rc runs pt's estimator (no caches)"
                : s.path_traced_medium ? "; path traced: a medium with |g| > cache_max_g needs full-depth paths"
                                       : "; path traced: option surface_cache = 0";
  if (std::isfinite(pilot.surface.predicted_records)) {
    e.numbers["predicted_records"] = pilot.surface.predicted_records;
    e.numbers["camera_rays"] = camera_rays;
    if (e.enabled && cached)
      e.reason += "; cached (heuristic kept): ~" + num(pilot.surface.predicted_records) + " records for " +
                  num(camera_rays) + " camera rays";
  }
  return e;
}

Effect& effect_named(Plan& plan, const std::string& name) {
  return *std::find_if(plan.effects.begin(), plan.effects.end(), [&](const Effect& x) { return x.name == name; });
}

// The budget: the smallest proposed skips first, while the sum of their shares plus twice its
// standard error (independent pilot estimates: the errors add in quadrature) stays below the
// tolerance; the rest are kept. Returns the bound of what is skipped.
double grant_skips(std::vector<SkipCandidate> candidates, double tol, Plan& plan) {
  std::sort(candidates.begin(), candidates.end(), [](const SkipCandidate& a, const SkipCandidate& b) {
    return a.share + 2.0 * a.stderr_ < b.share + 2.0 * b.stderr_;
  });
  double sum = 0.0, var = 0.0, bound = 0.0;
  for (const SkipCandidate& c : candidates) {
    Effect& e = effect_named(plan, c.name);
    const double with = sum + c.share + 2.0 * std::sqrt(var + c.stderr_ * c.stderr_);
    if (with < tol) {
      sum += c.share;
      var += c.stderr_ * c.stderr_;
      bound = with;
      e.reason += " (skipped so far: " + num(bound) + ")";
    } else {
      e.enabled = true;
      e.reason += ", but kept: with it the skips would reach " + num(with) + " >= tolerance";
      e.numbers["kept_by_budget"] = 1;
    }
  }
  return bound;
}

// What rc renders with: the decisions as a typed override of its options.
RcOverride rc_override(const Plan& plan, const RcOptions& rco, int direct_lights, bool surface_cached) {
  auto enabled = [&](const char* name) { return plan.find(name)->enabled; };
  RcOverride ov;
  if (!enabled("ss_lights")) {
    ov.direct_lights = 0;
    ov.ss_lights = 0;
  } else if (direct_lights == 0) {
    ov.ss_lights = 1;
  }
  ov.ss_surfaces = enabled("ss_surfaces") ? 1 : 0;
  ov.ms = enabled("ms") ? 1 : 0;
  if (!enabled("surface_cache")) {
    ov.surface_cache = 0;
    ov.surface_depth = kDirectAtFirstSurface;  // paths stop after the direct light at the first surface
  } else {
    ov.surface_cache = surface_cached ? 1 : 0;
    if (surface_cached && rco.surface_depth < 2) ov.surface_depth = RcOptions().surface_depth;
  }
  return ov;
}

// Samples per record from what the records carry: a component holding a small share of the
// image needs less accurate records (its noise reaches the image times its share; at a fixed cost
// the allocation that minimises the image's variance is linear in the share). smoke_point at
// 128^2: 5.7 s, relMSE 0.000156 with the options' 256/128/512 samples; 2.4 s, 0.000207 at a
// quarter of them.
void plan_record_samples(const RcOptions& rco, bool surface_cached, Plan& plan) {
  struct Samples {
    const char* effect;
    std::optional<int> RcOverride::*option;
    int set;
  };
  for (const Samples& c : {Samples{"ms", &RcOverride::record_samples_ms, rco.record_samples_ms},
                           Samples{"ss_surfaces", &RcOverride::record_samples_surfaces, rco.record_samples_surfaces},
                           Samples{"surface_cache", &RcOverride::record_samples_irradiance, rco.record_samples_irradiance}}) {
    Effect& e = effect_named(plan, c.effect);
    if (!e.enabled || !std::isfinite(e.estimate) || e.estimate <= 0.0) continue;
    if (e.name == "surface_cache" && !surface_cached) continue;
    const int n = record_samples_for(c.set, e.estimate);
    plan.rc.*c.option = n;
    e.numbers["record_samples"] = n;
    e.reason += "; " + num(n) + " samples per record (option " + std::to_string(c.set) + ")";
  }
}

// Records: SH or RGB, the order the renderer will use (cache/sh_convolution.h).
Effect sh_effect(const DeviceScene& scene, const RcOptions& rco, const SceneSurvey& s) {
  std::vector<float> medium_g;
  for (const vrc_medium& m : scene.media) medium_g.push_back(m.g);
  const float anisotropy = max_cached_anisotropy(medium_g, s.cache_max_g);
  const int order = rc_sh_order(anisotropy, rco.sh_order, float(rco.tolerance));
  Effect e;
  e.name = "sh";
  e.enabled = order > 0;
  e.method = order > 0 ? "sh order " + std::to_string(order) : "rgb";
  e.estimate = s.max_cached_g;
  e.numbers["max_abs_g"] = s.max_g;
  e.numbers["cache_max_g"] = s.cache_max_g;
  e.numbers["sh_order"] = order;
  e.reason = !s.media ? "no media: no medium records"
             : anisotropy <= 0.0f ? (s.max_cached_g > 0.0 || !s.path_traced_medium
                                         ? "g = 0: isotropic, direction-free RGB records"
                                         : "no cached medium is anisotropic: direction-free RGB records")
             : order > 0 ? "anisotropic cached media (|g| up to " + num(anisotropy) +
                               "): spherical-harmonic records of order " + std::to_string(order) +
                               ", read toward each query's direction"
                         : "sh_order = -1: RGB records for the camera direction in anisotropic media";
  if (s.path_traced_medium) {
    e.reason += "; |g| > " + num(s.cache_max_g) + " path traced";
    const double asked = rco.cache_max_g;
    if (s.cacheable_g < asked)
      e.reason += " (cache_max_g " + num(asked) + " lowered: " +
                  (rco.sh_order > 0 ? "order-" + std::to_string(rco.sh_order) : "the largest, order-" + std::to_string(ShConvolution::kMaxOrder) + ",") +
                  " records resolve |g| <= " + num(s.cache_max_g) + " at tolerance " + num(rco.tolerance) + ")";
  }
  return e;
}

void pilot_numbers(const Pilot& pilot, Plan& plan) {
  if (pilot.pixels <= 0) return;
  plan.numbers["pilot_image_mean"] = pilot.image_mean;
  plan.numbers["pilot_pt_s"] = pilot.pt_seconds;
  plan.numbers["pilot_camera_pass_s"] = pilot.camera_seconds;
  plan.numbers["pilot_stride"] = pilot.stride;
  plan.numbers["pilot_pixels"] = pilot.pixels;
}

// rc's components, surface records and record kind: pilot, per-component decisions, the skip
// budget, the override rc renders with.
void plan_rc_components(const DeviceScene& scene, const PlanInputs& in, const SceneSurvey& s, Plan& plan) {
  const RcComponents c = rc_components(in.rco, s);
  const PilotOptions po = pilot_options(scene, in, s, c);
  Pilot pilot;
  if (po.ss_lights || po.ss_surfaces || po.ms || po.surface) pilot = run_pilot(scene, po);
  const double camera_rays = double(scene.info().width) * scene.info().height * in.rco.spp;
  Decider d(in);
  plan.effects.push_back(ss_lights_effect(d, pilot, c));
  for (const char* name : {"ss_surfaces", "ms"})
    plan.effects.push_back(indirect_effect(name, d, pilot, c, s, camera_rays));
  bool surface_cached = false;
  plan.effects.push_back(surface_cache_effect(d, pilot, in, c, s, camera_rays, surface_cached));
  plan.numbers["skipped_share_bound"] = grant_skips(d.candidates(), in.tol, plan);
  plan.rc = rc_override(plan, in.rco, c.direct_lights, surface_cached);
  if (in.planner && in.rco.record_samples_auto != 0) plan_record_samples(in.rco, surface_cached, plan);
  plan.effects.push_back(sh_effect(scene, in.rco, s));
  pilot_numbers(pilot, plan);
}

}  // namespace

int record_samples_for(int set, double share) {
  const double f = std::clamp(share / kRecordShareFull, 1.0 / 16.0, 1.0);
  return int(std::max(std::lround(double(set) * f), std::min(16L, long(set))));
}

PlannedScene make_plan(const std::shared_ptr<Device>& device, const std::shared_ptr<const DeviceScene>& committed,
                       const std::string& integrator, const OptionMap& options,
                       const std::map<std::string, Force>& forces) {
  const auto start = std::chrono::steady_clock::now();
  const PlanInputs in = read_inputs(integrator, options, forces);
  PlannedScene out;
  Plan& plan = out.plan;
  plan.tolerance = in.tol;
  out.scene = plan_lights(device, committed, in, plan);
  const DeviceScene& scene = *out.scene;
  const SceneSurvey s = survey(scene, in);
  plan.effects.push_back(transmittance_effect(scene, in, s.media));
  if (in.rc)
    plan_rc_components(scene, in, s, plan);
  else
    plan_unplanned_components(s, *in.entry, plan);
  plan.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace vrc
