// Throughput of the single-scattering kernel (kernels/ss.cl) on the default OpenCL device, against
// Embree tracing the same shadow rays on the host.
//
//   vrc-bench-ss [points=65536] [samples=16] [repeats=3]
//
// One fog scene (an 8 m box with a floor and three occluding boxes inside), queried at `points`
// random points with `samples` light samples each, once with 1 light and once with 16 (6 point,
// 3 spot, 3 cosine, 2 emissive rectangles = 4 area-light triangles). Every light sits inside the fog
// box, so no shadow segment crosses a medium boundary: rtcOccluded1 on a segment (which would stop at
// a boundary triangle) then answers the same visibility question the kernel's connection answers.
// The kernel does more per connection than the occlusion query: a closest-hit traversal through
// boundaries with the optical depth and its gradient, the light choice (16 importance evaluations
// per sample), the emission profile, the phase function and the product-rule gradient.
// Prints a table and, as the last line, a JSON summary. Not part of the test suite.
#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

#include "device/device.h"
#include "geometry/host_ray.h"
#include "math/fp64.h"
#include "render/ray_queries.h"
#include "render/single_scatter.h"
#include "scene/device_scene.h"
#include "scene/scene.h"

using namespace vrc;

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// CPU seconds of the whole process (every PoCL and TBB thread): on a machine shared with other
// work, the ratio of CPU times says what wall-clock ratios blur.
double cpu_seconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

void add_surface(Scene& s, Mesh m, vec3 albedo, vec3 emission) {
  s.materials.push_back({albedo, emission});
  m.material = int(s.materials.size()) - 1;
  s.meshes.push_back(std::move(m));
}

Light make_light(LightType type, vec3 p, vec3 axis, float I) {
  Light l;
  l.type = type;
  l.position = p;
  l.direction = axis;
  l.intensity = vec3(I);
  l.cutoff_angle = 40.0f;
  l.beam_width = 25.0f;
  return l;
}

Scene fog_scene(bool sixteen) {
  Scene s;
  s.camera.origin = vec3(0, 0, 3.5f);
  s.camera.target = vec3(0, 0, 0);
  Medium m;
  m.sigma_t = vec3(0.2f, 0.3f, 0.4f);
  m.albedo = vec3(0.8f);
  m.g = 0.3f;
  m.boundary = int(s.meshes.size());
  Mesh box = make_box(vec3(-4), vec3(4));
  box.medium = 0;
  s.meshes.push_back(box);
  s.media.push_back(m);
  add_surface(s, make_rectangle(vec3(0, -3.9f, 0), vec3(0, 0, 3.9f), vec3(3.9f, 0, 0)), vec3(0.5f), vec3(0));
  add_surface(s, make_box(vec3(-2.5f, -3.9f, -2.5f), vec3(-1.5f, -1.0f, -1.5f)), vec3(0.5f), vec3(0));
  add_surface(s, make_box(vec3(1.0f, -3.9f, 0.5f), vec3(2.0f, 0.5f, 1.5f)), vec3(0.5f), vec3(0));
  add_surface(s, make_box(vec3(-1.0f, 0.5f, -1.0f), vec3(1.0f, 0.8f, 1.0f)), vec3(0.5f), vec3(0));
  s.lights.push_back(make_light(LightType::Point, vec3(0.3f, 2.5f, -0.4f), vec3(0, -1, 0), 20));
  if (sixteen) {
    const vec3 pts[5] = {{-3, 1, 2}, {2.5f, -1, -2.5f}, {-2, 3, -3}, {3, 2.5f, 3}, {0, -2, 2.5f}};
    for (const vec3& p : pts) s.lights.push_back(make_light(LightType::Point, p, vec3(0, -1, 0), 8));
    s.lights.push_back(make_light(LightType::Spot, vec3(0, 3.5f, 0), vec3(0, -1, 0), 40));
    s.lights.push_back(make_light(LightType::Spot, vec3(-3, 2, -3), vec3(1, -0.6f, 1), 40));
    s.lights.push_back(make_light(LightType::Spot, vec3(3, -3, -3), vec3(-1, 1, 1), 40));
    s.lights.push_back(make_light(LightType::Cosine, vec3(-3.5f, 0, 0), vec3(1, 0, 0), 15));
    s.lights.push_back(make_light(LightType::Cosine, vec3(0, 0, -3.5f), vec3(0, 0.2f, 1), 15));
    s.lights.push_back(make_light(LightType::Cosine, vec3(3.5f, 3.5f, 0), vec3(-1, -1, 0), 15));
    // Two emissive rectangles (two area-light triangles each), facing down and facing +x.
    add_surface(s, make_rectangle(vec3(-1.5f, 3.8f, 1.5f), vec3(0, 0, 0.6f), vec3(0.6f, 0, 0)), vec3(0.5f), vec3(12));
    add_surface(s, make_rectangle(vec3(-3.8f, -1.5f, 1.0f), vec3(0, 0.5f, 0), vec3(0, 0, 0.5f)), vec3(0.5f), vec3(12));
  }
  return s;
}

