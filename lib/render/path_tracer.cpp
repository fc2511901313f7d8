#include "render/path_tracer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include "core/error.h"
#include "device/device.h"
#include "render/scene_kernel.h"
#include "scene/device_scene.h"

namespace vrc {

PathTracer::PathTracer(Device& device) : device_(device) {
  cl_int err = CL_SUCCESS;
  kernel_ = clCreateKernel(device_.program("pt.cl"), "vrc_pt", &err);
  check_cl(err, "clCreateKernel(vrc_pt)");
}

PathTracer::~PathTracer() {
  if (kernel_) clReleaseKernel(kernel_);
}

void PathTracer::render(const DeviceScene& scene, const OptionMap& options, const ProgressFn& progress,
                        std::vector<float>& rgb, RenderStats& stats) {
  PathTraceParams params;
  params.pt = PtOptions::from(options);
  trace(scene, params, progress, rgb, stats);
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
  const cl_uint seed = cl_uint(params.pt.seed);
  const cl_int max_scatter = params.pt.max_scatter;
  const cl_int max_depth = params.pt.max_depth;
  const cl_int rr_depth = params.pt.rr_depth;
  const cl_int surface_first = params.surface_first;
  const cl_int direct_lights = params.direct_lights;
  const cl_float cache_max_g = cl_float(params.cache_max_g);
  const size_t pixels = size_t(info.width) * size_t(info.height);

  Buffer info_buf(device_, sizeof(vrc_scene_info), CL_MEM_READ_ONLY);
  info_buf.write(device_, &info, sizeof(info));
  Buffer accum(device_, pixels * sizeof(cl_float4));
  accum.fill_zero(device_);
  Buffer invalid(device_, sizeof(cl_int));
  invalid.fill_zero(device_);
  Buffer counters(device_, 2 * sizeof(cl_int));  // kernels/device/walk.h, VRC_PT_COUNTERS
  counters.fill_zero(device_);

  int arg = 0;
  auto set = [&](size_t size, const void* value) { check_cl(clSetKernelArg(kernel_, arg++, size, value), "clSetKernelArg(vrc_pt)"); };
  set(sizeof(cl_mem), info_buf.arg());
  set(sizeof(cl_mem), scene.triangles_buf.arg());
  set(sizeof(cl_mem), scene.bvh_buf.arg());
  set(sizeof(cl_mem), scene.materials_buf.arg());
  set(sizeof(cl_mem), scene.media_buf.arg());
  set(sizeof(cl_mem), scene.lights_buf.arg());
  set(sizeof(cl_mem), scene.grids_buf.arg());
  set(sizeof(cl_mem), scene.light_nodes_buf.arg());
  set(sizeof(cl_mem), accum.arg());
  set(sizeof(cl_mem), invalid.arg());
  set(sizeof(cl_mem), counters.arg());
  set(sizeof(cl_uint), &seed);
  const int sample_begin_arg = arg;
  arg += 2;
  set(sizeof(cl_int), &max_scatter);
  set(sizeof(cl_int), &max_depth);
  set(sizeof(cl_int), &rr_depth);
  set(sizeof(cl_int), &surface_first);
  set(sizeof(cl_int), &direct_lights);
  set(sizeof(cl_float), &cache_max_g);

  // Launch a growing number of samples per pixel at a time: early feedback, then few launches.
  auto start = std::chrono::steady_clock::now();
  int done = 0, batch = 1;
  while (done < spp) {
    cl_int begin = done, count = std::min(batch, spp - done);
    check_cl(clSetKernelArg(kernel_, sample_begin_arg, sizeof(cl_int), &begin), "clSetKernelArg(vrc_pt)");
    check_cl(clSetKernelArg(kernel_, sample_begin_arg + 1, sizeof(cl_int), &count), "clSetKernelArg(vrc_pt)");
    size_t local = device_.local_size(kernel_), global = Device::global_size(pixels, local);
    cl_event launched = nullptr;
    check_cl(clEnqueueNDRangeKernel(device_.queue(), kernel_, 1, nullptr, &global, &local, 0, nullptr, &launched),
             "clEnqueueNDRangeKernel(vrc_pt)");
    device_.wait(launched, "vrc_pt", 1 + 10);  // as before, plus the light hierarchy
    done += count;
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
  for (size_t i = 0; i < pixels; ++i)
    for (int c = 0; c < 3; ++c) rgb[3 * i + c] = sum[i].s[c] * inv;
  stats.samples = (long long)pixels * spp;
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
                                    int surface_first, double cache_max_g) {
  PathTraceParams p;
  p.pt.spp = surface_spp > 0 ? surface_spp : 16 * spp;
  p.pt.seed = seed;
  p.pt.max_scatter = -1;
  p.pt.max_depth = max_depth;
  p.pt.rr_depth = rr_depth;
  p.surface_first = surface_first;
  p.direct_lights = direct_lights;
  p.cache_max_g = cache_max_g;
  return p;
}

void inscatter_reference_device(const DeviceScene& scene, const InScatterBatch& batch, int max_depth, bool surface_first,
                                float* value) {
  run_inscatter_kernel(scene, "pt.cl", "vrc_pt_inscatter", batch, value, nullptr, nullptr,
                       {cl_int(max_depth), cl_int(surface_first ? 1 : 0)});
}

}  // namespace vrc
