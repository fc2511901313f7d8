#include "plan/pilot.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <string>
#include <vector>
#include "math/fp64.h"  // fp64::vrc_hg_is_isotropic
#include "core/error.h"
#include "render/camera_pass.h"
#include "render/components.h"
#include "render/path_tracer.h"
#include "render/single_scatter.h"
#include "render/surface_irradiance.h"
#include "render/world_radius.h"
#include "scene/device_scene.h"
#include "shared/streams.h"
#include "vrc.h"

namespace vrc {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Every k-th of n items so that at most cap remain; returns k (the weight scale of each kept item).
size_t subsample_step(size_t n, int cap) { return cap <= 0 || n <= size_t(cap) ? 1 : (n + size_t(cap) - 1) / size_t(cap); }

// Share of the image and its standard error from per-pixel sums (pixels with no point count as 0).
void finish_share(PilotShare& s, const std::map<uint32_t, double>& per_pixel, int pixels, double image_mean) {
  double sum = 0.0, sum2 = 0.0;
  for (const auto& [p, v] : per_pixel) {
    sum += v;
    sum2 += v * v;
  }
  const double n = std::max(pixels, 1), mean = sum / n;
  const double var = n > 1 ? std::max(0.0, (sum2 - n * mean * mean) / (n - 1)) : 0.0;
  s.measured = true;
  if (image_mean > 0.0) {
    s.share = mean / image_mean;
    s.stderr_ = std::sqrt(var / n) / image_mean;
  } else {  // a black pilot image: anything non-zero is all of it
    s.share = mean > 0.0 ? 1.0 : 0.0;
    s.stderr_ = 0.0;
  }
  if (s.points > 0 && s.samples > 0) s.ns_per_sample = 1e9 * s.seconds / (double(s.points) * s.samples);
}

}  // namespace

double predicted_record_count(const float* points, const float* radii, size_t count) {
  double records = 0.0;
  for (size_t i = 0; i < count; ++i) {
    const float r2 = radii[i] * radii[i];
    int n = 0;
    for (size_t j = 0; j < count; ++j) {
      const float dx = points[3 * j] - points[3 * i], dy = points[3 * j + 1] - points[3 * i + 1],
                  dz = points[3 * j + 2] - points[3 * i + 2];
      n += dx * dx + dy * dy + dz * dz <= r2;
    }
    records += 1.0 / double(std::max(n, 1));
  }
  return records;
}

namespace {

// What the pilot measures of a component: whether, at how many points and samples, into which share.
struct PilotSlot {
  bool on;
  int points, samples;
  PilotShare* share;
};

PilotSlot pilot_slot(const Component& c, const PilotOptions& opt, Pilot& out) {
  switch (c.bit) {
    case VRC_COMPONENT_SS_LIGHTS: return {opt.ss_lights, opt.ss_points, opt.ss_samples, &out.ss_lights};
    case VRC_COMPONENT_SS_SURFACES: return {opt.ss_surfaces, opt.ssurf_points, opt.ssurf_samples, &out.ss_surfaces};
    case VRC_COMPONENT_MS: return {opt.ms, opt.ms_points, opt.ms_walks, &out.ms};
  }
  fail(VRC_ERROR_INVALID_OPERATION, std::string("the pilot has no share for component '") + c.name + "'");
}

}  // namespace

