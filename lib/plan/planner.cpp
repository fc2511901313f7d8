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

}  // namespace

int record_samples_for(int set, double share) {
  const double f = std::clamp(share / kRecordShareFull, 1.0 / 16.0, 1.0);
  return int(std::max(std::lround(double(set) * f), std::min(16L, long(set))));
}

PlannedScene make_plan(const std::shared_ptr<Device>& device, const std::shared_ptr<const DeviceScene>& committed,
                       const std::string& integrator, const OptionMap& options,
                       const std::map<std::string, Force>& forces) {
  const auto start = std::chrono::steady_clock::now();
  PlannedScene out;
  out.scene = committed;
  Plan& plan = out.plan;
  // An integrator without the planner's options (none yet besides pt and rc) gets only the forces.
  auto option = [&](const char* name, double fallback) {
    auto it = options.find(name);
    return it == options.end() ? fallback : it->second;
  };
  plan.tolerance = option("plan_tolerance", 0.01);
  // rc's decisions read its options once, typed (render/options.h); unused for the others.
  const RcOptions rco = RcOptions::from(options);
  const bool planner = option("planner", 0) != 0;
  const IntegratorEntry& entry = integrator_entry(integrator);
  const bool rc = entry.plans_components;
  const uint32_t seed = uint32_t(int(option("seed", 0)));
  const double tol = plan.tolerance;

  // ---- lights: reach walks -----------------------------------------------------------------
  const int kWalks = 256, kBounces = 8;
  std::vector<LightReach> reach = planner ? light_reach(*committed, kWalks, kBounces, seed)
                                          : light_reach(*committed, 0, 0, seed);
  for (const auto& [name, f] : forces) {
    int light = -1;
    require(parse_effect_name(name, light), "unknown effect '" + name +
                                                "' to force (ss_lights, ss_surfaces, ms, surface_cache, light:N)");
    require(light < 0 || light < int(reach.size()),
            "cannot force '" + name + "': the scene has " + std::to_string(reach.size()) + " light(s)");
    require(rc || light >= 0, "cannot force '" + name + "' for integrator '" + integrator + "' (only lights)");
  }
  for (size_t i = 0; i < reach.size(); ++i) {
    const LightReach& r = reach[i];
    Effect e;
    e.name = "light:" + std::to_string(i);
    e.method = r.label;
    e.estimate = r.tested && r.vertices > 0 ? double(r.seen) / r.vertices : NAN;
    e.numbers["walk_vertices"] = r.vertices;
    e.numbers["vertices_seeing_camera"] = r.seen;
    e.numbers["walks_leaving_scene"] = r.escaped;
    const Force f = force_of(forces, e.name);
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
      e.reason = "shut in: none of " + std::to_string(r.vertices) + " walk vertices (" + std::to_string(kWalks) +
                 " walks, " + std::to_string(kBounces) + " bounces) sees the camera, none leaves the scene";
    }
    if (!e.enabled) (r.scene_light >= 0 ? plan.dropped_lights : plan.dropped_area_meshes).push_back(
        r.scene_light >= 0 ? r.scene_light : r.mesh);
    plan.effects.push_back(e);
  }
  if (!plan.dropped_lights.empty() || !plan.dropped_area_meshes.empty())
    out.scene = without_lights(device, *committed, plan.dropped_lights, plan.dropped_area_meshes);
  const DeviceScene& scene = *out.scene;

  // ---- what the scene holds ----------------------------------------------------------------
  const bool lights = scene.info().light_count > 0;
  // What rc caches: cache_max_g lowered to what its records resolve (cache/sh_convolution.h).
  const double cacheable_g = rc ? cacheable_max_g(rco.cache_max_g, rco.sh_order, rco.tolerance) : 2.0;
  const float cache_max_g = float(cacheable_g);
  double max_medium_albedo = 0.0, max_g = 0.0, max_cached_g = 0.0;
  bool scattering = false, path_traced_medium = false;
  // rc's caches hold the media its split caches (shared/cache_split.h); the others are path traced.
  const fp64::vrc_cache_split eye = fp64::vrc_cache_split_make(VRC_SPLIT_CAMERA, cache_max_g);
  for (const vrc_medium& m : scene.media) {
    const vec3 st = v3(m.sigma_t), ss = v3(m.sigma_s);
    for (int c = 0; c < 3; ++c)
      if (st[c] > 0.0f) max_medium_albedo = std::max(max_medium_albedo, double(ss[c] / st[c]));
    scattering |= max_component(ss) > 0.0f;
    max_g = std::max(max_g, double(std::fabs(m.g)));
    if (!fp64::vrc_split_caches_medium(eye, m.g))
      path_traced_medium = true;
    else
      max_cached_g = std::max(max_cached_g, double(std::fabs(m.g)));
  }
  double max_surface_albedo = 0.0;
  for (const Mesh& mesh : scene.scene().meshes)
    if (mesh.material >= 0)
      max_surface_albedo = std::max(max_surface_albedo, double(max_component(scene.scene().materials[size_t(mesh.material)].albedo)));
  const bool media = !scene.media.empty();

  {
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
                  "grids by them (option light_volumes " + std::to_string(rc ? rco.light_volumes : 0) + ")";
    }
    plan.effects.push_back(e);
  }

  if (!rc) {
    // pt is the reference: it skips only what is exactly zero.
    for (const char* name : {"ss_lights", "ss_surfaces", "ms"}) {
      Effect e;
      e.name = name;
      // Without a medium pt's paths do no medium work; otherwise it traces everything, and a zero
      // is only reported.
      const bool none = !media;
      const bool zero = none || !scattering || !lights || (e.name == "ss_surfaces" && max_surface_albedo <= 0.0);
      e.enabled = !none;
      e.method = none ? "none" : entry.component_method;
      e.estimate = zero ? 0.0 : NAN;
      e.reason = none ? "no media" : !scattering ? "exactly 0: no medium scatters (traced anyway)"
                 : !lights ? "exactly 0: no lights (traced anyway)"
                 : zero ? "exactly 0: black surfaces reflect nothing (traced anyway)"
                                      : entry.component_reason;
      plan.effects.push_back(e);
    }
    plan.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return out;
  }

  // ---- rc: the components ------------------------------------------------------------------
  const int direct_lights = rco.direct_lights;
  const bool user_ss_lights = direct_lights > 0 || rco.ss_lights != 0;
  const bool user_ss_surfaces = rco.ss_surfaces != 0, user_ms = rco.ms != 0;
  const bool user_surface_cache = rco.surface_cache != 0 && rco.surface_depth >= 2;

  const char* zero_ss = !media ? "no media" : !scattering ? "no medium scatters" : !lights ? "no lights" : nullptr;
  const char* zero_ssurf = zero_ss ? zero_ss : max_surface_albedo <= 0.0 ? "black surfaces: nothing reflects" : nullptr;
  const char* zero_ms = zero_ss ? zero_ss : max_medium_albedo <= 0.0 ? "media absorb only" : nullptr;
  const char* zero_surf = !lights ? "no lights" : max_surface_albedo <= 0.0 ? "black surfaces: nothing reflects" : nullptr;

  auto wanted = [&](const char* name, const char* zero, bool user) {
    const Force f = force_of(forces, name);
    return planner && !zero && (f == Force::On || (f == Force::Auto && user));
  };
  PilotOptions po;
  po.seed = seed;
  po.points_per_ray = rco.march_points;
  po.cache_max_g = cache_max_g;
  po.ss_lights = wanted("ss_lights", zero_ss, user_ss_lights);
  po.ss_surfaces = wanted("ss_surfaces", zero_ssurf, user_ss_surfaces);
  po.ms = wanted("ms", zero_ms, user_ms);
  po.surface = wanted("surface_cache", zero_surf, true);
  po.radius_scale = float(rco.radius_scale);
  po.surface_radius_scale = float(rco.surface_radius_scale);
  {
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
  }
  Pilot pilot;
  if (po.ss_lights || po.ss_surfaces || po.ms || po.surface) pilot = run_pilot(scene, po);
  const double camera_rays = double(scene.info().width) * scene.info().height * rco.spp;

  // Skips the pilot proposes: (effect, share, standard error). They are granted below while the
  // upper bound of their sum stays under the tolerance, so that everything skipped together
  // matters less than it.
  struct Candidate { std::string name; double share, stderr_; };
  std::vector<Candidate> candidates;
  // Force, then the user's switch, then the planner's threshold on the pilot share.
  auto decide = [&](Effect& e, const PilotShare& s, const char* zero, bool user, const std::string& user_off) {
    const Force f = force_of(forces, e.name);
    if (s.measured) {
      e.estimate = s.share;
      e.numbers["stderr"] = s.stderr_;
      e.numbers["pilot_points"] = s.points;
      e.numbers["pilot_samples"] = s.samples;
      e.numbers["pilot_kernel_s"] = s.seconds;
      if (std::isfinite(s.ns_per_sample)) e.numbers["ns_per_sample"] = s.ns_per_sample;
    } else {
      e.estimate = zero ? 0.0 : NAN;
    }
    std::string why;
    if (f != Force::Auto) {
      e.enabled = f == Force::On;
      why = std::string("forced ") + (e.enabled ? "on" : "off");
    } else if (!user) {
      e.enabled = false;
      why = "off by option " + user_off;
    } else if (!planner) {
      e.enabled = true;
      why = "planner off";
    } else if (zero) {
      e.enabled = false;
      why = std::string(zero) + ": exactly 0";
    } else {
      const double upper = s.share + 2.0 * s.stderr_;
      e.enabled = !(upper < tol);
      if (!e.enabled) candidates.push_back({e.name, s.share, s.stderr_});
      why = "share " + num(s.share) + " +- " + num(s.stderr_) + " of the image (pilot: " + std::to_string(s.points) +
            " points x " + std::to_string(s.samples) + ")" + (e.enabled ? " >= " : " < ") + "tolerance " + num(tol);
    }
    e.reason = why;
  };

  {  // single scattering from the lights
    Effect e;
    e.name = "ss_lights";
    decide(e, pilot.ss_lights, zero_ss, user_ss_lights, "direct_lights = 0, ss_lights = 0");
    e.method = direct_lights > 0 ? "direct (" + std::to_string(direct_lights) + " connections per camera segment)"
                                 : "cache (ss_lights records)";
    if (e.enabled && direct_lights > 0)
      e.reason += "; direct (heuristic kept, docs/rc.md: a light connection costs less than a cache lookup)";
    plan.effects.push_back(e);
  }
  // The indirect cache: its predicted records against the camera rays it serves (the cost model:
  // at equal samples per estimate, the cache evaluates records, direct evaluation one per ray).
  const double records = std::max(std::isfinite(pilot.ms.predicted_records) ? pilot.ms.predicted_records : 0.0,
                                  std::isfinite(pilot.ss_surfaces.predicted_records) ? pilot.ss_surfaces.predicted_records : 0.0);
  auto indirect_method = [&](Effect& e) {
    e.method = path_traced_medium ? "cache; path traced where |g| > cache_max_g" : "cache (indirect records)";
    if (records > 0.0) {
      e.numbers["predicted_records"] = records;
      e.numbers["camera_rays"] = camera_rays;
      if (e.enabled)
        e.reason += "; cached (heuristic kept): ~" + num(records) + " records for " + num(camera_rays) + " camera rays";
    }
  };
  for (const char* name : {"ss_surfaces", "ms"}) {
    Effect e;
    e.name = name;
    const bool ms = e.name == "ms";
    decide(e, ms ? pilot.ms : pilot.ss_surfaces, ms ? zero_ms : zero_ssurf, ms ? user_ms : user_ss_surfaces,
           ms ? "ms = 0" : "ss_surfaces = 0");
    if (ms && media) {
      // In power, each scattering order is at most albedo x the one before it (the rest is absorbed or
      // escapes), so multiple scattering is at most a / (1 - a) of single scattering.
      const double a = std::min(max_medium_albedo, 0.999999);
      e.numbers["max_albedo"] = max_medium_albedo;
      e.numbers["albedo_bound_ms_over_ss"] = a / (1.0 - a);
    }
    indirect_method(e);
    plan.effects.push_back(e);
  }
  bool surface_cached = false;
  {  // the indirect light at the first surfaces
    Effect e;
    e.name = "surface_cache";
    decide(e, pilot.surface, zero_surf, true, "");
    if (path_traced_medium && !e.enabled && force_of(forces, e.name) == Force::Auto) {
      // Its paths also carry the path-traced media's scattering: stopping them at the first surface
      // would cut that, which the pilot (cached media only) does not see.
      e.enabled = true;
      e.reason += "; kept: a medium with |g| > cache_max_g is path traced in these paths to full depth";
      candidates.erase(std::remove_if(candidates.begin(), candidates.end(),
                                      [](const Candidate& c) { return c.name == "surface_cache"; }),
                       candidates.end());
    }
    // Without media rc runs pt's estimator for the surfaces (no caches); with the planner off, the
    // options decide as before the planner.
    const bool cached = (media || !planner) && !path_traced_medium &&
                        (user_surface_cache || force_of(forces, e.name) == Force::On);
    e.method = cached ? "cache (surface records)" : "path traced";
    if (e.enabled && !cached)
      e.reason += !media ? "; path traced: no media, rc runs pt's estimator (no caches)"
                  : path_traced_medium ? "; path traced: a medium with |g| > cache_max_g needs full-depth paths"
                                       : "; path traced: option surface_cache = 0";
    if (std::isfinite(pilot.surface.predicted_records)) {
      e.numbers["predicted_records"] = pilot.surface.predicted_records;
      e.numbers["camera_rays"] = camera_rays;
      if (e.enabled && cached)
        e.reason += "; cached (heuristic kept): ~" + num(pilot.surface.predicted_records) + " records for " +
                    num(camera_rays) + " camera rays";
    }
    plan.effects.push_back(e);
    surface_cached = cached;
  }
  // The budget: the smallest proposed skips first, while the sum of their shares plus twice its
  // standard error (independent pilot estimates: the errors add in quadrature) stays below the
  // tolerance; the rest are kept.
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
    return a.share + 2.0 * a.stderr_ < b.share + 2.0 * b.stderr_;
  });
  double sum = 0.0, var = 0.0, bound = 0.0;
  for (const Candidate& c : candidates) {
    Effect& e = *std::find_if(plan.effects.begin(), plan.effects.end(), [&](const Effect& x) { return x.name == c.name; });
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
  plan.numbers["skipped_share_bound"] = bound;
  // What the integrator renders with.
  auto enabled = [&](const char* name) { return plan.find(name)->enabled; };
  RcOverride& ov = plan.rc;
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
  // Samples per record from what the records carry: a component holding a small share of the
  // image needs less accurate records (its noise reaches the image times its share; at a fixed cost
  // the allocation that minimises the image's variance is linear in the share). smoke_point at
  // 128^2: 5.7 s, relMSE 0.000156 with the options' 256/128/512 samples; 2.4 s, 0.000207 at a
  // quarter of them.
  if (rc && planner && rco.record_samples_auto != 0) {
    struct Samples {
      const char* effect;
      std::optional<int> RcOverride::*option;
      int set;
    };
    for (const Samples& c : {Samples{"ms", &RcOverride::record_samples_ms, rco.record_samples_ms},
                             Samples{"ss_surfaces", &RcOverride::record_samples_surfaces, rco.record_samples_surfaces},
                             Samples{"surface_cache", &RcOverride::record_samples_irradiance, rco.record_samples_irradiance}}) {
      Effect& e = *std::find_if(plan.effects.begin(), plan.effects.end(), [&](const Effect& x) { return x.name == c.effect; });
      if (!e.enabled || !std::isfinite(e.estimate) || e.estimate <= 0.0) continue;
      if (e.name == "surface_cache" && !surface_cached) continue;
      const int n = record_samples_for(c.set, e.estimate);
      ov.*c.option = n;
      e.numbers["record_samples"] = n;
      e.reason += "; " + num(n) + " samples per record (option " + std::to_string(c.set) + ")";
    }
  }
  {  // records: SH or RGB, the order the renderer will use (cache/sh_convolution.h)
    std::vector<float> medium_g;
    for (const vrc_medium& m : scene.media) medium_g.push_back(m.g);
    const float anisotropy = max_cached_anisotropy(medium_g, cache_max_g);
    const int order = rc_sh_order(anisotropy, rco.sh_order, float(rco.tolerance));
    Effect e;
    e.name = "sh";
    e.enabled = order > 0;
    e.method = order > 0 ? "sh order " + std::to_string(order) : "rgb";
    e.estimate = max_cached_g;
    e.numbers["max_abs_g"] = max_g;
    e.numbers["cache_max_g"] = cache_max_g;
    e.numbers["sh_order"] = order;
    e.reason = !media ? "no media: no medium records"
               : anisotropy <= 0.0f ? (max_cached_g > 0.0 || !path_traced_medium
                                           ? "g = 0: isotropic, direction-free RGB records"
                                           : "no cached medium is anisotropic: direction-free RGB records")
               : order > 0 ? "anisotropic cached media (|g| up to " + num(anisotropy) +
                                 "): spherical-harmonic records of order " + std::to_string(order) +
                                 ", read toward each query's direction"
                           : "sh_order = -1: RGB records for the camera direction in anisotropic media";
    if (path_traced_medium) {
      e.reason += "; |g| > " + num(cache_max_g) + " path traced";
      const double asked = rco.cache_max_g;
      if (cacheable_g < asked)
        e.reason += " (cache_max_g " + num(asked) + " lowered: " +
                    (rco.sh_order > 0 ? "order-" + std::to_string(rco.sh_order) : "the largest, order-" + std::to_string(ShConvolution::kMaxOrder) + ",") +
                    " records resolve |g| <= " + num(cache_max_g) + " at tolerance " + num(rco.tolerance) + ")";
    }
    plan.effects.push_back(e);
  }
  if (pilot.pixels > 0) {
    plan.numbers["pilot_image_mean"] = pilot.image_mean;
    plan.numbers["pilot_pt_s"] = pilot.pt_seconds;
    plan.numbers["pilot_camera_pass_s"] = pilot.camera_seconds;
    plan.numbers["pilot_stride"] = pilot.stride;
    plan.numbers["pilot_pixels"] = pilot.pixels;
  }
  plan.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace vrc
