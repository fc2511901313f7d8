#include "render/camera_pass.h"

#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include "scene/device_scene.h"
#include "math/fp64.h"  // fp64::vrc_hg_is_isotropic
#include "shared/rng.h"

namespace vrc {
namespace {

vec3 v3(const cl_float4& v) { return vec3(v.s[0], v.s[1], v.s[2]); }
vec3 exp_neg(const vec3& tau) { return vec3(std::exp(-tau.x), std::exp(-tau.y), std::exp(-tau.z)); }

// Closest hit of o + t d for t in (tmin, inf) through Embree; returns the triangle or -1.
int trace(RTCScene scene, const vec3& o, const vec3& d, float tmin, float& t) {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  rh.ray.org_x = o.x;
  rh.ray.org_y = o.y;
  rh.ray.org_z = o.z;
  rh.ray.dir_x = d.x;
  rh.ray.dir_y = d.y;
  rh.ray.dir_z = d.z;
  rh.ray.tnear = tmin;
  rh.ray.tfar = std::numeric_limits<float>::infinity();
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.time = 0.0f;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene, &context, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return -1;
  t = rh.ray.tfar;
  return int(rh.hit.primID);
}

// Where a marched ray ended: on a surface (tri >= 0) at `position`, with transmittance tr.
struct RayEnd {
  int tri = -1;
  int medium = -1;  // the medium the ray arrived in
  vec3 position;
  vec3 tr{1.0f};
};

struct MarchSteps {
  float per_mfp;
  int min_steps;
};

// Follows o + t d through the medium boundaries it crosses, starting in `medium`, appending one
// jittered point per step (offset u_offset of a step) in every medium `marched` accepts, with
// weight scale * Tr(o -> x) sigma_s dt. Stops at the first surface or when the ray leaves.
template <class Marched>
RayEnd march_ray(const DeviceScene& scene, vec3 o, const vec3& d, int medium, float u_offset, const vec3& scale,
                 uint32_t pixel, MarchSteps steps, Marched&& marched, std::vector<MarchPoint>& out) {
  const float eps = scene.info().ray_epsilon;
  RayEnd end;
  float travelled = 0.0f, tmin = 0.0f;
  for (int crossing = 0; crossing < 256; ++crossing) {
    float t = 0.0f;
    int tri = trace(scene.embree_scene(), o, d, tmin, t);
    if (tri < 0) return end;  // left the scene (and every medium with it)
    if (medium >= 0) {
      const vrc_medium& m = scene.media[medium];
      vec3 sigma_t = v3(m.sigma_t), sigma_s = v3(m.sigma_s);
      if (marched(m)) {
        float smax = max_component(sigma_t);
        float dt = smax > 0.0f ? 1.0f / (steps.per_mfp * smax) : t;
        dt = std::min(dt, t / float(steps.min_steps));
        // Stratified march: one jittered point per step; unbiased for the interval's integral.
        for (float tk = u_offset * dt; tk < t; tk += dt) {
          MarchPoint mp;
          mp.position = o + d * tk;
          mp.weight = scale * end.tr * exp_neg(sigma_t * tk) * sigma_s * dt;
          mp.direction = d;
          mp.depth = travelled + tk;
          mp.medium = medium;
          mp.pixel = pixel;
          out.push_back(mp);
        }
      }
      end.tr = end.tr * exp_neg(sigma_t * t);
    }
    const vrc_triangle& hit = scene.triangles[tri];
    o = o + d * t;
    travelled += t;
    if (hit.medium < 0) {  // a surface: the end of this ray
      end.tri = tri;
      end.medium = medium;
      end.position = o;
      return end;
    }
    vec3 n = cross(v3(hit.e1), v3(hit.e2));
    medium = dot(d, n) < 0.0f ? hit.medium : scene.media[hit.medium].parent;
    tmin = eps;
    if (max_component(end.tr) < 1e-7f) return end;  // nothing behind this can be seen
  }
  return end;
}

// Cosine-weighted direction about n (the distribution of kernels/device/sampling.h).
vec3 cosine_direction(float u1, float u2, const vec3& n) {
  const vec3 a = std::fabs(n.x) > 0.9f ? vec3(0, 1, 0) : vec3(1, 0, 0);
  const vec3 b1 = normalize(cross(a, n)), b2 = cross(n, b1);
  const float r = std::sqrt(u1), phi = 6.2831853f * u2;
  return b1 * (r * std::cos(phi)) + b2 * (r * std::sin(phi)) + n * std::sqrt(std::max(0.0f, 1.0f - u1));
}

}  // namespace

std::vector<MarchPoint> camera_pass(const DeviceScene& scene, const CameraPassOptions& opt) {
  const vrc_scene_info& info = scene.info();
  const int width = info.width, height = info.height, spp = opt.spp;
  const vec3 origin = v3(info.cam_origin), forward = v3(info.cam_forward), right = v3(info.cam_right),
             up = v3(info.cam_up);
  const float eps = info.ray_epsilon;
  const MarchSteps camera_steps{opt.steps_per_mfp, opt.min_steps},
      gather_steps{opt.gather_steps_per_mfp, opt.gather_min_steps};
  auto every_medium = [](const vrc_medium&) { return true; };
  // Only isotropic media are gathered: the caches hold the radiance scattered toward the eye, which
  // equals the radiance scattered along a gather ray only where the phase function is constant.
  auto isotropic = [](const vrc_medium& m) { return fp64::vrc_hg_is_isotropic(m.g) != 0; };
  std::vector<std::vector<MarchPoint>> per_pixel(size_t(width) * height);

  tbb::parallel_for(tbb::blocked_range<size_t>(0, per_pixel.size(), 16), [&](const tbb::blocked_range<size_t>& range) {
    for (size_t pixel = range.begin(); pixel != range.end(); ++pixel) {
      std::vector<MarchPoint>& out = per_pixel[pixel];
      const int px = int(pixel % width), py = int(pixel / width);
      for (int s = 0; s < spp; ++s) {
        // Same camera model as the kernels (kernels/pt.cl, vrc_camera_dir); its own random stream.
        vrc_rng rng = vrc_rng_seed(vrc_ulong(pixel), vrc_ulong(s), vrc_ulong(opt.seed) ^ 0xCA3E7A55u);
        float u1 = vrc_rng_float(&rng), u2 = vrc_rng_float(&rng), u_offset = vrc_rng_float(&rng);
        float sx = 2.0f * (float(px) + u1) / float(width) - 1.0f;
        float sy = 1.0f - 2.0f * (float(py) + u2) / float(height);
        vec3 d = normalize(forward + right * sx + up * sy);
        RayEnd end = march_ray(scene, origin, d, info.camera_medium, u_offset, vec3(1.0f), uint32_t(pixel),
                               camera_steps, every_medium, out);
        if (end.tri < 0 || opt.gather_rays <= 0) continue;
        const vrc_triangle& tri = scene.triangles[end.tri];
        const vec3 albedo = v3(scene.materials[tri.material].albedo);
        if (max_component(albedo * end.tr) <= 0.0f) continue;
        vec3 n = normalize(cross(v3(tri.e1), v3(tri.e2)));
        if (dot(d, n) > 0.0f) n = -n;  // both sides reflect, as in the kernels
        if (end.medium < 0) continue;  // reflected back into vacuum: nothing to gather
        const vec3 scale = end.tr * albedo * (1.0f / float(opt.gather_rays));
        const vec3 xo = end.position + n * eps;
        for (int k = 0; k < opt.gather_rays; ++k) {
          // Stratified in the first coordinate (cos^2 of the angle to the normal).
          float g1 = (float(k) + vrc_rng_float(&rng)) / float(opt.gather_rays), g2 = vrc_rng_float(&rng);
          vec3 wi = cosine_direction(g1, g2, n);
          const size_t first = out.size();
          march_ray(scene, xo, wi, end.medium, vrc_rng_float(&rng), scale, uint32_t(pixel), gather_steps,
                    isotropic, out);
          // Distance from the camera, for the screen-space radius limits of records placed here.
          for (size_t i = first; i < out.size(); ++i) out[i].depth = length(out[i].position - origin);
        }
      }
    }
  });
  size_t total = 0;
  for (const auto& v : per_pixel) total += v.size();
  std::vector<MarchPoint> points;
  points.reserve(total);
  for (const auto& v : per_pixel) points.insert(points.end(), v.begin(), v.end());
  return points;
}

}  // namespace vrc
