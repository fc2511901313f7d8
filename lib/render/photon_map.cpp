#include "render/photon_map.h"

#include <tbb/parallel_for.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <random>
#include <utility>
#include "core/error.h"
#include "cache/ball_grid.h"
#include "render/camera_pass.h"
#include "render/kernel_bias.h"
#include "render/pm_pass_noise.h"
#include "render/scene_kernel.h"
#include "scene/device_scene.h"
#include "shared/streams.h"
#include "math/fp64.h"  // fp64::vrc_hg_eval

namespace vrc {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
vec3 v3(const cl_float4& v) { return vec3(v.s[0], v.s[1], v.s[2]); }

// The layout of kernels/pm.cl's vrc_photon.
struct DevicePhoton {
  cl_float4 position, power, direction, normal;
};

struct Photon {
  vec3 position, power, direction, normal;
  int medium;  // volume photons: their medium; surface photons: -1
  int half;    // its path's index parity: the two halves of a map are independent (render/kernel_bias.h)
};

struct PhotonMaps {
  std::vector<Photon> volume, surface;
  long long emitted = 0;
};

// Traces `count` photon paths in launches of at most 2^18, two passes each (count, then store at
// the prefix-summed offsets: the maps do not depend on the device's scheduling).
PhotonMaps trace_photons(const DeviceScene& scene, long long count, uint32_t seed, int max_depth, int rr_depth,
                         const std::function<void(double)>& progress) {
  PhotonMaps maps;
  maps.emitted = count;
  if (scene.info().light_count == 0) return maps;
  Device& device = scene.device();
  const long long launch = 1 << 18;
  const cl_float scale = cl_float(1.0 / double(count));
  for (long long first = 0; first < count; first += launch) {
    const cl_int n = cl_int(std::min(launch, count - first));
    // Both passes take the same leading arguments: the paths' range and how to trace them.
    const PhotonPaths paths{cl_int(first), n, seed, scale, max_depth, rr_depth};
    Buffer counts(device, size_t(n) * sizeof(cl_int));
    SceneKernel(scene, "pm.cl", "vrc_pm_count").run(PhotonCountArgs{paths, counts.mem()}, size_t(n));
    std::vector<cl_int> c(static_cast<size_t>(n)), offsets(static_cast<size_t>(n));
    counts.read(device, c.data(), c.size() * sizeof(cl_int));
    long long total = 0;
    for (size_t i = 0; i < c.size(); ++i) {
      offsets[i] = cl_int(total);
      total += c[i];
    }
    require(total < (1LL << 31), "photon tracing: more than 2^31 photon records in one launch; emit fewer photons",
            VRC_ERROR_OUT_OF_MEMORY);
    if (total > 0) {
      Buffer offsets_buf = Buffer::upload(device, offsets);
      Buffer photons(device, size_t(total) * sizeof(DevicePhoton));
      SceneKernel(scene, "pm.cl", "vrc_pm_store")
          .run(PhotonStoreArgs{paths, offsets_buf.mem(), photons.mem()}, size_t(n));
      std::vector<DevicePhoton> out(static_cast<size_t>(total));
      photons.read(device, out.data(), out.size() * sizeof(DevicePhoton));
      size_t path = 0;  // the path that wrote record r: offsets[path] <= r < offsets[path + 1]
      for (size_t r = 0; r < out.size(); ++r) {
        while (path + 1 < offsets.size() && size_t(offsets[path + 1]) <= r) ++path;
        const DevicePhoton& p = out[r];
        Photon q{v3(p.position), v3(p.power), v3(p.direction), v3(p.normal), int(p.position.s[3]),
                 int((first + (long long)path) & 1)};
        // A non-finite record would poison every estimate around it: never kept (and never expected).
        if (!(std::isfinite(q.power.x) && std::isfinite(q.power.y) && std::isfinite(q.power.z))) continue;
        (q.medium >= 0 ? maps.volume : maps.surface).push_back(q);
      }
    }
    progress(double(first + n) / double(count));
  }
  return maps;
}

// Volume of the media: the divergence theorem over each closed boundary (outward normals).
double media_volume(const DeviceScene& scene) {
  double v = 0;
  for (const vrc_triangle& t : scene.triangles) {
    if (t.medium < 0) continue;
    const vec3 a = v3(t.v0), b = a + v3(t.e1), c = a + v3(t.e2);
    v += double(dot(a, cross(b, c))) / 6.0;
  }
  return std::fabs(v);
}

// Area of the surfaces that reflect (albedo > 0): where surface photons can land.
double reflecting_area(const DeviceScene& scene) {
  double a = 0;
  for (const vrc_triangle& t : scene.triangles)
    if (t.medium < 0 && max_component(v3(scene.materials[size_t(t.material)].albedo)) > 0.0f)
      a += 0.5 * double(length(cross(v3(t.e1), v3(t.e2))));
  return a;
}

// The squared radii of the ladder (render/kernel_bias.h) over r.
struct Rungs {
  float r2[kRungs];
  explicit Rungs(float r) {
    for (int j = 0; j < kRungs; ++j) r2[j] = (kLadder[j] * r) * (kLadder[j] * r);
  }
};

// In-scattered radiance at a march point x toward the eye (direction -d of travel d):
//   L(x, -d) = sum over volume photons p within r of p(d . -w_p) Phi_p / (sigma_s(p) 4/3 pi r^3),
// photons of x's medium only; the photons carry Phi_p / sigma_s(p) (kernels/pm.cl): the ball
// averages the fluence, and the march weight multiplies by sigma_s(x). Returned as the sums before
// the ball's volume, per photon half and ladder radius (the grid finds photons within the widest).
LadderSums in_scattered_sums(const DeviceScene& scene, const std::vector<Photon>& photons, const BallGrid& grid,
                             const Rungs& rungs, const MarchPoint& m) {
  LadderSums s{};
  if (photons.empty()) return s;
  const vrc_medium& med = scene.media[size_t(m.medium)];
  grid.query(m.position, [&](uint32_t id) {
    const Photon& p = photons[id];
    if (p.medium != m.medium) return true;
    const vec3 v = p.position - m.position;
    const float d2 = dot(v, v);
    if (!(d2 < rungs.r2[0])) return true;
    const vec3 phi = p.power * float(fp64::vrc_hg_eval(-double(dot(m.direction, p.direction)), double(med.g)));
    for (int j = 0; j < kRungs && d2 < rungs.r2[j]; ++j) s.sum[p.half][j] = s.sum[p.half][j] + phi;
    return true;
  });
  return s;
}

// Reflected radiance at a first surface point, divided by its albedo (the point's weight holds
// it): E / pi with the irradiance E = sum over surface photons on the same side of the same
// surface within r (and within 0.1 r of its plane) of Phi_p / (pi r^2); sums as above.
LadderSums reflected_sums(const std::vector<Photon>& photons, const BallGrid& grid, const Rungs& rungs,
                          const SurfacePoint& q) {
  LadderSums s{};
  if (photons.empty()) return s;
  grid.query(q.position, [&](uint32_t id) {
    const Photon& p = photons[id];
    if (!(dot(p.normal, q.normal) > 0.9f)) return true;
    const vec3 v = p.position - q.position;
    const float d2 = dot(v, v), h = dot(v, q.normal), h2 = 1e2f * h * h;  // (h / 0.1)^2 against r^2
    for (int j = 0; j < kRungs && d2 < rungs.r2[j] && h2 < rungs.r2[j]; ++j) s.sum[p.half][j] = s.sum[p.half][j] + p.power;
    return true;
  });
  return s;
}

// Adds weight * estimate / spp of the queries `order` lists (indices into points) to their pixels in
// `acc`, `bias` and `noise`, in chunks: the ladder's sums are kept for one chunk at a time.
// `volume[j]`: the estimate's divisor at rung j.
template <class Point, class Gather>
void accumulate(const std::vector<Point>& points, const std::vector<uint32_t>& order, const Gather& gather,
                const double volume[kRungs], int spp, std::vector<double>& acc, KernelBias& bias, PmPassNoise& noise) {
  if (!(volume[kOwnRung] > 0)) return;  // an empty map (radius 0): nothing to add
  const size_t chunk = size_t(1) << 18;
  std::vector<LadderSums> sums;
  for (size_t first = 0; first < order.size(); first += chunk) {
    const size_t n = std::min(chunk, order.size() - first);
    sums.resize(n);
    tbb::parallel_for(size_t(0), n, [&](size_t i) { sums[i] = gather(points[order[first + i]]); });
    for (size_t i = 0; i < n; ++i) {
      const Point& q = points[order[first + i]];
      const vec3 w = q.weight * (1.0f / float(spp));
      const vec3 own = sums[i].own();
      for (int c = 0; c < 3; ++c) acc[3 * q.pixel + c] += double(w[c]) * double(own[c]) / volume[kOwnRung];
      bias.add(q.pixel, q.sample, w, sums[i], volume);
      noise.add(q.pixel, q.sample, w, sums[i], volume[kOwnRung]);
    }
  }
}

// The points of the pixels `first` marks, then the others, each in their own order (so that each
// pixel's sums run in the points' order, whichever part it is in).
template <class Point>
std::pair<std::vector<uint32_t>, std::vector<uint32_t>> split_by_pixel(const std::vector<Point>& points,
                                                                      const std::vector<char>& first) {
  std::pair<std::vector<uint32_t>, std::vector<uint32_t>> parts;
  for (size_t i = 0; i < points.size(); ++i) (first[points[i].pixel] ? parts.first : parts.second).push_back(uint32_t(i));
  return parts;
}

}  // namespace

