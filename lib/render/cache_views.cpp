#include "render/cache_views.h"

#include <algorithm>
#include <cmath>
#include "render/camera_pass.h"  // pixel_angle
#include "scene/device_scene.h"

namespace vrc {
namespace {

vec3 v3(const cl_float4& v) { return vec3(v.s[0], v.s[1], v.s[2]); }

}  // namespace

std::vector<float> record_view(const DeviceScene& scene, const std::vector<const RecordCache*>& caches) {
  const vrc_scene_info& info = scene.info();
  const int W = info.width, H = info.height;
  std::vector<float> img(3 * size_t(W) * H, 0.0f);
  const vec3 o = v3(info.cam_origin), f = v3(info.cam_forward), r = v3(info.cam_right), u = v3(info.cam_up);
  const float rr = dot(r, r), uu = dot(u, u), angle = pixel_angle(info);
  auto plot = [&](int x, int y, int c, float v) {
    if (x >= 0 && x < W && y >= 0 && y < H) img[3 * (size_t(y) * W + x) + c] = std::max(img[3 * (size_t(y) * W + x) + c], v);
  };
  for (const RecordCache* cache : caches) {
    for (const CacheRecord& rec : cache->records()) {
      vec3 v = rec.position - o;
      float z = dot(v, f);
      if (z <= 0.0f) continue;
      float sx = dot(v, r) / (rr * z), sy = dot(v, u) / (uu * z);
      float px = 0.5f * (sx + 1.0f) * W, py = 0.5f * (1.0f - sy) * H;
      float rad = rec.radius / (z * angle);
      int steps = std::clamp(int(6.3f * rad), 8, 2048);
      for (int k = 0; k < steps; ++k) {
        float a = 6.2831853f * float(k) / float(steps);
        plot(int(px + rad * std::cos(a)), int(py + rad * std::sin(a)), 1, 0.5f);
      }
      plot(int(px), int(py), 0, 1.0f);
    }
  }
  return img;
}

std::vector<float> heat_view(const std::vector<double>& per_pixel, double max_value) {
  std::vector<float> img(3 * per_pixel.size());
  for (size_t i = 0; i < per_pixel.size(); ++i) {
    float t = max_value > 0 ? float(per_pixel[i] / max_value) : 0.0f;
    img[3 * i] = t;
    img[3 * i + 1] = 4.0f * t * (1.0f - t);
    img[3 * i + 2] = 1.0f - t;
  }
  return img;
}

}  // namespace vrc
