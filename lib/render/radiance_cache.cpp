#include "render/radiance_cache.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include "cache/record_cache.h"
#include "geometry/surface_occlusion.h"
#include "render/cache_error.h"
#include "render/cache_views.h"
#include "render/camera_pass.h"
#include "render/rc_frame.h"
#include "render/rc_progress.h"
#include "render/single_scatter.h"
#include "render/surface_irradiance.h"
#include "render/wave_scheduler.h"
#include "render/world_radius.h"
#include "scene/device_scene.h"
#include "shared/streams.h"

// rc's render is a sequence of stages over one RcFrame (render/rc_frame.h), each a function from
// what the earlier ones made to what it makes (docs/architecture.md): surface term, camera pass,
// medium caches, surface cache, gather.

namespace vrc {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// The samples that the records of a cache of Monte Carlo estimates hold at least in all, when they
// are few (WaveOptions::min_total_samples).
constexpr double kRecordSamplesInAll = 262144.0;

// A fresh random stream per cache and wave, the same every run.
uint32_t wave_seed(uint32_t seed, uint32_t cache_stream, int wave) {
  return (seed * 0x9E3779B9u + uint32_t(wave)) * 0x85EBCA6Bu + cache_stream;
}

// The record caches of one render, in slot order (the media's, then the surfaces'): each the kept
// one of the last render in the same slot when the records may be reused, else a new one.
struct CacheSlots {
  std::vector<std::unique_ptr<RecordCache>>& kept;
  bool reuse;
  vec3 lo, hi;
  std::vector<std::unique_ptr<RecordCache>> caches;
  size_t reused_records = 0;

  RecordCache& next() {
    const size_t slot = caches.size();
    if (reuse && slot < kept.size() && kept[slot]) {
      reused_records += kept[slot]->size();
      caches.push_back(std::move(kept[slot]));
    } else {
      caches.push_back(std::make_unique<RecordCache>(lo, hi));
    }
    return *caches.back();
  }
};

// The waves' statistics of every cache: per cache into the stats, and their sums.
struct CacheAccount {
  RenderStats& stats;
  WaveStats total;
  int waves = 0;

