// Closest-hit queries on the host through Embree, shared by the camera pass and the radius
// policies.
#pragma once
#include <embree3/rtcore.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include "math/vec3.h"
#include "shared/types.h"

namespace vrc {

// Embree's ray o + t d, t in [tnear, tfar], every geometry visible.
inline RTCRay rtc_ray(const float o[3], const float d[3], float tnear, float tfar) {
  RTCRay r;
  r.org_x = o[0];
  r.org_y = o[1];
  r.org_z = o[2];
  r.dir_x = d[0];
  r.dir_y = d[1];
  r.dir_z = d[2];
  r.tnear = tnear;
  r.tfar = tfar;
  r.mask = 0xFFFFFFFFu;
  r.time = 0.0f;
  r.flags = 0;
  r.id = 0;
  return r;
}

// Closest hit of o + t d for t in (tmin, tmax); returns the primitive (the index into
// DeviceScene::triangles for its Embree scenes) and sets t, or returns -1.
inline int closest_hit(RTCScene scene, const vec3& o, const vec3& d, float tmin, float& t,
                       float tmax = std::numeric_limits<float>::infinity()) {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  const float of[3] = {o.x, o.y, o.z}, df[3] = {d.x, d.y, d.z};
  rh.ray = rtc_ray(of, df, tmin, tmax);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene, &context, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return -1;
  t = rh.ray.tfar;
  return int(rh.hit.primID);
}

// Unit normal of triangle t, along cross(e1, e2) (the front side; for a medium boundary, out of it).
inline vec3 triangle_normal(const vrc_triangle& t) {
  return normalize(cross(vec3(t.e1.s[0], t.e1.s[1], t.e1.s[2]), vec3(t.e2.s[0], t.e2.s[1], t.e2.s[2])));
}

// tmin of a ray along unit d leaving a point on triangle t: 32 ulps of the triangle's coordinates
// over |cos| (bounded at 1e-3), the host twin of the kernels' vrc_leave_tmin (kernels/device/bvh.h).
inline float leave_tmin(const vrc_triangle& t, const vec3& d) {
  auto mag = [](const vrc_float4& v) { return std::max(std::fabs(v.s[0]), std::max(std::fabs(v.s[1]), std::fabs(v.s[2]))); };
  return 32.0f * 1.1920929e-7f * (mag(t.v0) + mag(t.e1) + mag(t.e2)) /
         std::max(std::fabs(dot(triangle_normal(t), d)), 1e-3f);
}

// The 26 probe directions (the axes, the face and the space diagonals), unit.
inline const vec3* probe_directions() {
  static const struct Table {
    vec3 d[26];
    Table() {
      int k = 0;
      for (int ix = -1; ix <= 1; ++ix)
        for (int iy = -1; iy <= 1; ++iy)
          for (int iz = -1; iz <= 1; ++iz)
            if (ix || iy || iz) d[k++] = normalize(vec3(float(ix), float(iy), float(iz)));
    }
  } table;
  return table.d;
}
constexpr int kProbeDirections = 26;

// Distance from x to the nearest primitive of `scene` along the 26 probe directions, at most up_to.
// An upper bound of the true distance: a plane is overestimated by at most 1 / cos(27 deg) ~ 1.12;
// objects smaller than the gaps between the directions may be missed.
inline float probe_distance(RTCScene scene, const vec3& x, float up_to) {
  float best = up_to;
  const vec3* dirs = probe_directions();
  for (int k = 0; k < kProbeDirections; ++k) {
    float t = best;
    if (closest_hit(scene, x, dirs[k], 0.0f, t, best) >= 0) best = std::min(best, t);
  }
  return best;
}

}  // namespace vrc