// One shadow segment: origin, unit direction, [tnear, tfar].
struct Segment {
  float o[3], d[3], tfar;
};

// The connections the kernel traces for this batch, replayed on the host with the kernel's sample
// sequence (shared/stratify.h, shared/rng.h) and the shared light math in FP64 (a choice may differ
// from the kernel's at an FP32 tie of the CDF: negligible for a throughput count): the chosen light,
// the point on it, and nothing where the emission profile is 0 (the kernel skips those before
// tracing).
std::vector<Segment> shadow_segments(const DeviceScene& ds, const std::vector<float>& pts, int samples, uint32_t seed) {
  using namespace fp64;
  const size_t n = pts.size() / 3;
  const double eps = ds.info().ray_epsilon;
  const vrc_medium& med = ds.media[0];
  const double sigma = (double(med.sigma_t.s[0]) + med.sigma_t.s[1] + med.sigma_t.s[2]) / 3;
  std::vector<std::vector<Segment>> per_point(n);
  tbb::parallel_for(size_t(0), n, [&](size_t i) {
    vrc_real3 x{pts[3 * i], pts[3 * i + 1], pts[3 * i + 2]};
    std::vector<double> q;
    double total = 0;
    for (const vrc_light& l : ds.lights) {
      double area = 0;
      vrc_real3 position = from_cl(l.position), axis = from_cl(l.direction), I = from_cl(l.intensity);
      if (l.type == VRC_LIGHT_AREA) {
        const vrc_triangle& t = ds.triangles[l.triangle];
        vrc_real3 nrm = cross(from_cl(t.e1), from_cl(t.e2));
        area = 0.5 * length(nrm);
        axis = nrm / (2 * area);
        position = from_cl(t.v0) + (from_cl(t.e1) + from_cl(t.e2)) * (1.0 / 3.0);
      }
      q.push_back(vrc_light_importance(l.type, 0.2126 * I.x + 0.7152 * I.y + 0.0722 * I.z, position, axis,
                                       l.cos_cutoff, l.cos_beam, l.cutoff, l.inv_transition, area, x, sigma, eps));
      total += q.back();
    }
    const unsigned key = unsigned(vrc_splitmix64((vrc_ulong(seed) << 32) ^ vrc_ulong(i)));
    for (int k = 0; k < samples && total > 0; ++k) {
      vrc_rng rng = vrc_rng_seed(vrc_ulong(i), vrc_ulong(k), vrc_ulong(seed));
      double u_light = vrc_stratified(k, samples, key, 0, &rng);
      double u1 = vrc_stratified(k, samples, key, 1, &rng), u2 = vrc_stratified(k, samples, key, 2, &rng);
      double target = u_light * total, acc = 0;
      size_t j = 0;
      for (; j < q.size(); ++j) {
        acc += q[j];
        if (target < acc && q[j] > 0) break;
      }
      if (j == q.size()) continue;
      const vrc_light& l = ds.lights[j];
      vrc_real3 y;
      bool area_light = l.type == VRC_LIGHT_AREA;
      double profile;
      if (area_light) {
        const vrc_triangle& t = ds.triangles[l.triangle];
        double su = std::sqrt(u1);
        y = from_cl(t.v0) + from_cl(t.e1) * (1 - su) + from_cl(t.e2) * (u2 * su);
        vrc_real3 nrm = normalize(cross(from_cl(t.e1), from_cl(t.e2)));
        double r = std::max(length(y - x), eps);
        profile = vrc_area_cosine_term(nrm, (y - x) / r, r).v;
      } else {
        y = from_cl(l.position);
        double r = std::max(length(y - x), eps);
        profile = vrc_emission_profile_term(l.type, from_cl(l.direction), (y - x) / r, r, l.cos_cutoff, l.cos_beam,
                                            l.cutoff, l.inv_transition)
                      .v;
      }
      if (profile <= 0) continue;
      vrc_real3 v = y - x;
      double r = length(v);
      if (r <= eps) continue;
      Segment s;
      for (int c = 0; c < 3; ++c) s.o[c] = pts[3 * i + c];
      s.d[0] = float(v.x / r);
      s.d[1] = float(v.y / r);
      s.d[2] = float(v.z / r);
      s.tfar = float(area_light ? r - eps : r);  // the kernel stops ray_epsilon short of an emitter
      per_point[i].push_back(s);
    }
  });
  std::vector<Segment> all;
  for (auto& p : per_point) all.insert(all.end(), p.begin(), p.end());
  return all;
}