  void add(const std::string& name, const RecordCache& cache, const WaveStats& ws) {
    stats.extra["cache.records." + name] = double(cache.size());
    stats.extra["cache.component_waves." + name] = ws.waves;
    if (ws.extra_passes > 0) stats.extra["cache.extra_passes." + name] = ws.extra_passes;
    if (ws.records_error >= 0) stats.extra["cache.records_error." + name] = ws.records_error;
    stats.extra["time.components." + name] = ws.kernel_s + ws.insert_s + ws.lookup_s;
    total.kernel_s += ws.kernel_s;
    total.insert_s += ws.insert_s;
    total.lookup_s += ws.lookup_s;
    waves += ws.waves;
  }
};

// The key of the records' reuse: the scene's content and every typed option but the seed (a new
// seed adds new records' samples, the kept ones stay valid), the passes' stop rules and the cache
// check (it reads the records, it makes none).
uint64_t record_key(uint64_t content_hash, const RcOptions& opt) {
  uint64_t key = content_hash;
  auto mix = [&key](const char* name, double value) {
    for (const char* ch = name; *ch; ++ch) key = (key ^ uint8_t(*ch)) * 1099511628211ull;
    uint64_t bits;
    std::memcpy(&bits, &value, sizeof(bits));
    key = (key ^ bits) * 1099511628211ull;
  };
#define VRC_RC_KEY_FIELD(type, name, def, lo, hi, doc) \
  if (std::strcmp(#name, "seed") != 0 && std::strcmp(#name, "target_error") != 0 && \
      std::strcmp(#name, "time_limit") != 0 && std::strncmp(#name, "cache_check", 11) != 0) \
    mix(#name, double(opt.name));
  VRC_RC_OPTIONS(VRC_RC_KEY_FIELD)
#undef VRC_RC_KEY_FIELD
  return key;
}

// Stage 1, the surface term: every path whose first interaction from the eye is at a surface (the
// segments the caches own only attenuate, shared/cache_split.h), path traced at its own sample
// count; surface_depth limits its interactions (1 with the surface cache: emission and direct
// light at the first surface only). With the gather on, the light that the gathered media scatter
// onto those first surfaces is left out here and read from the caches instead. Single scattering
// from the lights along the owned segments: a light connection per sample costs less than a cache
// lookup, and a point light's 1/r^2 peak defeats extrapolation, so these paths evaluate it directly
// (direct_lights connections per segment: equiangular and distance sampling, kernels/pt.cl), and
// the ss_lights cache runs only when direct_lights is 0.
struct SurfaceTerm {
  std::vector<float> rgb;
  long long invalid_samples = 0;
};

SurfaceTerm trace_surface_term(PathTracer& tracer, const RcFrame& f, RcProgress& progress, RenderStats& stats) {
  const RcOptions& opt = f.opt;
  PathTraceParams params = surface_term_params(opt.spp, opt.surface_spp, opt.seed, opt.rr_depth, opt.direct_lights,
                                               f.surface_depth, f.split);
  params.light_volumes = opt.light_volumes != 0;
  SurfaceTerm out;
  RenderStats traced;
  const auto t0 = Clock::now();
  tracer.trace(f.scene, params, progress.reporting() ? ProgressFn([&](double p) {
    progress.surface(p);
    return true;
  }) : ProgressFn(), out.rgb, traced);
  stats.extra["time.surface"] = seconds_since(t0);
  out.invalid_samples = traced.invalid_samples;
  return out;
}

// Stage 2, the camera pass: march points on the owned segments of every camera (and gather) ray,
// and with the surface cache the first diffuse surface point of every camera ray.
struct CameraPoints {
  std::vector<MarchPoint> march;
  std::vector<CacheQuery> queries;  // one per march point
  std::vector<SurfacePoint> surfaces;
};

CameraPoints trace_camera_points(const RcFrame& f, RenderStats& stats) {
  const auto t0 = Clock::now();
  CameraPassOptions cp;
  cp.spp = f.opt.spp;
  cp.seed = uint32_t(f.opt.seed);
  cp.points_per_ray = f.opt.march_points;
  cp.gather_points_per_ray = f.opt.gather_march_points;
  cp.split = f.split;
  cp.gather_rays = f.gather_rays;
  CameraPoints out;
  out.march = camera_pass(f.scene, cp, f.surface_cache ? &out.surfaces : nullptr);
  out.queries.resize(out.march.size());
  for (size_t i = 0; i < out.march.size(); ++i) {
    const MarchPoint& m = out.march[i];
    out.queries[i] = {m.position, m.direction, m.depth, m.medium};
  }
  stats.extra["time.camera_pass"] = seconds_since(t0);
  return out;
}

// The caches whose records are Monte Carlo estimates (the noisy media components, the surfaces):
// constant-valued records whose gradients are fitted to their neighbours, radii in world space.
void world_space(const RcFrame& f, WaveOptions& wo) {
  wo.constant = true;
  wo.fit_reach = float(f.opt.fit_reach);
  // Their radii are world-space lengths of the scene; a cap in pixels would tie their number to
  // the resolution again (only the lower pixel limit stays: sub-pixel records are waste).
  wo.limits.max_px = 1e30f;
  // A thin medium lit from afar has no length of its own below the scene's: a record covers at
  // most a tenth of the scene, so that it has neighbours to fit its gradient to (with a quarter,
  // camera_in_fog got 17 records and +1.4 %; with a tenth 135 and -0.1 %).
  wo.limits.max_world = std::min(wo.limits.max_world, 0.1f * max_component(f.hi - f.lo));
}

// How a medium cache's waves run: its tolerance and metric, or for the noisy components the
// world-space records (spherical harmonics in anisotropic media: their kernels project onto them;
// ss_lights, ss.cl, only with direct_lights = 0, keeps the radiance toward the camera ray), with
// more samples each while they are few.
WaveOptions medium_waves(const RcFrame& f, const MediumCache& cache) {
  WaveOptions wo;
  wo.tolerance = cache.tolerance;
  wo.metric = cache.metric;
  wo.limits = f.limits;
  if (cache.metric != RadiusMetric::Fixed) return wo;
  world_space(f, wo);
  wo.sh = f.sh.get();
  wo.min_total_samples = kRecordSamplesInAll;
  wo.samples_per_record = cache.samples_per_record(f.opt);
  return wo;
}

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

std::vector<float> wave_points(const std::vector<CacheQuery>& at) {
  std::vector<float> points(3 * at.size());
  for (size_t i = 0; i < at.size(); ++i)
    for (int k = 0; k < 3; ++k) points[3 * i + k] = at[i].position[k];
  return points;
}

// One medium cache filled at the camera pass's queries: the in-scattered radiance it holds at each,
// and the records blended at each added to coverage.
std::vector<vec3> fill_medium_cache(const RcFrame& f, const MediumCache& comp, const std::vector<CacheQuery>& queries,
                                    RecordCache& cache, const SurfaceOcclusion& occlusion, RcProgress& progress,
                                    WaveStats& ws, std::vector<int>& coverage) {
  const DeviceScene& scene = f.scene;
  const WaveOptions wo = medium_waves(f, comp);
  // RGB records hold the radiance toward the query's direction (which turns with the point along
  // camera rays: eye distances); SH records hold every direction, the query's only guides their
  // sampling (device/sh_accumulate.h).
  const bool anisotropic = f.anisotropic, toward_camera = anisotropic && !wo.sh;
  const size_t K = wo.sh ? size_t(wo.sh->coefficients()) : 1;
  const uint32_t seed = uint32_t(f.opt.seed);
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
    b.seed = wave_seed(seed, comp.stream, launch);
    b.light_volumes = f.opt.light_volumes != 0;
    evaluate_parts(comp.parts, f.opt, scene, b, value.data(), gradient.data(), metric_out.data());
    progress.wave(at.size(), launch);
    ++launch;
  };
  const int halvings = f.opt.boundary_halvings;
  RadiusRefiner probed = [&](const std::vector<CacheQuery>& at, std::vector<float>& radii,
                             std::vector<uint8_t>& near_surface) {
    if (halvings <= 0) return cap_radii_in_grids(scene, at, wo.limits, radii);
    std::vector<float> points = wave_points(at);
    InScatterBatch b;
    b.points = points.data();
    b.count = at.size();
    b.samples = comp.samples;
    b.seed = wave_seed(seed, comp.stream, launch - 1);  // the connections of the wave just evaluated
    shrink_radii_at_boundaries(scene, b, radii.data(), halvings, near_surface.data());
    cap_radii_in_grids(scene, at, wo.limits, radii);
  };
  const float radius_scale = float(f.opt.radius_scale);
  RadiusRefiner world = [&](const std::vector<CacheQuery>& at, std::vector<float>& radii,
                            std::vector<uint8_t>& near_surface) {
    world_radii(scene, at, radius_scale, comp.diffuse, wo.limits, radii, near_surface);
  };
  return fill_and_lookup(cache, queries, wo, evaluate, comp.probe_boundaries ? probed : world, &occlusion, ws,
                         &coverage);
}

// Stage 3, the medium caches: each filled in turn, their radiance summed per query.
struct MediumLight {
  std::vector<vec3> light;  // in-scattered radiance per query, every cache
  std::vector<int> coverage;  // records blended per query, every cache
  std::vector<std::pair<const MediumCache*, std::vector<vec3>>> per_cache;  // each cache's, for its check
};

MediumLight fill_medium_caches(const RcFrame& f, const std::vector<CacheQuery>& queries, CacheSlots& slots,
                               CacheAccount& account, RcProgress& progress) {
  MediumLight out{std::vector<vec3>(queries.size(), vec3(0.0f)), std::vector<int>(queries.size(), 0), {}};
  const SurfaceOcclusion occlusion(f.scene);
  for (const MediumCache& comp : f.caches) {
    if (!comp.enabled) continue;
    RecordCache& cache = slots.next();
    WaveStats ws;
    const std::vector<vec3> values =
        fill_medium_cache(f, comp, queries, cache, occlusion, progress, ws, out.coverage);
    for (size_t i = 0; i < values.size(); ++i) out.light[i] += values[i];
    if (f.opt.cache_check_pixels > 0) out.per_cache.emplace_back(&comp, values);
    progress.cache_filled();
    account.add(comp.name, cache, ws);
    // What a record of this cache holds: its fixed part, and the coefficients and their gradients.
    const ShConvolution* sh = medium_waves(f, comp).sh;
    const size_t K = sh ? size_t(sh->coefficients()) : 1;
    account.stats.extra["cache.bytes_per_record." + comp.name] =
        double(sizeof(CacheRecord) + K * (sh ? 3 * (sizeof(float) + sizeof(vec3)) : 0));
  }
  return out;
}

// Stage 4, the surface cache: records on the surfaces the camera rays end on, the indirect light
// (that interacted at least once after its emitter) at each surface point.
std::vector<vec3> fill_surface_cache(const RcFrame& f, const std::vector<SurfacePoint>& points, CacheSlots& slots,
                                     CacheAccount& account, RcProgress& progress) {
  std::vector<CacheQuery> sq(points.size());
  for (size_t i = 0; i < sq.size(); ++i) {
    const SurfacePoint& p = points[i];
    sq[i] = {p.position, p.normal, p.depth, p.medium, p.tri};
  }
  WaveOptions wo;
  wo.limits = f.limits;
  world_space(f, wo);
  // Where surfaces meet, the distance the hemisphere sees goes to 0 and the records would shrink
  // to the pixel limit: their number would grow with the resolution along every crease. A
  // record is at least half a percent of the scene wide.
  wo.limits.min_world = std::max(wo.limits.min_world, 0.005f * max_component(f.hi - f.lo));
  wo.on_surfaces = true;
  const int samples = f.opt.record_samples_irradiance;
  wo.min_total_samples = kRecordSamplesInAll;
  wo.samples_per_record = samples;
  int launch = 0;
  RecordEvaluator evaluate = [&](const std::vector<CacheQuery>& at, std::vector<float>& value,
                                 std::vector<float>& gradient, std::vector<float>& metric_out) {
    value.assign(3 * at.size(), 0.0f);
    gradient.assign(9 * at.size(), 0.0f);
    metric_out.assign(kMetricFloats * at.size(), 0.0f);
    surface_irradiance_device(f.scene, at, samples, wave_seed(uint32_t(f.opt.seed), VRC_STREAM_RC_SURFACES, launch),
                              value.data(), f.opt.light_volumes != 0);
    progress.wave(at.size(), launch++);
  };
  const float radius_scale = float(f.opt.surface_radius_scale);
  RadiusRefiner radii = [&](const std::vector<CacheQuery>& at, std::vector<float>& r, std::vector<uint8_t>&) {
    surface_radii(f.scene, at, radius_scale, wo.limits, r);
  };
  RecordCache& cache = slots.next();
  WaveStats ws;
  std::vector<vec3> indirect = fill_and_lookup(cache, sq, wo, evaluate, radii, nullptr, ws);
  progress.cache_filled();
  account.add("surfaces", cache, ws);
  return indirect;
}

// Stage 5, the gather: pixel = surface term + sum over march points of weight * Li (+ over first
// surface points of Tr albedo times the cached indirect light), averaged over camera rays.
struct Gathered {
  std::vector<float> rgb;
  std::vector<double> coverage;  // mean records blended per march point, per pixel (the heat view)
  double heat_max = 0.0;
};

Gathered gather(const RcFrame& f, const SurfaceTerm& surface, const CameraPoints& points, const MediumLight& media,
                const std::vector<vec3>& at_surfaces) {
  const size_t pixels = f.pixels;
  const int spp = f.opt.spp;
  Gathered out;
  out.rgb = surface.rgb;
  std::vector<double> acc(3 * pixels, 0.0), count(pixels, 0.0);
  out.coverage.assign(pixels, 0.0);
  for (size_t i = 0; i < points.march.size(); ++i) {
    const MarchPoint& m = points.march[i];
    for (int c = 0; c < 3; ++c) acc[3 * m.pixel + c] += double(m.weight[c]) * media.light[i][c];
  }
  for (size_t i = 0; i < at_surfaces.size(); ++i) {
    const SurfacePoint& p = points.surfaces[i];
    for (int c = 0; c < 3; ++c) acc[3 * p.pixel + c] += double(p.weight[c]) * at_surfaces[i][c];
  }
  for (size_t i = 0; i < points.march.size(); ++i) {
    out.coverage[points.march[i].pixel] += media.coverage[i];
    count[points.march[i].pixel] += 1;
  }
  for (size_t p = 0; p < pixels; ++p) {
    for (int c = 0; c < 3; ++c) out.rgb[3 * p + c] += float(acc[3 * p + c] / spp);
    out.coverage[p] = count[p] > 0 ? out.coverage[p] / count[p] : 0.0;
  }
  out.heat_max = out.coverage.empty() ? 0.0 : *std::max_element(out.coverage.begin(), out.coverage.end());
  return out;
}

// The progress guesses: every cache that runs (the media's, then the surfaces'), by its samples
// per record.
std::vector<double> running_caches(const RcFrame& f, const CameraPoints& points) {
  std::vector<double> per_record;
  for (const MediumCache& c : f.caches)
    if (c.enabled) per_record.push_back(c.samples_per_record(f.opt));
  if (f.surface_cache && !points.surfaces.empty()) per_record.push_back(f.opt.record_samples_irradiance);
  return per_record;
}

// The options with those a progressive render's passes change (their size) at a fixed value:
// the key under which those passes share their records (RadianceCacheIntegrator::hold_records).
RcOptions pass_free(RcOptions opt) {
  opt.spp = 0;
  opt.surface_spp = 0;
  opt.reuse_cache = 0;
  return opt;
}

// Packed RGB floats (3 a point) as one vec3 a point.
std::vector<vec3> unpacked_rgb(const std::vector<float>& v) {
  std::vector<vec3> out(v.size() / 3);
  for (size_t j = 0; j < out.size(); ++j) out[j] = vec3(v[3 * j], v[3 * j + 1], v[3 * j + 2]);
  return out;
}

// Stage 6, the cache check (render/cache_error.h): held-out pixels' points evaluated afresh by the
// kernels that make each cache's records, at cache_check_samples times their samples, RGB toward
// the query's direction (so spherical-harmonic records' truncation counts as their error).
void check_caches(const RcFrame& f, const CameraPoints& points, const MediumLight& media,
                  const std::vector<vec3>& at_surfaces, const std::vector<float>& rgb, RenderStats& stats) {
  const auto t0 = Clock::now();
  const RcOptions& opt = f.opt;
  const int scale = opt.cache_check_samples;
  RcOptions fresh_opt = opt;  // every part's samples, scaled
  for (const MediumCache& c : f.caches)
    for (const Component* part : c.parts) fresh_opt.*part->samples = std::max(opt.*part->samples * scale, 1);
  std::vector<CheckedPoints> kinds(2);
  CheckedPoints& march = kinds[0];
  for (const MarchPoint& m : points.march) {
    march.pixel.push_back(m.pixel);
    march.weight.push_back(m.weight);
  }
  for (const auto& [comp, values] : media.per_cache) {
    const MediumCache* c = comp;
    march.caches.push_back({c->name, &values, [&, c](const std::vector<size_t>& at, uint32_t seed) {
      std::vector<float> pts(3 * at.size()), dirs(f.anisotropic ? 3 * at.size() : 0), v(3 * at.size());
      for (size_t j = 0; j < at.size(); ++j)
        for (int k = 0; k < 3; ++k) {
          pts[3 * j + k] = points.queries[at[j]].position[k];
          if (f.anisotropic) dirs[3 * j + k] = points.queries[at[j]].direction[k];
        }
      InScatterBatch b;
      b.points = pts.data();
      b.directions = f.anisotropic ? dirs.data() : nullptr;
      b.count = at.size();
      b.seed = seed;
      b.light_volumes = opt.light_volumes != 0;
      evaluate_parts(c->parts, fresh_opt, f.scene, b, v.data(), nullptr, nullptr);
      return unpacked_rgb(v);
    }});
  }
  CheckedPoints& surfaces = kinds[1];
  if (!at_surfaces.empty()) {
    for (const SurfacePoint& p : points.surfaces) {
      surfaces.pixel.push_back(p.pixel);
      surfaces.weight.push_back(p.weight);
    }
    const int samples = std::max(opt.record_samples_irradiance * scale, 1);
    surfaces.caches.push_back({"surfaces", &at_surfaces, [&, samples](const std::vector<size_t>& at, uint32_t seed) {
      std::vector<CacheQuery> sq(at.size());
      for (size_t j = 0; j < at.size(); ++j) {
        const SurfacePoint& p = points.surfaces[at[j]];
        sq[j] = {p.position, p.normal, p.depth, p.medium, p.tri};
      }
      std::vector<float> v(3 * at.size());
      surface_irradiance_device(f.scene, sq, samples, seed, v.data(), opt.light_volumes != 0);
      return unpacked_rgb(v);
    }});
  }
  CacheErrorOptions co;
  co.pixels = opt.cache_check_pixels;
  co.pixel_seed = VRC_STREAM_RC_CACHE_CHECK;  // one order in every pass (PooledCacheCheck pairs them)
  co.seed = uint32_t(opt.seed) ^ VRC_STREAM_RC_CACHE_CHECK;
  co.spp = opt.spp;
  co.points = opt.cache_check_points;
  co.skip = opt.cache_check_skip;
  const CacheError e = estimate_cache_error(kinds, rgb, co);
  // The convention of issue 29: the error every pass shares, in relMSE units (Renderer::render_passes).
  stats.extra["bias_estimate"] = e.estimate;
  stats.extra["bias_estimate_stderr"] = e.stderr_;
  for (const CacheError::PerCache& c : e.per_cache) {
    stats.extra["cache.error_estimate." + c.name] = c.estimate;
    stats.extra["cache.error_estimate_stderr." + c.name] = c.stderr_;
  }
  stats.extra["cache.check.pixels"] = double(e.pixels_checked);
  stats.extra["cache.check.evaluations"] = double(e.evaluations);
  stats.extra["cache.check.raw"] = e.raw;
  stats.extra["cache.check.pixels_cached"] = double(e.pixels_cached);
  // Both sides per checked pixel (0 elsewhere; "cache_check.pixels" marks them): passes that checked
  // the same pixels give the error they share (shared_cache_error).
  std::vector<float> side[2] = {std::vector<float>(rgb.size(), 0.0f), std::vector<float>(rgb.size(), 0.0f)},
                     checked(rgb.size(), 0.0f);
  for (size_t j = 0; j < e.pixels.size(); ++j)
    for (int c = 0; c < 3; ++c) {
      side[0][3 * e.pixels[j] + c] = e.side[0][j][c];
      side[1][3 * e.pixels[j] + c] = e.side[1][j][c];
      checked[3 * e.pixels[j] + c] = 1.0f;
    }
  stats.images["cache_check.side1"] = std::move(side[0]);
  stats.images["cache_check.side2"] = std::move(side[1]);
  stats.images["cache_check.pixels"] = std::move(checked);
  stats.extra["time.cache_check"] = seconds_since(t0);
}

}  // namespace

RadianceCacheIntegrator::RadianceCacheIntegrator(Device& device) : device_(device), surface_(device) {}

void RadianceCacheIntegrator::render(const DeviceScene& scene, const OptionMap& options,
                                     const ProgressFn& progress_fn, std::vector<float>& rgb, RenderStats& stats) {
  const auto start = Clock::now();
  const RcFrame f(scene, RcOptions::from(options));  // the options read once (render/options.h)
  const RcOptions& opt = f.opt;
  RcProgress progress(progress_fn, double(f.pixels) * double(opt.surface_spp > 0 ? opt.surface_spp : 16 * opt.spp));

  const SurfaceTerm surface = trace_surface_term(surface_, f, progress, stats);
  const CameraPoints points = trace_camera_points(f, stats);
  progress.caches(running_caches(f, points));

  const uint64_t key = record_key(scene.content_hash(), opt);
  const uint64_t pass_key = record_key(scene.content_hash(), pass_free(opt));
  const bool held = holding_ && held_key_ != 0 && pass_key == held_key_;
  const bool reuse = held || (opt.reuse_cache != 0 && !f.camera_records && key == kept_key_);
  if (!reuse) kept_.clear();
  CacheSlots slots{kept_, reuse, f.lo, f.hi, {}};
  CacheAccount account{stats, {}};
  const MediumLight media = fill_medium_caches(f, points.queries, slots, account, progress);
  std::vector<vec3> at_surfaces;
  if (f.surface_cache && !points.surfaces.empty())
    at_surfaces = fill_surface_cache(f, points.surfaces, slots, account, progress);

  const auto t0 = Clock::now();
  Gathered image = gather(f, surface, points, media, at_surfaces);
  account.total.lookup_s += seconds_since(t0);
  rgb = std::move(image.rgb);
  if (opt.cache_check_pixels > 0) check_caches(f, points, media, at_surfaces, rgb, stats);

  std::vector<const RecordCache*> all;
  for (const auto& c : slots.caches) all.push_back(c.get());
  stats.images["records"] = record_view(scene, all);
  stats.images["heatmap"] = heat_view(image.coverage, image.heat_max);
  stats.time_s = seconds_since(start);
  stats.samples = (long long)f.pixels * opt.spp;
  stats.samples_per_second = stats.time_s > 0 ? double(stats.samples) / stats.time_s : 0.0;
  stats.invalid_samples = surface.invalid_samples;
  stats.extra["cache.waves"] = account.waves;
  stats.extra["cache.sh_order"] = f.sh_order;  // 0: RGB records (no cached anisotropic medium, or sh_order -1)
  if (f.sh)
    for (size_t m = 0; m < scene.media.size(); ++m)
      stats.extra["cache.sh_window." + std::to_string(m)] = f.sh->window_strength(int(m));
  stats.extra["cache.queries"] = double(points.queries.size());
  stats.extra["cache.heatmap_max"] = image.heat_max;
  stats.extra["cache.reused_records"] = double(slots.reused_records);
  stats.extra["cache.held_records"] = held ? 1.0 : 0.0;
  if (holding_) {  // the passes of a progressive render: the records stay whatever reuse_cache says
    kept_ = std::move(slots.caches);
    if (!held) {
      held_key_ = pass_key;
      after_key_ = !f.camera_records && opt.reuse_cache != 0 ? key : 0;
    }
  } else if (!f.camera_records && opt.reuse_cache != 0) {
    kept_ = std::move(slots.caches);
    kept_key_ = key;
  } else {
    kept_.clear();
    kept_key_ = 0;
  }
  stats.extra["time.kernels"] = account.total.kernel_s;
  stats.extra["time.insert"] = account.total.insert_s;
  stats.extra["time.lookup"] = account.total.lookup_s;
  progress.finish();
}

void RadianceCacheIntegrator::hold_records(bool on) {
  if (on == holding_) return;
  holding_ = on;
  if (on) {
    held_key_ = 0;  // the first render held makes (or reuses by the usual rule) the records
    after_key_ = kept_key_;
    return;
  }
  kept_key_ = after_key_;  // the key of the first held render: a later render at its options reuses
  if (kept_key_ == 0) kept_.clear();
  held_key_ = after_key_ = 0;
}

}  // namespace vrc
