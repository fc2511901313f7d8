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

void PathTracer::render(const DeviceScene& scene, const std::map<std::string, double>& options,
                        const ProgressFn& progress, std::vector<float>& rgb, RenderStats& stats) {
  // The planner's pilot renders the same camera at 1/image_downscale of the resolution.
  vrc_scene_info info = scene.info();
  auto ds = options.find("image_downscale");
  if (ds != options.end() && ds->second > 1) {
    info.width = std::max(1, int(info.width / ds->second));
    info.height = std::max(1, int(info.height / ds->second));
  }
  const int spp = int(options.at("spp"));
  const cl_uint seed = cl_uint(int(options.at("seed")));
  const cl_int max_scatter = cl_int(options.at("max_scatter"));
  const cl_int max_depth = cl_int(options.at("max_depth"));
  const cl_int rr_depth = cl_int(options.at("rr_depth"));
  auto sf = options.find("surface_first");
  const cl_int surface_first = sf == options.end() ? 0 : cl_int(sf->second);
  auto dl = options.find("direct_lights");  // set by rc only (kernels/pt.cl, vrc_path_limits)
  const cl_int direct_lights = dl == options.end() ? 0 : cl_int(dl->second);
  auto mg = options.find("cache_max_g");  // rc only: surface_first holds in media with |g| <= this
  const cl_float cache_max_g = mg == options.end() ? 2.0f : cl_float(mg->second);
  const size_t pixels = size_t(info.width) * size_t(info.height);

  Buffer info_buf(device_, sizeof(vrc_scene_info), CL_MEM_READ_ONLY);
  info_buf.write(device_, &info, sizeof(info));
  Buffer accum(device_, pixels * sizeof(cl_float4));
  accum.fill_zero(device_);
  Buffer invalid(device_, sizeof(cl_int));
  invalid.fill_zero(device_);
  Buffer counters(device_, 2 * sizeof(cl_int));  // kernels/pt.cl, VRC_PT_COUNTERS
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
    size_t local = kWorkGroupSize, global = (pixels + local - 1) / local * local;  // see kWorkGroupSize
    cl_event launched = nullptr;
    check_cl(clEnqueueNDRangeKernel(device_.queue(), kernel_, 1, nullptr, &global, &local, 0, nullptr, &launched),
             "clEnqueueNDRangeKernel(vrc_pt)");
    device_.wait(launched, "vrc_pt", 1 + 9);  // 9 buffers: info, 5 of the scene, accum, invalid, counters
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

std::map<std::string, double> surface_term_options(const std::map<std::string, double>& options, int max_depth,
                                                   int surface_first, double cache_max_g) {
  std::map<std::string, double> o = options;
  o["spp"] = options.at("surface_spp") > 0 ? options.at("surface_spp") : 16 * options.at("spp");
  o["max_scatter"] = -1;
  o["max_depth"] = max_depth;
  o["surface_first"] = surface_first;
  o["direct_lights"] = options.at("direct_lights");
  o["cache_max_g"] = cache_max_g;
  return o;
}

void inscatter_reference_device(const DeviceScene& scene, const InScatterBatch& batch, int max_depth, bool surface_first,
                                float* value) {
  run_inscatter_kernel(scene, "pt.cl", "vrc_pt_inscatter", batch, value, nullptr, nullptr,
                       {cl_int(max_depth), cl_int(surface_first ? 1 : 0)});
}

}  // namespace vrc
