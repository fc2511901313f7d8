#include "render/camera_pass.h"

#include <tbb/parallel_for.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include "geometry/host_ray.h"
#include "math/host_sampling.h"
#include "scene/device_scene.h"
#include "scene/host_medium.h"
#include "math/fp64.h"  // fp64::vrc_split_owns
#include "shared/camera.h"
#include "shared/rng.h"
#include "shared/streams.h"

namespace vrc {
namespace {

vec3 v3(const cl_float4& v) { return vec3(v.s[0], v.s[1], v.s[2]); }
vec3 exp_neg(const vec3& tau) { return vec3(std::exp(-tau.x), std::exp(-tau.y), std::exp(-tau.z)); }

// Where a marched ray ended: on a surface (tri >= 0) at `position`, with transmittance tr.
struct RayEnd {
  int tri = -1;
  int medium = -1;  // the medium the ray arrived in
  vec3 position;
  vec3 tr{1.0f};
};

// The strata of a medium interval of density integral D (march_ray's comment): its optical depth
// tau = sigma D in the smallest extinction channel sigma, the share of the interval's scattering
// 1 - e^(-tau) (or its limit tau for tiny values: then uniform strata), and how many points, from
// the share of the most scattering channel times the transmittance to the interval, at least one.
struct Strata {
  float tau, share;
  int n;
};
Strata strata(float sigma, float sigma_max, float D, int points_per_ray, const vec3& tr) {
  Strata s;
  s.tau = sigma * D;
  s.share = s.tau > 1e-4f ? -std::expm1(-s.tau) : s.tau;
  const float share_max = -std::expm1(-sigma_max * D);
  s.n = std::clamp(int(std::ceil(float(points_per_ray) * share_max * max_component(tr))), 1, std::max(points_per_ray, 1));
  return s;
}

MarchPoint march_point(const vec3& o, const vec3& d, float s, const vec3& weight, float travelled, int medium,
                       uint32_t pixel) {
  MarchPoint mp;
  mp.position = o + d * s;
  mp.weight = weight;
  mp.direction = d;
  mp.depth = travelled + s;
  mp.medium = medium;
  mp.pixel = pixel;
  return mp;
}

// The march points of a medium's interval [0, t] (march_ray's stratification), stratified in the
// optical depth sigma D(s) of the smallest extinction channel sigma, D the medium's density
// integral (scene/host_medium.h: tabulated in a grid, the one exact step {0, t} in a homogeneous
// medium, where the inversion below is the closed form s = -ln(1 - u share) / sigma).
// A point at D(s) = target has pdf sigma rho(s) e^(-sigma D) / share, so its weight
// Tr sigma_s / pdf = e^(-k D) k_s rho share / (sigma rho e^(-sigma D)) needs no division by the
// density rho: scale * tr * k_s * share * e^(-(k - sigma) D) / (sigma n). Updates tr.
void march_segment(const HostMedium& m, const vec3& o, const vec3& d, float t, float travelled, int medium,
                   vrc_rng& rng, const vec3& scale, uint32_t pixel, int points_per_ray, vec3& tr,
                   std::vector<MarchPoint>& out) {
  const std::vector<float> D = m.density_integral(o, d, t);
  const float h = t / float(D.size() - 1), total = D.back();
  const vec3 k = m.sigma_t(), ks = m.sigma_s();
  const float sigma = std::min(k.x, std::min(k.y, k.z));
  if (max_component(ks) > 0.0f && total > 0.0f) {
    const auto [tau, share, n] = strata(sigma, max_component(k), total, points_per_ray, tr);
    for (int j = 0; j < n; ++j) {
      const float u = (float(j) + vrc_rng_float(&rng)) / float(n);
      float s, Ds;
      vec3 w;
      if (tau > 1e-4f) {
        Ds = std::min(-std::log1p(-u * share) / sigma, total);
        const size_t i = std::min(size_t(std::upper_bound(D.begin(), D.end(), Ds) - D.begin()), D.size() - 1) - 1;
        const float step = D[i + 1] - D[i];
        s = (float(i) + (step > 0.0f ? (Ds - D[i]) / step : 0.5f)) * h;
        w = exp_neg((k - vec3(sigma)) * Ds) * ks * (share / (sigma * float(n)));
      } else {  // optically thin: uniform in distance, weight Tr sigma_s t / n
        s = std::min(u * t, t);
        const size_t i = std::min(size_t(s / h), D.size() - 2);
        const float rho = (D[i + 1] - D[i]) / h;
        Ds = D[i] + rho * (s - float(i) * h);
        w = exp_neg(k * Ds) * ks * (rho * t / float(n));
      }
      out.push_back(march_point(o, d, s, scale * tr * w, travelled, medium, pixel));
    }
  }
  tr = tr * exp_neg(k * total);
}

// One medium interval [0, t] of a marched ray: march points where the split owns it, else only its
// transmittance (e^(-sigma_t D(t)), D = t in a homogeneous medium). Updates tr.
void march_interval(const HostMedium& m, bool marched, const vec3& o, const vec3& d, float t, float travelled,
                    int medium, vrc_rng& rng, const vec3& scale, uint32_t pixel, int points_per_ray, vec3& tr,
                    std::vector<MarchPoint>& out) {
  if (!marched)
    tr = tr * exp_neg(m.sigma_t() * m.density_integral(o, d, t).back());
  else
    march_segment(m, o, d, t, travelled, medium, rng, scale, pixel, points_per_ray, tr, out);
}

// Follows o + t d through the medium boundaries it crosses, starting in `medium`, and places march
// points in every medium whose segments at interaction depth `depth` the split owns, with weight
// scale * Tr(o -> x) sigma_s / pdf. Stops at the first surface or when the ray leaves.
//
// The points of a medium interval [0, t] are stratified in optical depth: with sigma the smallest
// extinction channel, s_k = -ln(1 - u_k (1 - e^(-sigma t))) / sigma for u_k jittered in N strata, so
// every point carries the same share (1 - e^(-sigma t)) / N of the light the interval can scatter:
// in a dense medium they crowd into the first mean free paths, which is where the light it scatters
// toward the eye comes from, and none are wasted where the transmittance is nil. N grows with that
// share times the transmittance to the interval (points_per_ray for an opaque interval in front),
// at least one. Unbiased for the interval's integral given exact Li.
RayEnd march_ray(const DeviceScene& scene, vec3 o, const vec3& d, int medium, vrc_rng& rng, const vec3& scale,
                 uint32_t pixel, int points_per_ray, const fp64::vrc_cache_split& split, int depth,
                 std::vector<MarchPoint>& out, float start_tmin = 0.0f) {
  RayEnd end;
  float travelled = 0.0f, tmin = start_tmin;
  for (int crossing = 0; crossing < 256; ++crossing) {
    float t = 0.0f;
    int tri = scene.closest_hit(o, d, tmin, t);
    if (tri < 0) return end;  // left the scene (and every medium with it)
    if (medium >= 0)
      march_interval(HostMedium(scene, medium), fp64::vrc_split_owns(split, depth, scene.media[size_t(medium)].g) != 0,
                     o, d, t, travelled, medium, rng, scale, pixel, points_per_ray, end.tr, out);
    const vrc_triangle& hit = scene.triangles[tri];
    o = o + d * t;
    travelled += t;
    if (hit.medium < 0) {  // a surface: the end of this ray
      end.tri = tri;
      end.medium = medium;
      end.position = o;
      return end;
    }
    medium = scene.medium_after(hit, d);
    tmin = leave_tmin(hit, d);  // past this boundary's rounding only, as the kernels do
    if (max_component(end.tr) < 1e-7f) return end;  // nothing behind this can be seen
  }
  return end;
}

}  // namespace

float pixel_angle(const vrc_scene_info& info) {
  const vec3 right = v3(info.cam_right);
  return vrc_pixel_angle(std::sqrt(dot(right, right)), info.width);
}

std::vector<MarchPoint> camera_pass(const DeviceScene& scene, const CameraPassOptions& opt,
                                    std::vector<SurfacePoint>* surfaces) {
  const vrc_scene_info& info = scene.info();
  const int width = info.width, height = info.height, spp = opt.spp;
  const vec3 origin = v3(info.cam_origin), forward = v3(info.cam_forward), right = v3(info.cam_right),
             up = v3(info.cam_up);
  std::vector<std::vector<MarchPoint>> per_pixel(size_t(width) * height);
  std::vector<std::vector<SurfacePoint>> surfaces_per_pixel(surfaces ? per_pixel.size() : 0);

  tbb::parallel_for(tbb::blocked_range<size_t>(0, per_pixel.size(), 16), [&](const tbb::blocked_range<size_t>& range) {
    for (size_t pixel = range.begin(); pixel != range.end(); ++pixel) {
      std::vector<MarchPoint>& out = per_pixel[pixel];
      const int px = int(pixel % width), py = int(pixel / width);
      if (px % opt.pixel_stride != 0 || py % opt.pixel_stride != 0) continue;
      for (int s = 0; s < spp; ++s) {
        // The kernels' camera model (shared/camera.h); its own random stream.
        vrc_rng rng = vrc_rng_seed(vrc_ulong(pixel), vrc_ulong(s), vrc_ulong(opt.seed) ^ VRC_STREAM_CAMERA_PASS);
        float u1 = vrc_rng_float(&rng), u2 = vrc_rng_float(&rng);
        float sx, sy;
        vrc_camera_plane(px, py, width, height, u1, u2, &sx, &sy);
        vec3 d = normalize(forward + right * sx + up * sy);
        const size_t first_of_ray = out.size();
        RayEnd end = march_ray(scene, origin, d, info.camera_medium, rng, vec3(1.0f), uint32_t(pixel),
                               opt.points_per_ray, opt.split, 0, out);
        for (size_t i = first_of_ray; i < out.size(); ++i) out[i].sample = s;
        if (end.tri < 0 || (opt.gather_rays <= 0 && !surfaces)) continue;
        const vrc_triangle& tri = scene.triangles[end.tri];
        const vec3 albedo = v3(scene.materials[tri.material].albedo);
        if (max_component(albedo * end.tr) <= 0.0f) continue;
        vec3 n = triangle_normal(tri);
        if (dot(d, n) > 0.0f) n = -n;  // both sides reflect, as in the kernels
        if (surfaces)
          surfaces_per_pixel[pixel].push_back(
              {end.position, n, end.tr * albedo, length(end.position - origin), end.tri, end.medium, uint32_t(pixel), s});
        if (opt.gather_rays <= 0) continue;
        const vec3 scale = end.tr * albedo * (1.0f / float(opt.gather_rays));
        for (int k = 0; k < opt.gather_rays; ++k) {
          // Stratified in the first coordinate (cos^2 of the angle to the normal).
          float g1 = (float(k) + vrc_rng_float(&rng)) / float(opt.gather_rays), g2 = vrc_rng_float(&rng);
          vec3 wi = cosine_direction(g1, g2, n);
          const size_t first = out.size();
          // From a surface in vacuum too: its gather rays may enter media farther on (a floor
          // outside a fog box is lit by what the fog scatters onto it).
          // From the surface point itself, past its plane's rounding (as the kernels' rays leave it).
          march_ray(scene, end.position, wi, end.medium, rng, scale, uint32_t(pixel), opt.gather_points_per_ray,
                    opt.split, 1, out, leave_tmin(tri, wi));
          // Distance from the camera, for the screen-space radius limits of records placed here.
          for (size_t i = first; i < out.size(); ++i) {
            out[i].depth = length(out[i].position - origin);
            out[i].sample = s;
          }
        }
      }
    }
  });
  size_t total = 0;
  for (const auto& v : per_pixel) total += v.size();
  std::vector<MarchPoint> points;
  points.reserve(total);
  for (const auto& v : per_pixel) points.insert(points.end(), v.begin(), v.end());
  if (surfaces) {
    surfaces->clear();
    for (const auto& v : surfaces_per_pixel) surfaces->insert(surfaces->end(), v.begin(), v.end());
  }
  return points;
}

}  // namespace vrc