Pilot run_pilot(const DeviceScene& scene, const PilotOptions& opt) {
  Pilot out;
  const vrc_scene_info& info = scene.info();
  const int side = std::max(info.width, info.height);
  out.stride = std::max(1, (side + opt.max_side - 1) / opt.max_side);

  // The image: pt at 1/stride of the resolution.
  auto t0 = Clock::now();
  {
    PathTracer pt(scene.device());
    PathTraceParams p;
    p.pt.spp = opt.pt_spp;
    p.pt.seed = int(opt.seed ^ VRC_STREAM_PILOT_IMAGE);
    p.pt.max_scatter = -1;
    p.pt.max_depth = 1024;
    p.pt.rr_depth = 5;
    p.image_downscale = out.stride;
    std::vector<float> rgb;
    RenderStats stats;
    pt.trace(scene, p, nullptr, rgb, stats);
    double sum = 0.0;
    for (float v : rgb) sum += v;
    out.image_mean = rgb.empty() ? 0.0 : sum / double(rgb.size() / 3);
  }
  out.pt_seconds = since(t0);

  // The queries: the camera pass on the pilot pixel grid.
  t0 = Clock::now();
  CameraPassOptions cp;
  cp.spp = 1;
  cp.seed = opt.seed ^ VRC_STREAM_PILOT_CAMERA;
  cp.points_per_ray = opt.points_per_ray;
  cp.split = fp64::vrc_cache_split_make(VRC_SPLIT_CAMERA, opt.cache_max_g);
  cp.gather_rays = 0;
  cp.pixel_stride = out.stride;
  std::vector<SurfacePoint> surface_points;
  std::vector<MarchPoint> march = camera_pass(scene, cp, opt.surface ? &surface_points : nullptr);
  out.camera_seconds = since(t0);
  out.pixels = ((info.width + out.stride - 1) / out.stride) * ((info.height + out.stride - 1) / out.stride);
  out.march_points_per_ray = double(march.size()) / out.pixels;
  out.surface_points_per_ray = double(surface_points.size()) / out.pixels;

  bool anisotropic = false;
  for (const vrc_medium& m : scene.media) anisotropic |= !fp64::vrc_hg_is_isotropic(m.g);

  // One medium component at a subsample of the march points.
  auto medium_share = [&](PilotShare& s, int cap, int samples, uint32_t salt, auto&& kernel, bool predict,
                          bool diffuse) {
    const size_t step = subsample_step(march.size(), cap);
    std::vector<size_t> pick;
    for (size_t i = 0; i < march.size(); i += step) pick.push_back(i);
    std::map<uint32_t, double> per_pixel;
    s.points = int(pick.size());
    s.samples = samples;
    if (!pick.empty()) {
      std::vector<float> pts(3 * pick.size()), dirs(3 * pick.size()), depths(pick.size());
      for (size_t k = 0; k < pick.size(); ++k) {
        const MarchPoint& m = march[pick[k]];
        for (int c = 0; c < 3; ++c) {
          pts[3 * k + c] = m.position[c];
          dirs[3 * k + c] = m.direction[c];
        }
        depths[k] = m.depth;
      }
      std::vector<float> value(3 * pick.size()), gradient(9 * pick.size()), metric(kMetricFloats * pick.size());
      InScatterBatch b;
      b.points = pts.data();
      b.directions = anisotropic ? dirs.data() : nullptr;
      b.eye_distances = anisotropic ? depths.data() : nullptr;
      b.count = pick.size();
      b.samples = samples;
      b.seed = (opt.seed * 0x9E3779B9u) ^ salt;
      auto tk = Clock::now();
      kernel(b, value.data(), gradient.data(), metric.data());
      s.seconds = since(tk);
      for (size_t k = 0; k < pick.size(); ++k) {
        const MarchPoint& m = march[pick[k]];
        double c = 0.0;
        for (int ch = 0; ch < 3; ++ch) c += double(m.weight[ch]) * value[3 * k + ch];
        per_pixel[m.pixel] += c * double(step);
      }
      if (predict) {
        std::vector<CacheQuery> at(pick.size());
        for (size_t k = 0; k < pick.size(); ++k) {
          const MarchPoint& m = march[pick[k]];
          at[k] = {m.position, m.direction, m.depth, m.medium};
        }
        std::vector<float> radii;
        std::vector<uint8_t> near;
        world_radii(scene, at, opt.radius_scale, diffuse, opt.limits, radii, near);
        s.predicted_records = predicted_record_count(pts.data(), radii.data(), pick.size());
      }
    }
    finish_share(s, per_pixel, out.pixels, out.image_mean);
  };

  // The medium components of the registry (render/components.h): their kernels, streams and
  // whether their records' number is predicted (world-space radii, the diffusion length for ms).
  for (const Component& c : components()) {
    const PilotSlot slot = pilot_slot(c, opt, out);
    if (slot.on)
      medium_share(*slot.share, slot.points, slot.samples, c.pilot_stream,
                   [&](InScatterBatch& b, float* v, float* g, float* m) { c.launch(scene, b, v, g, m); },
                   c.records == RecordModel::Estimated, c.radius == RadiusPolicy::Diffusion);
  }

  if (opt.surface) {
    PilotShare& s = out.surface;
    const size_t step = subsample_step(surface_points.size(), opt.surface_points);
    std::vector<CacheQuery> at;
    std::vector<size_t> pick;
    for (size_t i = 0; i < surface_points.size(); i += step) {
      const SurfacePoint& p = surface_points[i];
      at.push_back({p.position, p.normal, p.depth, p.medium, p.tri});
      pick.push_back(i);
    }
    std::map<uint32_t, double> per_pixel;
    s.points = int(at.size());
    s.samples = opt.surface_samples;
    if (!at.empty()) {
      std::vector<float> value(3 * at.size());
      auto tk = Clock::now();
      surface_irradiance_device(scene, at, opt.surface_samples, (opt.seed * 0x9E3779B9u) ^ VRC_STREAM_PILOT_SURFACES,
                                value.data());
      s.seconds = since(tk);
      for (size_t k = 0; k < at.size(); ++k) {
        const SurfacePoint& p = surface_points[pick[k]];
        double c = 0.0;
        for (int ch = 0; ch < 3; ++ch) c += double(p.weight[ch]) * value[3 * k + ch];
        per_pixel[p.pixel] += c * double(step);
      }
      std::vector<float> radii, pts(3 * at.size());
      for (size_t k = 0; k < at.size(); ++k)
        for (int c = 0; c < 3; ++c) pts[3 * k + c] = at[k].position[c];
      surface_radii(scene, at, opt.surface_radius_scale, opt.surface_limits, radii);
      s.predicted_records = predicted_record_count(pts.data(), radii.data(), at.size());
    }
    finish_share(s, per_pixel, out.pixels, out.image_mean);
  }
  return out;
}

}  // namespace vrc
