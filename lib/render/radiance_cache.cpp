#include "render/radiance_cache.h"

#include <algorithm>
#include <cstring>
#include <functional>
#include <memory>
#include <chrono>
#include <cmath>
#include "core/error.h"
#include "cache/record_cache.h"
#include "cache/sh_convolution.h"
#include "geometry/surface_occlusion.h"
#include "math/fp64.h"  // fp64::vrc_hg_is_isotropic
#include "render/camera_pass.h"
#include "render/components.h"
#include "render/single_scatter.h"
#include "render/wave_scheduler.h"
#include "render/surface_irradiance.h"
#include "render/world_radius.h"
#include "scene/device_scene.h"
#include "shared/streams.h"

namespace vrc {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
vec3 v3(const cl_float4& v) { return vec3(v.s[0], v.s[1], v.s[2]); }

// Debug view: every record's centre (red) and valid radius (green circle) projected into the image.
std::vector<float> record_view(const DeviceScene& scene, const std::vector<const RecordCache*>& caches) {
  const vrc_scene_info& info = scene.info();
  const int W = info.width, H = info.height;
  std::vector<float> img(3 * size_t(W) * H, 0.0f);
  const vec3 o = v3(info.cam_origin), f = v3(info.cam_forward), r = v3(info.cam_right), u = v3(info.cam_up);
  const float rr = dot(r, r), uu = dot(u, u), pixel_angle = 2.0f * std::sqrt(rr) / float(W);
  auto plot = [&](int x, int y, int c, float v) {
    if (x >= 0 && x < W && y >= 0 && y < H) img[3 * (size_t(y) * W + x) + c] = std::max(img[3 * (size_t(y) * W + x) + c], v);
  };
  for (const RecordCache* cache : caches) {
    for (const CacheRecord& rec : cache->records()) {
      vec3 v = rec.position - o;
      float z = dot(v, f);
      if (z <= 0.0f) continue;
      float sx = dot(v, r) / (rr * z), sy = dot(v, u) / (uu * z);
      float px = 0.5f * (sx + 1.0f) * W, py = 0.5f * (1.0f - sy) * H;
      float rad = rec.radius / (z * pixel_angle);
      int steps = std::clamp(int(6.3f * rad), 8, 2048);
      for (int k = 0; k < steps; ++k) {
        float a = 6.2831853f * float(k) / float(steps);
        plot(int(px + rad * std::cos(a)), int(py + rad * std::sin(a)), 1, 0.5f);
      }
      plot(int(px), int(py), 0, 1.0f);
    }
  }
  return img;
}

// Debug view: mean number of records covering the march points of each pixel, as a blue-to-red ramp
// scaled to the largest pixel value (the scale is in the stats: cache.heatmap_max).
std::vector<float> heat_view(const std::vector<double>& per_pixel, double max_value) {
  std::vector<float> img(3 * per_pixel.size());
  for (size_t i = 0; i < per_pixel.size(); ++i) {
    float t = max_value > 0 ? float(per_pixel[i] / max_value) : 0.0f;
    img[3 * i] = t;
    img[3 * i + 1] = 4.0f * t * (1.0f - t);
    img[3 * i + 2] = 1.0f - t;
  }
  return img;
}

}  // namespace

RadianceCacheIntegrator::RadianceCacheIntegrator(Device& device) : device_(device), surface_(device) {}

