// The host's mirror of the kernels' own arguments (after the scene's, VRC_SCENE_PARAMS): one struct
// per kernel family, its fields named and typed as in the kernel source, its set() the one place
// that knows their order. A launcher fills the struct and runs it (SceneKernel::run, run_kernel);
// a kernel whose signature changes changes here only.
#pragma once
#include <vector>
#include "device/kernel.h"

namespace vrc {

// vrc_pt (pt.cl): sample_count paths a pixel from sample_begin on, summed into accum.
struct PathTraceArgs {
  cl_mem accum, invalid_samples, counters;  // counters: VRC_PT_COUNTERS (device/walk.h)
  cl_uint seed;
  cl_int sample_begin, sample_count, max_scatter, max_depth, rr_depth, split_mode, direct_lights;
  cl_float split_max_g;
  cl_mem active_pixels;  // the pixels to render when active_count > 0 (adaptive sampling)
  cl_int active_count;   // 0: every pixel
  void set(Kernel::Args& a) const {
    a.buffer(accum).buffer(invalid_samples).buffer(counters).value(seed).value(sample_begin).value(sample_count);
    a.value(max_scatter).value(max_depth).value(rr_depth).value(split_mode).value(direct_lights).value(split_max_g);
    a.buffer(active_pixels).value(active_count);
  }
};

// The point-batch kernels of one signature (ss.cl vrc_single_scatter, ss_surfaces.cl
// vrc_surface_scatter, ms.cl vrc_multiple_scatter, pt.cl vrc_pt_inscatter): points, directions
// (w: eye distance), outputs, then each kernel's own trailing ints (`own`).
struct InScatterArgs {
  cl_mem points, directions;
  cl_int has_directions, count, samples;
  cl_uint seed;
  cl_mem value, gradient, metric;
  std::vector<cl_int> own;
  void set(Kernel::Args& a) const {
    a.buffer(points).buffer(directions).value(has_directions).value(count).value(samples).value(seed);
    a.buffer(value).buffer(gradient).buffer(metric);
    for (cl_int v : own) a.value(v);
  }
};

// ss.cl vrc_visibility_radius: halves radii that reach a surface.
struct VisibilityRadiusArgs {
  cl_mem points, radii, flags;
  cl_int count, samples;
  cl_uint seed;
  cl_int halvings;
  void set(Kernel::Args& a) const {
    a.buffer(points).buffer(radii).buffer(flags).value(count).value(samples).value(seed).value(halvings);
  }
};

// pt.cl vrc_surface_irradiance: the surface records' estimates.
struct SurfaceIrradianceArgs {
  cl_mem points, normals;  // w: the triangle, the medium
  cl_int count, samples;
  cl_uint seed;
  cl_mem value;
  void set(Kernel::Args& a) const {
    a.buffer(points).buffer(normals).value(count).value(samples).value(seed).buffer(value);
  }
};

// trace.cl vrc_trace_closest, vrc_trace_occluded: origins (w: tmin), directions (w: tmax).
struct RayTraceArgs {
  cl_mem origins, directions;
  cl_int count;
  cl_mem out;
  void set(Kernel::Args& a) const { a.buffer(origins).buffer(directions).value(count).buffer(out); }
};

// pm.cl: the photon paths first .. first + count - 1 and how they are traced, then each pass's buffers.
struct PhotonPaths {
  cl_int first, count;
  cl_uint seed;
  cl_float scale;
  cl_int max_depth, rr_depth;
  void set(Kernel::Args& a) const {
    a.value(first).value(count).value(seed).value(scale).value(max_depth).value(rr_depth);
  }
};
struct PhotonCountArgs {  // vrc_pm_count
  PhotonPaths paths;
  cl_mem counts;
  void set(Kernel::Args& a) const {
    paths.set(a);
    a.buffer(counts);
  }
};
struct PhotonStoreArgs {  // vrc_pm_store
  PhotonPaths paths;
  cl_mem offsets, photons;
  void set(Kernel::Args& a) const {
    paths.set(a);
    a.buffer(offsets).buffer(photons);
  }
};

// inscatter_io.cl vrc_io_pack: the caller's float3 points and directions into float4 ones.
struct IoPackArgs {
  cl_mem points, directions;
  cl_int has_directions, count;
  cl_mem points4, directions4;
  void set(Kernel::Args& a) const {
    a.buffer(points).buffer(directions).value(has_directions).value(count).buffer(points4).buffer(directions4);
  }
};

// inscatter_io.cl vrc_io_unpack: a component's float4 results added into the caller's layout.
struct IoUnpackArgs {
  cl_mem value4, gradient4, points, directions;
  cl_int has_directions, count, accumulate, has_gradient;
  cl_mem radiance, gradient;
  void set(Kernel::Args& a) const {
    a.buffer(value4).buffer(gradient4).buffer(points).buffer(directions).value(has_directions).value(count);
    a.value(accumulate).value(has_gradient).buffer(radiance).buffer(gradient);
  }
};

// Runs a kernel without the scene's arguments (inscatter_io.cl) over n items.
template <class KernelArgs>
void run_kernel(Kernel& kernel, const KernelArgs& args, size_t n) {
  Kernel::Args a = kernel.args();
  args.set(a);
  kernel.run(n);
}

}  // namespace vrc