PhotonMapIntegrator::PhotonMapIntegrator(Device& device) : device_(device), surface_(device) {}

void PhotonMapIntegrator::render(const DeviceScene& scene, const OptionMap& options,
                                 const ProgressFn& progress, std::vector<float>& rgb, RenderStats& stats) {
  const PmOptions opt = PmOptions::from(options);  // read once (render/options.h)
  auto start = Clock::now();
  const vrc_scene_info& info = scene.info();
  const size_t pixels = size_t(info.width) * info.height;
  const int spp = opt.spp;
  const uint32_t seed = uint32_t(opt.seed);
  auto check_cancel = [&](double p) {
    if (progress && !progress(p)) fail(VRC_ERROR_CANCELLED, "render cancelled by the progress callback");
  };

  // Surface term, as rc's (render/radiance_cache.cpp): paths whose first interaction from the eye is
  // at a surface, stopped after the direct light there; the camera segments before it only
  // attenuate and take single scattering from the lights by direct connections, in every medium
  // (photon estimates serve any phase function: none is path traced).
  const fp64::vrc_cache_split split = fp64::vrc_cache_split_make(VRC_SPLIT_CAMERA, VRC_SPLIT_EVERY_MEDIUM);
  PathTraceParams surface_params = surface_term_params(opt.spp, opt.surface_spp, opt.seed, opt.rr_depth,
                                                       opt.direct_lights, kDirectAtFirstSurface, split);
  RenderStats surface_stats;
  std::vector<float> surface, surface_half;
  surface_params.first_half = &surface_half;
  auto t0 = Clock::now();
  surface_.trace(scene, surface_params, nullptr, surface, surface_stats);
  stats.extra["time.surface"] = seconds_since(t0);
  // The progress follows the stages' usual shares of a pass's time (32 px, 2^18 photons:
  // surface term 4-6 %, photons 60-80 %, camera pass under 1 %, the gather 15-36 %), so that its
  // time over its progress predicts the pass's (auto's race of pm, render/auto_choice.h).
  check_cancel(0.05);

  t0 = Clock::now();
  const long long photons = (long long)opt.photons;
  PhotonMaps maps = trace_photons(scene, photons, seed ^ VRC_STREAM_PHOTONS, opt.max_depth,
                                  opt.rr_depth, [&](double p) { check_cancel(0.05 + 0.75 * p); });
  stats.extra["time.photons"] = seconds_since(t0);

  // Camera pass: march points in every medium, and the first diffuse surface of each camera ray.
  t0 = Clock::now();
  CameraPassOptions cp;
  cp.spp = spp;
  cp.seed = seed;
  cp.points_per_ray = opt.march_points;
  cp.split = split;
  std::vector<SurfacePoint> surface_points;
  std::vector<MarchPoint> march = camera_pass(scene, cp, &surface_points);
  stats.extra["time.camera_pass"] = seconds_since(t0);
  check_cancel(0.85);

  // Radii: fixed per map. pm_radius > 0 sets both (world units); else each holds pm_k photons at
  // the map's mean density, over the media's volume or the reflecting surfaces' area.
  t0 = Clock::now();
  const float k = float(opt.pm_k), fixed = float(opt.pm_radius);
  const double volume = media_volume(scene), area = reflecting_area(scene);
  const float r_volume = fixed > 0 ? fixed
                         : maps.volume.empty() ? 0.0f
                                               : float(std::cbrt(3.0 * k * volume / (4.0 * M_PI * double(maps.volume.size()))));
  const float r_surface = fixed > 0 ? fixed
                          : maps.surface.empty() ? 0.0f
                                                 : float(std::sqrt(k * area / (M_PI * double(maps.surface.size()))));
  const vec3 lo = v3(info.bounds_lo), hi = v3(info.bounds_hi);
  const float extent = std::max(max_component(hi - lo), 1e-6f);
  // The grids find photons within the ladder's widest radius (render/kernel_bias.h).
  BallGrid volume_grid(kLadder[0], lo, extent), surface_grid(kLadder[0], lo, extent);
  for (size_t i = 0; i < maps.volume.size(); ++i) volume_grid.insert(uint32_t(i), maps.volume[i].position, r_volume);
  for (size_t i = 0; i < maps.surface.size(); ++i) surface_grid.insert(uint32_t(i), maps.surface[i].position, r_surface);

  // Pixel = surface term + sum over march points of weight * L + over first surface points of
  // weight * E / pi, averaged over the camera rays; the same sums on the ladder of radii give the
  // kernel's bias.
  const Rungs volume_rungs(r_volume), surface_rungs(r_surface);
  double ball[kRungs], disc[kRungs];
  for (int j = 0; j < kRungs; ++j) {
    const double rv = double(kLadder[j]) * r_volume, rs = double(kLadder[j]) * r_surface;
    ball[j] = 4.0 / 3.0 * M_PI * rv * rv * rv;
    disc[j] = M_PI * (M_PI * rs * rs);  // E / pi: the disc's area times pi
  }
  std::vector<double> acc(3 * pixels, 0.0);
  KernelBias bias(pixels, spp);
  PmPassNoise noise(pixels, spp);
  auto in_scattered = [&](const MarchPoint& m) {
    return in_scattered_sums(scene, maps.volume, volume_grid, volume_rungs, m);
  };
  auto reflected = [&](const SurfacePoint& q) { return reflected_sums(maps.surface, surface_grid, surface_rungs, q); };
  // A random eighth of the pixels (the same every pass) is gathered first, and its noise handed to
  // early_noise: auto's race reads it before the gather ends (on cornell_aniso at 32 px the gather
  // is a third of the pass). Each pixel's sums keep the points' order: the image is the same bits.
  std::vector<char> probe(pixels, 0);
  std::vector<uint32_t> probe_pixels;
  std::mt19937_64 pick(0x5EEDu);
  for (size_t p = 0; p < pixels; ++p)
    if (std::uniform_int_distribution<int>(0, 7)(pick) == 0) {
      probe[p] = 1;
      probe_pixels.push_back(uint32_t(p));
    }
  const auto march_parts = split_by_pixel(march, probe);
  const auto surface_parts = split_by_pixel(surface_points, probe);
  accumulate(march, march_parts.first, in_scattered, ball, spp, acc, bias, noise);
  accumulate(surface_points, surface_parts.first, reflected, disc, spp, acc, bias, noise);
  {
    std::vector<float> so_far = surface;
    for (size_t p = 0; p < 3 * pixels; ++p) so_far[p] += float(acc[p]);
    const double eighth = PmPassNoise::rel_mse_of(probe_pixels, so_far, noise.variance(surface, surface_half));
    stats.extra["pm.noise_estimate_eighth"] = eighth;
    if (early_noise) early_noise(eighth);
  }
  check_cancel(0.87);
  accumulate(march, march_parts.second, in_scattered, ball, spp, acc, bias, noise);
  accumulate(surface_points, surface_parts.second, reflected, disc, spp, acc, bias, noise);
  rgb = surface;
  for (size_t p = 0; p < 3 * pixels; ++p) rgb[p] += float(acc[p]);
  stats.extra["time.estimate"] = seconds_since(t0);
  // The part of the error every pass shares (issue 29's convention; docs/photon-mapping.md, "Bias").
  const KernelBias::Estimate b = bias.estimate(rgb);
  stats.extra["bias_estimate"] = b.bias;
  stats.extra["bias_estimate_stderr"] = b.stderr_;
  // The pass's own noise, from its halves (render/pm_pass_noise.h): what auto predicts pm from.
  const std::vector<float> variance = noise.variance(surface, surface_half);
  stats.extra["pm.noise_estimate"] = PmPassNoise::rel_mse(rgb, std::vector<double>(variance.begin(), variance.end()));
  stats.images["pm.noise_variance"] = variance;
  stats.extra["pm.bias.outer_step"] = b.outer_step;
  stats.extra["pm.bias.cross_step"] = b.cross_step;
  stats.extra["pm.bias.inner_step"] = b.inner_step;
  stats.extra["pm.bias.rho"] = b.rho;
  // Its steps per pixel channel, for the progressive renderer to pool over the passes
  // (render/pass_kernel_bias.h).
  stats.images["pm.bias.outer_step"] = bias.outer_step();
  stats.images["pm.bias.outer_step_product"] = bias.outer_step_product();
  stats.images["pm.bias.inner_step"] = bias.inner_step();

  stats.time_s = seconds_since(start);
  stats.samples = (long long)pixels * spp;
  stats.samples_per_second = stats.time_s > 0 ? double(stats.samples) / stats.time_s : 0.0;
  stats.invalid_samples = surface_stats.invalid_samples;
  stats.extra["pm.photons_emitted"] = double(maps.emitted);
  stats.extra["pm.volume_photons"] = double(maps.volume.size());
  stats.extra["pm.surface_photons"] = double(maps.surface.size());
  stats.extra["pm.radius_volume"] = r_volume;
  stats.extra["pm.radius_surface"] = r_surface;
  if (progress) progress(1.0);
}

}  // namespace vrc