namespace {

// The samples that the records of a cache of Monte Carlo estimates hold at least in all, when they
// are few (WaveOptions::min_total_samples).
constexpr double kRecordSamplesInAll = 262144.0;

// One cache of the media: the registry's components it holds (render/components.h), summed at the
// same records, and how its records are made (ARCHITECTURE.md section 2: different frequency
// content, different sparsity).
struct MediumCache {
  std::string name;  // its stats key: the component's name, or "indirect" for several
  uint32_t stream;   // its waves' random stream (shared/streams.h)
  bool enabled;
  float tolerance;
  int samples;
  RadiusMetric metric;
  bool probe_boundaries;  // shrink radii at shadow/emission boundaries (the Metric radius policy)
  bool diffuse;           // world-space radii from the diffusion length (the Diffusion radius policy)
  std::vector<const Component*> parts;
};

// Evaluates a cache's batch: each part at its own sample count (rc's option), the parts summed.
void evaluate_parts(const std::vector<const Component*>& parts, const RcOptions& opt, const DeviceScene& scene,
                    InScatterBatch& b, float* v, float* g, float* m) {
  // Spherical-harmonic records get their gradients from their neighbours (fit_gradients) and no
  // kernel gradient at all: at order L it would be 3 (L + 1)^2 vectors per sample.
  if (b.sh_order > 0) g = nullptr;
  for (size_t p = 0; p < parts.size(); ++p) {
    b.samples = opt.*parts[p]->samples;
    if (p == 0) {
      parts[p]->launch(scene, b, v, g, m);
      continue;
    }
    const size_t n = b.count, K = size_t(b.sh_order + 1) * size_t(b.sh_order + 1);
    std::vector<float> v2(3 * K * n), g2(g ? 9 * K * n : 0), m2(kMetricFloats * n);
    parts[p]->launch(scene, b, v2.data(), g ? g2.data() : nullptr, m2.data());
    for (size_t i = 0; i < v2.size(); ++i) v[i] += v2[i];
    for (size_t i = 0; i < g2.size(); ++i) g[i] += g2[i];
    if (m)
      for (size_t i = 0; i < kMetricFloats * n; ++i) m[i] += m2[i];
  }
}

}  // namespace