// Traces every segment with rtcOccluded1 in parallel (TBB); returns the seconds and the count blocked.
double trace_segments(RTCScene scene, const std::vector<Segment>& segs, float eps, size_t& blocked) {
  std::vector<unsigned char> hit(segs.size());
  auto t0 = Clock::now();
  tbb::parallel_for(tbb::blocked_range<size_t>(0, segs.size(), 1024), [&](const tbb::blocked_range<size_t>& r) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    for (size_t i = r.begin(); i != r.end(); ++i) {
      const Segment& s = segs[i];
      RTCRay ray = rtc_ray(s.o, s.d, eps, s.tfar);
      rtcOccluded1(scene, &context, &ray);
      hit[i] = ray.tfar < 0.0f;  // Embree sets tfar = -inf on an occlusion
    }
  });
  double t = seconds_since(t0);
  blocked = 0;
  for (unsigned char h : hit) blocked += h;
  return t;
}

struct Run {
  double kernel_s = 0, embree_s = 0;
  double occlusion_s = 0;  // the kernels' any-hit traversal (kernels/trace.cl) on the same segments
  double kernel_cpu = 0, embree_cpu = 0, occlusion_cpu = 0;  // CPU seconds of the same (best) runs
  size_t segments = 0, blocked = 0, occlusion_blocked = 0;
  double mean_luminance = 0;
};

