#include "plan/light_reach.h"

#include <algorithm>
#include <cmath>
#include "geometry/host_ray.h"
#include "math/host_sampling.h"
#include "scene/device_scene.h"
#include "shared/rng.h"
#include "shared/streams.h"

namespace vrc {
namespace {

vec3 v3(const cl_float4& v) { return vec3(v.s[0], v.s[1], v.s[2]); }

// An orthonormal frame about unit n and a direction in it from (cos theta, phi).
vec3 around(const vec3& n, float cos_theta, float phi) {
  const vec3 a = std::fabs(n.x) > 0.9f ? vec3(0, 1, 0) : vec3(1, 0, 0);
  const vec3 b1 = normalize(cross(a, n)), b2 = cross(n, b1);
  const float s = std::sqrt(std::max(0.0f, 1.0f - cos_theta * cos_theta));
  return b1 * (s * std::cos(phi)) + b2 * (s * std::sin(phi)) + n * cos_theta;
}

vec3 cosine_about(const vec3& n, vrc_rng& rng) {
  const float u1 = vrc_rng_float(&rng), u2 = vrc_rng_float(&rng);
  return cosine_direction(u1, u2, n);
}

struct Start {
  vec3 o, d;
  vec3 side;  // for a point on a surface, the normal of the emitting side; zero for a point light
};

}  // namespace

std::vector<LightReach> light_reach(const DeviceScene& dscene, int walks, int bounces, uint32_t seed) {
  const Scene& scene = dscene.scene();
  const vrc_scene_info& info = dscene.info();
  const vec3 camera = v3(info.cam_origin);
  const float eps = info.ray_epsilon;
  RTCScene surfaces = dscene.embree_surfaces(), everything = dscene.embree_scene();

  // Unoccluded from v to the camera (v on a surface: only on the side `side` faces).
  auto sees_camera = [&](const vec3& v, const vec3& side, float tmin) {
    vec3 to = camera - v;
    const float dist = length(to);
    if (dist <= 0.0f) return true;
    to = to * (1.0f / dist);
    if (dot(side, side) > 0.0f && dot(to, side) <= 0.0f) return false;
    float t = 0.0f;
    return closest_hit(surfaces, v, to, tmin, t, dist * (1.0f - 1e-5f)) < 0;
  };

  std::vector<LightReach> out;
  auto walk_all = [&](LightReach& r, uint32_t salt, auto&& start) {
    for (int w = 0; w < walks; ++w) {
      vrc_rng rng = vrc_rng_seed(vrc_ulong(w), vrc_ulong(salt), vrc_ulong(seed) ^ VRC_STREAM_LIGHT_REACH);
      Start s = start(rng);
      ++r.vertices;
      if (sees_camera(s.o, s.side, eps)) ++r.seen;
      vec3 o = s.o, d = s.d;
      float tmin = eps;
      // Medium boundaries are crossed (index-matched); only surfaces reflect. The scene of every
      // triangle is traced because its primitive ids index DeviceScene::triangles.
      for (int b = 0, crossings = 0; b < bounces && crossings < 256;) {
        float t = 0.0f;
        const int tri = closest_hit(everything, o, d, tmin, t);
        if (tri < 0) {
          ++r.escaped;
          break;
        }
        const vrc_triangle& hit = dscene.triangles[size_t(tri)];
        o = o + d * t;
        if (hit.material < 0) {
          tmin = leave_tmin(hit, d);
          ++crossings;
          continue;
        }
        vec3 n = triangle_normal(hit);
        if (dot(n, d) > 0.0f) n = -n;  // the side the light arrived at
        ++r.vertices;
        if (sees_camera(o, n, leave_tmin(hit, normalize(camera - o)))) ++r.seen;
        d = cosine_about(n, rng);
        tmin = leave_tmin(hit, d);
        ++b;
      }
      if (r.seen > 0 || r.escaped > 0) return;  // reaches: no need to walk on
    }
  };

  for (size_t i = 0; i < scene.lights.size(); ++i) {
    const Light& l = scene.lights[i];
    LightReach r;
    r.scene_light = int(i);
    const vec3 axis = dot(l.direction, l.direction) > 0.0f ? normalize(l.direction) : vec3(0, -1, 0);
    switch (l.type) {
      case LightType::Point: r.label = "point"; break;
      case LightType::Cosine: r.label = "cosine"; break;
      case LightType::Spot: r.label = "spot"; break;
      case LightType::Directional: r.label = "directional"; r.tested = false; break;
    }
    if (r.tested) {
      const float cos_cut = std::cos(l.cutoff_angle * 3.14159265f / 180.0f);
      walk_all(r, uint32_t(i), [&](vrc_rng& rng) {
        const float u1 = vrc_rng_float(&rng), u2 = vrc_rng_float(&rng);
        vec3 d;
        if (l.type == LightType::Point)
          d = around(vec3(0, 0, 1), 1.0f - 2.0f * u1, 6.2831853f * u2);
        else if (l.type == LightType::Cosine)
          d = around(axis, std::sqrt(u1), 6.2831853f * u2);
        else  // spot: uniform in its cutoff cone
          d = around(axis, 1.0f - u1 * (1.0f - cos_cut), 6.2831853f * u2);
        return Start{l.position, d, vec3(0.0f)};
      });
    }
    out.push_back(r);
  }
  for (size_t m = 0; m < scene.meshes.size(); ++m) {
    const Mesh& mesh = scene.meshes[m];
    if (mesh.material < 0 || max_component(scene.materials[size_t(mesh.material)].emission) <= 0.0f) continue;
    LightReach r;
    r.mesh = int(m);
    r.label = "area '" + mesh.name + "'";
    std::vector<float> cdf;  // triangle areas, cumulative
    float total = 0.0f;
    for (size_t t = 0; t < mesh.triangle_count(); ++t) {
      const vec3 a = mesh.positions[mesh.indices[3 * t]], b = mesh.positions[mesh.indices[3 * t + 1]],
                 c = mesh.positions[mesh.indices[3 * t + 2]];
      total += 0.5f * length(cross(b - a, c - a));
      cdf.push_back(total);
    }
    walk_all(r, uint32_t(scene.lights.size() + m), [&](vrc_rng& rng) {
      const float u = vrc_rng_float(&rng) * total;
      const size_t t = std::min(size_t(std::lower_bound(cdf.begin(), cdf.end(), u) - cdf.begin()), cdf.size() - 1);
      const vec3 a = mesh.positions[mesh.indices[3 * t]], b = mesh.positions[mesh.indices[3 * t + 1]],
                 c = mesh.positions[mesh.indices[3 * t + 2]];
      float u1 = vrc_rng_float(&rng), u2 = vrc_rng_float(&rng);
      if (u1 + u2 > 1.0f) { u1 = 1.0f - u1; u2 = 1.0f - u2; }
      const vec3 n = normalize(cross(b - a, c - a));  // the emitting (front) side
      const vec3 p = a + (b - a) * u1 + (c - a) * u2 + n * eps;
      return Start{p, cosine_about(n, rng), n};
    });
    out.push_back(r);
  }
  return out;
}

}  // namespace vrc
