#include "render/camera_pass.h"

#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include "scene/device_scene.h"
#include "shared/rng.h"

namespace vrc {
namespace {

vec3 v3(const cl_float4& v) { return vec3(v.s[0], v.s[1], v.s[2]); }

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

}  // namespace

std::vector<MarchPoint> camera_pass(const DeviceScene& scene, const CameraPassOptions& opt) {
  const vrc_scene_info& info = scene.info();
  const int width = info.width, height = info.height, spp = opt.spp;
  const vec3 origin = v3(info.cam_origin), forward = v3(info.cam_forward), right = v3(info.cam_right),
             up = v3(info.cam_up);
  const float eps = info.ray_epsilon;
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
        vec3 o = origin;
        float travelled = 0.0f, tmin = 0.0f;
        int medium = info.camera_medium;
        vec3 tr(1.0f);
        for (int crossing = 0; crossing < 256; ++crossing) {
          float t = 0.0f;
          int tri = trace(scene.embree_scene(), o, d, tmin, t);
          if (tri < 0) break;  // left the scene (and every medium with it)
          if (medium >= 0) {
            const vrc_medium& m = scene.media[medium];
            vec3 sigma_t = v3(m.sigma_t), sigma_s = v3(m.sigma_s);
            float smax = max_component(sigma_t);
            float dt = smax > 0.0f ? 1.0f / (opt.steps_per_mfp * smax) : t;
            dt = std::min(dt, t / float(opt.min_steps));
            // Stratified march: one jittered point per step; unbiased for the interval's integral.
            for (float tk = u_offset * dt; tk < t; tk += dt) {
              MarchPoint mp;
              mp.position = o + d * tk;
              vec3 tr_k(std::exp(-sigma_t.x * tk), std::exp(-sigma_t.y * tk), std::exp(-sigma_t.z * tk));
              mp.weight = tr * tr_k * sigma_s * dt;
              mp.direction = d;
              mp.depth = travelled + tk;
              mp.medium = medium;
              mp.pixel = uint32_t(pixel);
              out.push_back(mp);
            }
            tr = tr * vec3(std::exp(-sigma_t.x * t), std::exp(-sigma_t.y * t), std::exp(-sigma_t.z * t));
          }
          const vrc_triangle& hit = scene.triangles[tri];
          if (hit.medium < 0) break;  // a surface: the rest of the path is the surface term's
          vec3 n = cross(v3(hit.e1), v3(hit.e2));
          medium = dot(d, n) < 0.0f ? hit.medium : scene.media[hit.medium].parent;
          o = o + d * t;
          travelled += t;
          tmin = eps;
          if (max_component(tr) < 1e-7f) break;  // nothing behind this can be seen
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
