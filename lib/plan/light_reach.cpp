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
  bool point_like = false;  // a point, cosine or spot light: its rays start beyond the clearance
};

float max_abs(const vec3& v) { return std::max(std::fabs(v.x), std::max(std::fabs(v.y), std::fabs(v.z))); }

// How far from a point-like light its rays start: the kernels' shadow rays stop this short of it
// (VRC_POINT_LIGHT_CLEARANCE, kernels/device/lights.h: 4096 float32 ulps of the coordinates), so a
// light on a surface lights both sides of it and a surface that close occludes nothing.
float point_light_clearance(const vec3& light, const vec3& other) {
  return 4096.0f * 1.1920929e-7f * std::max(max_abs(light), max_abs(other));
}

// The largest coordinate magnitude of a triangle's corners and of a point on it.
float magnitude(const vec3& a, const vec3& b, const vec3& c) {
  auto m = [](const vec3& v) { return std::max(std::fabs(v.x), std::max(std::fabs(v.y), std::fabs(v.z))); };
  return std::max(m(a), std::max(m(b), m(c)));
}

// A point on a surface moved off its plane, to the side n (unit) it is on: by 64 float32 ulps of
// the coordinates, several times the rounding of a hit point. Rays leave it with tmin 0: along any
// d with dot(d, n) > 0 they cannot meet that plane again, and nothing else in front is stepped
// over. An offset along the ray instead (leave_tmin: 32 ulps / |cos|, up to 1e3 times that at
// grazing angles) stepped over the next wall where a vertex lay near a corner: in a closed box a
// floor vertex 4.8e-5 from the front wall, whose ray to the camera had tmin 1.2e-4, "saw" the
// camera through that wall, and the shut-in light was kept.
vec3 off_surface(const vec3& p, const vec3& n, float coordinate_magnitude) {
  return p + n * (64.0f * 1.1920929e-7f * std::max(coordinate_magnitude, 1e-6f));
}

vec3 corner(const vrc_float4& v) { return vec3(v.s[0], v.s[1], v.s[2]); }

}  // namespace

std::vector<LightReach> light_reach(const DeviceScene& dscene, int walks, int bounces, uint32_t seed) {
  const Scene& scene = dscene.scene();
  const vrc_scene_info& info = dscene.info();
  const vec3 camera = v3(info.cam_origin);
  // Medium boundaries are index-matched: light crosses them unchanged, so the walks and the camera
  // segments see the surfaces only.
  RTCScene surfaces = dscene.embree_surfaces();

  // Unoccluded from v to the camera (v off a surface: only on the side `side` faces; a point-like
  // light: beyond its clearance).
  auto sees_camera = [&](const vec3& v, const vec3& side, bool point_like) {
    vec3 to = camera - v;
    const float dist = length(to);
    if (dist <= 0.0f) return true;
    to = to * (1.0f / dist);
    if (dot(side, side) > 0.0f && dot(to, side) <= 0.0f) return false;
    const float tmin = point_like ? std::min(point_light_clearance(v, camera), 0.5f * dist) : 0.0f;
    float t = 0.0f;
    return closest_hit(surfaces, v, to, tmin, t, dist * (1.0f - 1e-5f)) < 0;
  };

  std::vector<LightReach> out;
  auto walk_all = [&](LightReach& r, uint32_t salt, auto&& start) {
    for (int w = 0; w < walks; ++w) {
      vrc_rng rng = vrc_rng_seed(vrc_ulong(w), vrc_ulong(salt), vrc_ulong(seed) ^ VRC_STREAM_LIGHT_REACH);
      Start s = start(rng);
      ++r.vertices;
      if (sees_camera(s.o, s.side, s.point_like)) ++r.seen;
      vec3 o = s.o, d = s.d;
      float tmin = s.point_like ? point_light_clearance(s.o, s.o) : 0.0f;
      for (int b = 0; b < bounces; ++b) {
        float t = 0.0f;
        const int prim = closest_hit(surfaces, o, d, tmin, t);
        if (prim < 0) {
          ++r.escaped;
          break;
        }
        const vrc_triangle& hit = dscene.triangles[size_t(dscene.surface_triangle(prim))];
        vec3 n = triangle_normal(hit);
        if (dot(n, d) > 0.0f) n = -n;  // the side the light arrived at
        const vec3 p = o + d * t;
        const vec3 a = corner(hit.v0);
        o = off_surface(p, n, std::max(magnitude(a, a + corner(hit.e1), a + corner(hit.e2)), magnitude(p, p, p)));
        ++r.vertices;
        if (sees_camera(o, n, false)) ++r.seen;
        d = cosine_about(n, rng);
        tmin = 0.0f;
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
      // Light from every direction at infinity: shut in only if the camera is, which the walks of
      // the other lights cannot tell from here; kept.
      case LightType::Constant: r.label = "constant"; r.tested = false; break;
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
        return Start{l.position, d, vec3(0.0f), true};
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
      const vec3 p = a + (b - a) * u1 + (c - a) * u2;
      return Start{off_surface(p, n, magnitude(a, b, c)), cosine_about(n, rng), n};
    });
    out.push_back(r);
  }
  return out;
}

}  // namespace vrc
