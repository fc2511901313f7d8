#include "render/path_tracer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include "core/error.h"
#include "device/device.h"
#include "render/scene_kernel.h"
#include "scene/device_scene.h"

namespace vrc {

// The program is built (or loaded from the cache) when the integrator is made, not at its first render.
PathTracer::PathTracer(Device& device) : device_(device) { device_.program("pt.cl"); }

PathTracer::~PathTracer() = default;

void PathTracer::render(const DeviceScene& scene, const OptionMap& options, const ProgressFn& progress,
                        std::vector<float>& rgb, RenderStats& stats) {
  PathTraceParams params;
  params.pt = PtOptions::from(options);
  const std::vector<int> active = std::move(active_pixels_);  // this render's only, however it ends
  active_pixels_.clear();
  params.active_pixels = &active;
  trace(scene, params, progress, rgb, stats);
}

bool PathTracer::set_active_pixels(std::vector<int> pixels) {
  active_pixels_ = std::move(pixels);
  return true;
}

void PathTracer::trace(const DeviceScene& scene, const PathTraceParams& params, const ProgressFn& progress,
                       std::vector<float>& rgb, RenderStats& stats) {
  vrc_scene_info info = scene.info();
  info.use_light_volumes = params.light_volumes ? 1 : 0;
  info.light_sampler = scene.light_sampler();
  if (params.image_downscale > 1) {
    info.width = std::max(1, int(info.width / double(params.image_downscale)));
    info.height = std::max(1, int(info.height / double(params.image_downscale)));
  }
  const int spp = params.pt.spp;
  const size_t pixels = size_t(info.width) * size_t(info.height);
  const bool some = params.active_pixels && !params.active_pixels->empty();
  if (some)
    for (int p : *params.active_pixels)
      require(p >= 0 && size_t(p) < pixels, "pt: active pixel " + std::to_string(p) + " is outside the image");
  const size_t traced = some ? params.active_pixels->size() : pixels;  // work items, one a pixel
  Buffer active = some ? Buffer::upload(device_, *params.active_pixels) : Buffer(device_, sizeof(cl_int));

  Buffer accum(device_, pixels * sizeof(cl_float4));
  accum.fill_zero(device_);
  Buffer invalid(device_, sizeof(cl_int));
  invalid.fill_zero(device_);
  Buffer counters(device_, 2 * sizeof(cl_int));  // kernels/device/walk.h, VRC_PT_COUNTERS
  counters.fill_zero(device_);

  SceneKernel k(scene, "pt.cl", "vrc_pt", info, "");
  PathTraceArgs args{accum.mem(), invalid.mem(), counters.mem(), cl_uint(params.pt.seed), 0, 0,
                     params.pt.max_scatter, params.pt.max_depth, params.pt.rr_depth, params.split.mode,
                     params.direct_lights, params.split.max_g, active.mem(), cl_int(some ? traced : 0)};

  // Launch a growing number of samples per pixel at a time: early feedback, then few launches.
  auto start = std::chrono::steady_clock::now();
  int done = 0, batch = 1;
  const int half = params.first_half && spp >= 2 ? spp / 2 : 0;
  while (done < spp) {
    args.sample_begin = done;
    args.sample_count = std::min(batch, (done < half ? half : spp) - done);
    k.run(args, traced);
    done += args.sample_count;
    if (done == half) {
      std::vector<cl_float4> sum(pixels);
      accum.read(device_, sum.data(), pixels * sizeof(cl_float4));
      params.first_half->resize(3 * pixels);
      for (size_t i = 0; i < pixels; ++i)
        for (int c = 0; c < 3; ++c) (*params.first_half)[3 * i + c] = sum[i].s[c] / float(half);
    }
    double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (elapsed < 0.5) batch = std::min(batch * 2, 64);
    if (progress && !progress(double(done) / double(spp))) fail(VRC_ERROR_CANCELLED, "render cancelled by the progress callback");
  }
  stats.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  std::vector<cl_float4> sum(pixels);
  accum.read(device_, sum.data(), pixels * sizeof(cl_float4));
  cl_int bad = 0;
  invalid.read(device_, &bad, sizeof(bad));
  rgb.resize(3 * pixels);
  const float inv = 1.0f / float(spp);
  pixel_draws_.resize(pixels);
  for (size_t i = 0; i < pixels; ++i) {
    for (int c = 0; c < 3; ++c) rgb[3 * i + c] = sum[i].s[c] * inv;
    pixel_draws_[i] = sum[i].s[3] * inv;
  }
  stats.samples = (long long)traced * spp;
  stats.samples_per_second = stats.time_s > 0 ? double(stats.samples) / stats.time_s : 0.0;
  stats.invalid_samples = bad;
  // Paths that did not finish (kernels/pt.cl): reported, so that a limit that cuts light is seen.
  cl_int unfinished[2] = {0, 0};
  counters.read(device_, unfinished, sizeof(unfinished));
  stats.extra["pt.paths_at_max_depth"] = unfinished[0];
  stats.extra["pt.paths_ended_by_crossing_guard"] = unfinished[1];
}

}  // namespace vrc

namespace vrc {

PathTraceParams surface_term_params(int spp, int surface_spp, int seed, int rr_depth, int direct_lights, int max_depth,
                                    const fp64::vrc_cache_split& split) {
  PathTraceParams p;
  p.pt.spp = surface_spp > 0 ? surface_spp : 16 * spp;
  p.pt.seed = seed;
  p.pt.max_scatter = -1;
  p.pt.max_depth = max_depth;
  p.pt.rr_depth = rr_depth;
  p.split = split;
  p.direct_lights = direct_lights;
  return p;
}

void inscatter_reference_device(const DeviceScene& scene, const InScatterBatch& batch, int max_depth, bool surface_first,
                                float* value) {
  run_inscatter_kernel(scene, "pt.cl", "vrc_pt_inscatter", batch, value, nullptr, nullptr,
                       {cl_int(max_depth), cl_int(surface_first ? VRC_SPLIT_CAMERA : VRC_SPLIT_NONE)});
}

}  // namespace vrc