void RadianceCacheIntegrator::render(const DeviceScene& scene, const OptionMap& options,
                                     const ProgressFn& progress, std::vector<float>& rgb, RenderStats& stats) {
  const RcOptions opt = RcOptions::from(options);  // read once (render/options.h)
  auto start = Clock::now();
  const vrc_scene_info& info = scene.info();
  const size_t pixels = size_t(info.width) * info.height;
  const int spp = opt.spp;
  const uint32_t seed = uint32_t(opt.seed);
  auto check_cancel = [&](double p) {
    if (progress && !progress(p)) fail(VRC_ERROR_CANCELLED, "render cancelled by the progress callback");
  };
  // Progress moves with the work, counted in paths, the unit every stage costs about the same in
  // (examples/scenes/fog.json: 2.8 us a surface-term path, 3.1 us a surface-record path): the
  // surface term's pixels x surface_spp, then each cache's records x their samples. A cache's
  // records are known only when its waves end: the records still to come are guessed at 1,024
  // (a first wave of 512 and a second of 1,024) less those made, or after each wave at twice it
  // if it was full (waves double while misses abound), else at half of it (the gaps are closing),
  // whichever is more; until the camera pass the caches are guessed to cost as much as the
  // surface term. Never moves back.
  const double surface_paths = double(pixels) * double(opt.surface_spp > 0 ? opt.surface_spp : 16 * spp);
  std::vector<double> cache_left(1, surface_paths), cache_done(1, 0.0);  // paths, per cache that runs
  std::vector<char> cache_finished(1, 0);
  double surface_done = 0.0, reported = 0.0;
  auto report = [&]() {
    double total = surface_paths, done = surface_done;
    for (size_t c = 0; c < cache_left.size(); ++c) {
      total += cache_done[c] + (cache_finished[c] ? 0.0 : cache_left[c]);
      done += cache_done[c];
    }
    reported = std::max(reported, std::min(0.99, done / total));
    check_cancel(reported);
  };

  // Surface term: every path whose first interaction from the eye is at a surface (media before it
  // only attenuate), path traced at its own sample count; surface_depth limits its interactions
  // (1: emission and direct light at the first surface only). With the gather on, the light that
  // isotropic media scatter onto those first surfaces is left out here and read from the caches
  // instead (the gather rays of the camera pass).
  // The surface cache (on by default): at the first surface a camera ray meets, the light that
  // interacted at least once after leaving its emitter comes from records on the surfaces
  // (render/surface_irradiance.h), so the surface term's paths stop after the direct light there
  // (surface_depth 1) and need no gather. Off where a medium is path traced (|g| > cache_max_g):
  // its paths need their full depth.
  bool surface_cache = opt.surface_cache != 0 && opt.surface_depth >= 2;
  for (const vrc_medium& m : scene.media) surface_cache &= std::fabs(m.g) <= float(opt.cache_max_g);
  const int surface_depth = surface_cache ? 1 : opt.surface_depth;
  const int gather_rays = surface_depth >= 2 ? opt.gather_rays : 0;
  // Records in cached anisotropic media hold the incident radiance in spherical harmonics
  // (cache/sh_convolution.h), read toward each query's own direction: camera and gather rays alike.
  // Scenes whose cached media are all isotropic keep RGB records.
  const float cache_max_g = float(opt.cache_max_g);
  std::vector<float> medium_g;
  for (const vrc_medium& m : scene.media) medium_g.push_back(m.g);
  const int sh_order = rc_sh_order(max_cached_anisotropy(medium_g, cache_max_g), opt.sh_order,
                                   float(opt.tolerance));
  std::unique_ptr<ShConvolution> sh;
  if (sh_order > 0) sh = std::make_unique<ShConvolution>(sh_order, medium_g);
  // Single scattering from the lights along the camera (and gather) segments: a light connection
  // per sample costs less than a cache lookup, and a point light's 1/r^2 peak defeats
  // extrapolation. So the surface term's paths evaluate it directly (direct_lights connections per
  // segment: equiangular and distance sampling, kernels/pt.cl), and the ss_lights cache runs only
  // when direct_lights is 0.
  const bool direct_lights = opt.direct_lights != 0;
  const PathTraceParams surface_params =
      surface_term_params(opt.spp, opt.surface_spp, opt.seed, opt.rr_depth, opt.direct_lights, surface_depth,
                          gather_rays > 0 ? (sh ? 3 : 2) : 1, opt.cache_max_g);
  PathTraceParams surface_run = surface_params;
  surface_run.light_volumes = opt.light_volumes != 0;
  RenderStats surface_stats;
  std::vector<float> surface;
  auto t0 = Clock::now();
  surface_.trace(scene, surface_run, progress ? ProgressFn([&](double p) {
    surface_done = p * surface_paths;
    report();
    return true;
  }) : ProgressFn(), surface, surface_stats);
  stats.extra["time.surface"] = seconds_since(t0);

  // Camera pass: march points along every camera ray.
  t0 = Clock::now();
  CameraPassOptions cp;
  cp.spp = spp;
  cp.seed = seed;
  cp.points_per_ray = opt.march_points;
  cp.gather_points_per_ray = opt.gather_march_points;
  cp.max_g = float(opt.cache_max_g);
  cp.gather_rays = gather_rays;
  cp.gather_anisotropic = sh != nullptr;
  std::vector<SurfacePoint> surface_points;
  std::vector<MarchPoint> march = camera_pass(scene, cp, surface_cache ? &surface_points : nullptr);
  std::vector<CacheQuery> queries(march.size());
  for (size_t i = 0; i < march.size(); ++i)
    queries[i] = {march[i].position, march[i].direction, march[i].depth, march[i].medium};
  stats.extra["time.camera_pass"] = seconds_since(t0);

  // The caches of the media, from the component registry: a component whose records extrapolate
  // (ss_lights) has its own, with the single-scattering metric's radii; it runs only when the
  // surface term does not evaluate it directly (direct_lights = 0). The noisy components get
  // world-space radii independent of their samples (render/world_radius.h). With both on they
  // share one cache ("indirect": their sum at the same records, with multiple scattering's radius):
  // they would get nearly the same records anyway, and one cache halves the lookups, waves and fits.
  const RadiusMetric metric = opt.metric == 1 ? RadiusMetric::First : RadiusMetric::Second;
  std::vector<MediumCache> medium_caches;
  MediumCache noisy{"", VRC_STREAM_RC_INDIRECT, false, 0.0f, 0, RadiusMetric::Fixed, false, false, {}};
  for (const Component& c : components()) {
    const bool on = opt.*c.enabled != 0;
    if (c.records == RecordModel::Extrapolated) {
      medium_caches.push_back({c.name, c.rc_stream, on && !(c.direct_in_surface_term && direct_lights),
                               float(opt.tolerance), opt.*c.samples, metric, c.radius == RadiusPolicy::Metric, false,
                               {&c}});
    } else if (on) {
      noisy.name = noisy.parts.empty() ? c.name : "indirect";
      noisy.stream = c.rc_stream;
      noisy.enabled = true;
      noisy.samples = opt.*c.samples;
      noisy.diffuse |= c.radius == RadiusPolicy::Diffusion;
      noisy.parts.push_back(&c);
    }
  }
  if (noisy.enabled) medium_caches.push_back(noisy);
  // The progress guesses: every cache that runs (the media's, then the surfaces').
  std::vector<double> record_paths;  // samples a record, per cache
  for (const MediumCache& c : medium_caches) {
    if (!c.enabled) continue;
    double n = 0.0;
    for (const Component* part : c.parts) n += opt.*part->samples;
    record_paths.push_back(n);
  }
  if (surface_cache && !surface_points.empty()) record_paths.push_back(opt.record_samples_irradiance);
  cache_left.assign(record_paths.size(), 0.0);
  cache_done.assign(record_paths.size(), 0.0);
  cache_finished.assign(record_paths.size(), 0);
  for (size_t c = 0; c < record_paths.size(); ++c) cache_left[c] = 1024.0 * record_paths[c];
  size_t running = 0;  // the cache whose waves run
  report();
  // After wave `launch` of the running cache, of `records` records.
  auto wave_done = [&](size_t records, int launch) {
    const WaveOptions defaults;
    const size_t full = std::min(defaults.max_wave, defaults.first_wave << std::min(launch, 20));
    cache_done[running] += double(records) * record_paths[running];
    cache_left[running] = std::max(1024.0 * record_paths[running] - cache_done[running],
                                   (records >= full ? 2.0 : 0.5) * double(records) * record_paths[running]);
    report();
  };

  RadiusLimits limits;
  limits.min_world = float(opt.min_radius);
  limits.max_world = float(opt.max_radius);
  limits.min_px = float(opt.min_radius_px);
  limits.max_px = float(opt.max_radius_px);
  limits.pixel_angle = 2.0f * std::sqrt(dot(v3(info.cam_right), v3(info.cam_right))) / float(info.width);
  bool anisotropic = false;
  for (const vrc_medium& m : scene.media) anisotropic |= !fp64::vrc_hg_is_isotropic(m.g);
  auto wave_points = [](const std::vector<CacheQuery>& at) {
    std::vector<float> points(3 * at.size());
    for (size_t i = 0; i < at.size(); ++i)
      for (int k = 0; k < 3; ++k) points[3 * i + k] = at[i].position[k];
    return points;
  };
  const vec3 lo = v3(info.bounds_lo), hi = v3(info.bounds_hi);
  SurfaceOcclusion occlusion(scene);
  std::vector<vec3> ls(queries.size(), vec3(0.0f));
  std::vector<int> cov(queries.size(), 0);  // records blended per query, all caches
  std::vector<std::unique_ptr<RecordCache>> caches;
  uint64_t key = scene.content_hash();
  for (const auto& [name, value] : options) {
    if (name == "seed") continue;  // a new seed adds new records' samples, the kept ones stay valid
    for (char ch : name) key = (key ^ uint8_t(ch)) * 1099511628211ull;
    uint64_t bits;
    std::memcpy(&bits, &value, sizeof(bits));
    key = (key ^ bits) * 1099511628211ull;
  }
  // Records toward the camera ray (RGB records in anisotropic media: sh_order -1, or the ss_lights
  // cache) serve no other camera; spherical-harmonic and isotropic records serve any.
  bool rgb_records = !sh;  // a cache whose kernels do not project onto spherical harmonics
  for (const MediumCache& c : medium_caches)
    for (const Component* part : c.parts) rgb_records |= c.enabled && !part->projects_sh;
  const bool camera_records = anisotropic && rgb_records;
  const bool reuse = opt.reuse_cache != 0 && !camera_records && key == kept_key_;
  if (!reuse) kept_.clear();
  size_t reused_records = 0;
  // The cache of the next component: the kept one in the same slot, or a new one.
  auto next_cache = [&]() -> RecordCache& {
    const size_t slot = caches.size();
    if (reuse && slot < kept_.size() && kept_[slot]) {
      reused_records += kept_[slot]->size();
      caches.push_back(std::move(kept_[slot]));
    } else {
      caches.push_back(std::make_unique<RecordCache>(lo, hi));
    }
    return *caches.back();
  };
  WaveStats total;
  int component_index = 0, waves = 0;
  // A fresh random stream per cache and wave, the same every run.
  auto wave_seed = [&](uint32_t cache_stream, int wave) {
    return (seed * 0x9E3779B9u + uint32_t(wave)) * 0x85EBCA6Bu + cache_stream;
  };
  // The caches whose records are Monte Carlo estimates (the noisy media components, the surfaces):
  // constant-valued records whose gradients are fitted to their neighbours, radii in world space.
  auto world_space = [&](WaveOptions& wo) {
    wo.constant = true;
    wo.fit_reach = float(opt.fit_reach);
    // Their radii are world-space lengths of the scene; a cap in pixels would tie their number to
    // the resolution again (only the lower pixel limit stays: sub-pixel records are waste).
    wo.limits.max_px = 1e30f;
    // A thin medium lit from afar has no length of its own below the scene's: a record covers at
    // most a tenth of the scene, so that it has neighbours to fit its gradient to (with a quarter,
    // camera_in_fog got 17 records and +1.4 %; with a tenth 135 and -0.1 %).
    wo.limits.max_world = std::min(wo.limits.max_world, 0.1f * max_component(hi - lo));
  };
  auto account = [&](const std::string& name, const RecordCache& cache, const WaveStats& ws) {
    stats.extra["cache.records." + name] = double(cache.size());
    stats.extra["cache.component_waves." + name] = ws.waves;
    if (ws.extra_passes > 0) stats.extra["cache.extra_passes." + name] = ws.extra_passes;
    if (ws.records_error >= 0) stats.extra["cache.records_error." + name] = ws.records_error;
    stats.extra["time.components." + name] = ws.kernel_s + ws.insert_s + ws.lookup_s;
    total.kernel_s += ws.kernel_s;
    total.insert_s += ws.insert_s;
    total.lookup_s += ws.lookup_s;
    waves += ws.waves;
  };
  for (const MediumCache& comp : medium_caches) {
    ++component_index;
    if (!comp.enabled) continue;
    WaveOptions wo;
    wo.tolerance = comp.tolerance;
    wo.metric = comp.metric;
    wo.limits = limits;
    if (comp.metric == RadiusMetric::Fixed) world_space(wo);  // the noisy components
    // The noisy components' kernels project onto spherical harmonics; ss_lights (ss.cl, only with
    // direct_lights = 0) keeps the radiance toward the camera ray.
    if (comp.metric == RadiusMetric::Fixed) wo.sh = sh.get();
    if (comp.metric == RadiusMetric::Fixed) {  // few records: more samples each (WaveOptions)
      wo.min_total_samples = kRecordSamplesInAll;
      int per_record = 0;
      for (const Component* part : comp.parts) per_record += opt.*part->samples;
      wo.samples_per_record = per_record;
    }
    // RGB records hold the radiance toward the query's direction (which turns with the point along
    // camera rays: eye distances); SH records hold every direction, the query's only guides their
    // sampling (device/sh_accumulate.h).
    const bool toward_camera = anisotropic && !wo.sh;
    const size_t K = wo.sh ? size_t(wo.sh->coefficients()) : 1;
    int launch = 0;
    RecordEvaluator evaluate = [&](const std::vector<CacheQuery>& at, std::vector<float>& value,
                                   std::vector<float>& gradient, std::vector<float>& metric_out) {
      std::vector<float> points = wave_points(at), dirs(anisotropic ? 3 * at.size() : 0),
          depths(toward_camera ? at.size() : 0);
      for (size_t i = 0; i < dirs.size(); ++i) dirs[i] = at[i / 3].direction[i % 3];
      for (size_t i = 0; i < depths.size(); ++i) depths[i] = at[i].depth;
      value.resize(3 * K * at.size());
      gradient.resize(9 * K * at.size());
      metric_out.resize(kMetricFloats * at.size());
      InScatterBatch b;
      b.points = points.data();
      b.directions = anisotropic ? dirs.data() : nullptr;
      // Camera rays from one eye: the direction at a point is a function of the point, and the
      // records' gradients follow it (records serve neighbours seen along other directions).
      b.eye_distances = toward_camera ? depths.data() : nullptr;
      b.sh_order = wo.sh ? wo.sh->order() : 0;
      b.count = at.size();
      b.samples = comp.samples;
      b.seed = wave_seed(comp.stream, launch);
      b.light_volumes = opt.light_volumes != 0;
      evaluate_parts(comp.parts, opt, scene, b, value.data(), gradient.data(), metric_out.data());
      wave_done(at.size(), launch);
      ++launch;
    };
    const int halvings = opt.boundary_halvings;
    RadiusRefiner refine = [&](const std::vector<CacheQuery>& at, std::vector<float>& radii,
                               std::vector<uint8_t>& near_surface) {
      if (halvings <= 0) return cap_radii_in_grids(scene, at, wo.limits, radii);
      std::vector<float> points = wave_points(at);
      InScatterBatch b;
      b.points = points.data();
      b.count = at.size();
      b.samples = comp.samples;
      b.seed = wave_seed(comp.stream, launch - 1);  // the connections of the wave just evaluated
      shrink_radii_at_boundaries(scene, b, radii.data(), halvings, near_surface.data());
      cap_radii_in_grids(scene, at, wo.limits, radii);
    };
    const float radius_scale = float(opt.radius_scale);
    RadiusRefiner world = [&](const std::vector<CacheQuery>& at, std::vector<float>& radii,
                              std::vector<uint8_t>& near_surface) {
      world_radii(scene, at, radius_scale, comp.diffuse, wo.limits, radii, near_surface);
    };
    RecordCache& cache = next_cache();
    WaveStats ws;
    std::vector<vec3> values = fill_and_lookup(cache, queries, wo, evaluate,
                                               comp.probe_boundaries ? refine : world, &occlusion, ws, &cov);
    for (size_t i = 0; i < values.size(); ++i) ls[i] += values[i];
    cache_finished[running++] = 1;  // what it made is its cost
    report();
    account(comp.name, cache, ws);
    // What a record of this cache holds: its fixed part, and the coefficients and their gradients.
    stats.extra["cache.bytes_per_record." + comp.name] =
        double(sizeof(CacheRecord) + K * (wo.sh ? 3 * (sizeof(float) + sizeof(vec3)) : 0));
  }

  // The surface cache: records on the surfaces the camera rays end on.
  std::vector<vec3> indirect_at_surface;
  if (surface_cache && !surface_points.empty()) {
    std::vector<CacheQuery> sq(surface_points.size());
    for (size_t i = 0; i < sq.size(); ++i) {
      const SurfacePoint& p = surface_points[i];
      sq[i] = {p.position, p.normal, p.depth, p.medium, p.tri};
    }
    WaveOptions wo;
    wo.limits = limits;
    world_space(wo);
    // Where surfaces meet, the distance the hemisphere sees goes to 0 and the records would shrink
    // to the pixel limit: their number would grow with the resolution along every crease. A
    // record is at least half a percent of the scene wide.
    wo.limits.min_world = std::max(wo.limits.min_world, 0.005f * max_component(hi - lo));
    wo.on_surfaces = true;
    const int samples = opt.record_samples_irradiance;
    wo.min_total_samples = kRecordSamplesInAll;
    wo.samples_per_record = samples;
    int launch = 0;
    RecordEvaluator evaluate = [&](const std::vector<CacheQuery>& at, std::vector<float>& value,
                                   std::vector<float>& gradient, std::vector<float>& metric_out) {
      value.assign(3 * at.size(), 0.0f);
      gradient.assign(9 * at.size(), 0.0f);
      metric_out.assign(kMetricFloats * at.size(), 0.0f);
      surface_irradiance_device(scene, at, samples, wave_seed(VRC_STREAM_RC_SURFACES, launch), value.data(),
                                opt.light_volumes != 0);
      wave_done(at.size(), launch++);
    };
    const float radius_scale = float(opt.surface_radius_scale);
    RadiusRefiner radii = [&](const std::vector<CacheQuery>& at, std::vector<float>& r, std::vector<uint8_t>&) {
      surface_radii(scene, at, radius_scale, wo.limits, r);
    };
    RecordCache& cache = next_cache();
    WaveStats ws;
    indirect_at_surface = fill_and_lookup(cache, sq, wo, evaluate, radii, nullptr, ws);
    cache_finished[running++] = 1;
    report();
    account("surfaces", *caches.back(), ws);
  }

  // Gather: pixel = surface term + sum over march points of weight * Li (+ over first surface
  // points of Tr albedo times the cached indirect light), averaged over camera rays.
  t0 = Clock::now();
  rgb = surface;
  std::vector<double> acc(3 * pixels, 0.0), coverage(pixels, 0.0), count(pixels, 0.0);
  for (size_t i = 0; i < march.size(); ++i) {
    const MarchPoint& m = march[i];
    for (int c = 0; c < 3; ++c) acc[3 * m.pixel + c] += double(m.weight[c]) * ls[i][c];
  }
  for (size_t i = 0; i < indirect_at_surface.size(); ++i) {
    const SurfacePoint& p = surface_points[i];
    for (int c = 0; c < 3; ++c) acc[3 * p.pixel + c] += double(p.weight[c]) * indirect_at_surface[i][c];
  }
  for (size_t i = 0; i < march.size(); ++i) {
    coverage[march[i].pixel] += cov[i];
    count[march[i].pixel] += 1;
  }
  for (size_t p = 0; p < pixels; ++p) {
    for (int c = 0; c < 3; ++c) rgb[3 * p + c] += float(acc[3 * p + c] / spp);
    coverage[p] = count[p] > 0 ? coverage[p] / count[p] : 0.0;
  }
  double heat_max = coverage.empty() ? 0.0 : *std::max_element(coverage.begin(), coverage.end());
  total.lookup_s += seconds_since(t0);

  std::vector<const RecordCache*> all;
  for (const auto& c : caches) all.push_back(c.get());
  stats.images["records"] = record_view(scene, all);
  stats.images["heatmap"] = heat_view(coverage, heat_max);
  stats.time_s = seconds_since(start);
  stats.samples = (long long)pixels * spp;
  stats.samples_per_second = stats.time_s > 0 ? double(stats.samples) / stats.time_s : 0.0;
  stats.invalid_samples = surface_stats.invalid_samples;
  stats.extra["cache.waves"] = waves;
  stats.extra["cache.sh_order"] = sh_order;  // 0: RGB records (no cached anisotropic medium, or sh_order -1)
  if (sh)
    for (size_t m = 0; m < scene.media.size(); ++m)
      stats.extra["cache.sh_window." + std::to_string(m)] = sh->window_strength(int(m));
  stats.extra["cache.queries"] = double(queries.size());
  stats.extra["cache.heatmap_max"] = heat_max;
  stats.extra["cache.reused_records"] = double(reused_records);
  if (!camera_records && opt.reuse_cache != 0) {
    kept_ = std::move(caches);
    kept_key_ = key;
  } else {
    kept_.clear();
    kept_key_ = 0;
  }
  stats.extra["time.kernels"] = total.kernel_s;
  stats.extra["time.insert"] = total.insert_s;
  stats.extra["time.lookup"] = total.lookup_s;
  if (progress) progress(1.0);
}

}  // namespace vrc