Run run(std::shared_ptr<Device> device, bool sixteen, const std::vector<float>& pts, const std::vector<float>& dirs,
        int samples, int repeats) {
  DeviceScene ds(device, fog_scene(sixteen));
  InScatterBatch b;
  b.points = pts.data();
  b.directions = dirs.data();
  b.count = pts.size() / 3;
  b.samples = samples;
  b.seed = 1;
  std::vector<float> v(3 * b.count), g(9 * b.count);
  std::vector<Segment> segs = shadow_segments(ds, pts, samples, b.seed);
  std::vector<RaySegment> rays(segs.size());
  for (size_t i = 0; i < segs.size(); ++i)
    rays[i] = {{segs[i].o[0], segs[i].o[1], segs[i].o[2]}, ds.info().ray_epsilon,
               {segs[i].d[0], segs[i].d[1], segs[i].d[2]}, segs[i].tfar};
  DeviceRayBatch batch(ds, rays);
  // Warm-up (program builds or cache loads, first touch), then the three timed in turn, repeat by
  // repeat, so a load that comes and goes on the machine weighs on all three alike.
  single_scatter_device(ds, b, v.data(), g.data());
  std::vector<int> blocked = batch.occluded();
  Run r;
  r.segments = segs.size();
  trace_segments(ds.embree_scene(), segs, ds.info().ray_epsilon, r.blocked);
  r.kernel_s = r.embree_s = r.occlusion_s = 1e30;
  r.kernel_cpu = r.embree_cpu = r.occlusion_cpu = 1e30;
  for (int i = 0; i < repeats; ++i) {
    auto t0 = Clock::now();
    double c0 = cpu_seconds();
    single_scatter_device(ds, b, v.data(), g.data());
    r.kernel_s = std::min(r.kernel_s, seconds_since(t0));
    r.kernel_cpu = std::min(r.kernel_cpu, cpu_seconds() - c0);
    c0 = cpu_seconds();
    r.embree_s = std::min(r.embree_s, trace_segments(ds.embree_scene(), segs, ds.info().ray_epsilon, r.blocked));
    r.embree_cpu = std::min(r.embree_cpu, cpu_seconds() - c0);
    t0 = Clock::now();
    c0 = cpu_seconds();
    blocked = batch.occluded();
    r.occlusion_s = std::min(r.occlusion_s, seconds_since(t0));
    r.occlusion_cpu = std::min(r.occlusion_cpu, cpu_seconds() - c0);
  }
  for (size_t i = 0; i < b.count; ++i) r.mean_luminance += 0.2126 * v[3 * i] + 0.7152 * v[3 * i + 1] + 0.0722 * v[3 * i + 2];
  r.mean_luminance /= double(b.count);
  for (int b : blocked) r.occlusion_blocked += size_t(b);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  const size_t n = argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 65536;
  const int samples = argc > 2 ? std::atoi(argv[2]) : 16;
  const int repeats = argc > 3 ? std::atoi(argv[3]) : 3;
  if (n == 0 || samples < 1 || repeats < 1) {
    std::fprintf(stderr, "usage: vrc-bench-ss [points>0] [samples>0] [repeats>0]\n");
    return 1;
  }
  try {
    std::shared_ptr<Device> device = Device::create("");
    std::vector<float> pts(3 * n), dirs(3 * n);
    vrc_rng rng = vrc_rng_seed(0, 0, 2024);
    for (float& p : pts) p = (2 * vrc_rng_float(&rng) - 1) * 3.6f;
    for (size_t i = 0; i < n; ++i) {
      double z = 2 * vrc_rng_float(&rng) - 1, phi = 2 * M_PI * vrc_rng_float(&rng), s = std::sqrt(1 - z * z);
      dirs[3 * i] = float(s * std::cos(phi));
      dirs[3 * i + 1] = float(s * std::sin(phi));
      dirs[3 * i + 2] = float(z);
    }
    const int threads = tbb::this_task_arena::max_concurrency();
    std::printf("vrc-bench-ss: %zu points x %d light samples, best of %d; OpenCL device: %s; Embree on %d TBB threads\n",
                n, samples, repeats, device->name().c_str(), threads);
    std::printf("note: the kernel's shadow connections also compute transmittance (optical depth and its gradient)\n"
                "      through medium boundaries with closest-hit traversal; Embree answers occlusion only.\n");
    Run runs[2];
    const int light_counts[2] = {1, 16};
    for (int s = 0; s < 2; ++s) {
      runs[s] = run(device, s == 1, pts, dirs, samples, repeats);
      const Run& r = runs[s];
      const double evals = double(n) / r.kernel_s, lsamples = double(n) * samples / r.kernel_s;
      const double traced = double(r.segments) / r.kernel_s, rays = double(r.segments) / r.embree_s;
      std::printf("%2d light%s  kernel %.3f s: %.3g evaluations/s, %.3g light samples/s (%.3g traced connections/s)\n",
                  light_counts[s], s ? "s" : " ", r.kernel_s, evals, lsamples, traced);
      std::printf("           Embree rtcOccluded1 %.3f s: %zu shadow rays (%.1f%% blocked), %.3g rays/s\n", r.embree_s,
                  r.segments, 100.0 * double(r.blocked) / double(std::max<size_t>(r.segments, 1)), rays);
      std::printf("           kernel light samples/s / Embree rays/s = %.3f (traced connections/s / rays/s = %.3f)\n",
                  lsamples / rays, traced / rays);
      const double occ = double(r.segments) / r.occlusion_s;
      std::printf("           like for like: kernel any-hit occlusion %.3f s (%.1f%% blocked), %.3g rays/s = %.3f of Embree\n",
                  r.occlusion_s, 100.0 * double(r.occlusion_blocked) / double(std::max<size_t>(r.segments, 1)), occ,
                  occ / rays);
      std::printf("           CPU seconds: kernel %.3f, Embree %.3f, occlusion %.3f; full %.3f, like for like %.3f of Embree\n",
                  r.kernel_cpu, r.embree_cpu, r.occlusion_cpu,
                  (double(n) * samples / r.kernel_cpu) / (double(r.segments) / r.embree_cpu), r.embree_cpu / r.occlusion_cpu);
    }
    const double ratio = runs[1].kernel_s / runs[0].kernel_s;
    std::printf("time per point, 16 lights / 1 light: %.2f\n", ratio);
    std::printf(
        "{\"points\": %zu, \"samples\": %d, \"device\": \"%s\", \"tbb_threads\": %d, "
        "\"kernel_evals_per_s_1\": %.4g, \"kernel_light_samples_per_s_1\": %.4g, \"embree_rays_per_s_1\": %.4g, "
        "\"rays_1\": %zu, \"kernel_evals_per_s_16\": %.4g, \"kernel_light_samples_per_s_16\": %.4g, "
        "\"embree_rays_per_s_16\": %.4g, \"rays_16\": %zu, \"time_per_point_ratio_16_over_1\": %.3f, "
        "\"kernel_samples_over_embree_rays_1\": %.4f, \"kernel_samples_over_embree_rays_16\": %.4f, "
        "\"occlusion_over_embree_1\": %.4f, \"occlusion_over_embree_16\": %.4f}\n",
        n, samples, device->name().c_str(), threads, double(n) / runs[0].kernel_s,
        double(n) * samples / runs[0].kernel_s, double(runs[0].segments) / runs[0].embree_s, runs[0].segments,
        double(n) / runs[1].kernel_s, double(n) * samples / runs[1].kernel_s,
        double(runs[1].segments) / runs[1].embree_s, runs[1].segments, ratio,
        (double(n) * samples / runs[0].kernel_s) / (double(runs[0].segments) / runs[0].embree_s),
        (double(n) * samples / runs[1].kernel_s) / (double(runs[1].segments) / runs[1].embree_s),
        runs[0].embree_s / runs[0].occlusion_s, runs[1].embree_s / runs[1].occlusion_s);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vrc-bench-ss: %s\n", e.what());
    return 1;
  }
  return 0;
}
