// A 4x4 affine transform in double precision (row-major, column vectors: p' = M p), for scene
// files that place shapes by matrices (Mitsuba's to_world).
#pragma once
#include <cmath>
#include "math/transform.h"
#include "math/vec3.h"

namespace vrc {

struct Mat4 {
  double m[4][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};

  dvec3 point(const dvec3& p) const {
    return {m[0][0] * p.x + m[0][1] * p.y + m[0][2] * p.z + m[0][3],
            m[1][0] * p.x + m[1][1] * p.y + m[1][2] * p.z + m[1][3],
            m[2][0] * p.x + m[2][1] * p.y + m[2][2] * p.z + m[2][3]};
  }
  dvec3 vector(const dvec3& v) const {
    return {m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z, m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
            m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z};
  }
  dvec3 column(int c) const { return {m[0][c], m[1][c], m[2][c]}; }
  // Determinant of the linear part (< 0: the transform mirrors).
  double det3() const {
    return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
           m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
  }
  // Whether the last row is (0, 0, 0, 1) (no projection).
  bool affine() const { return m[3][0] == 0 && m[3][1] == 0 && m[3][2] == 0 && m[3][3] == 1; }
  // Whether the linear part has non-zero entries off its diagonal (a rotation or a shear).
  bool rotates() const {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        if (r != c && m[r][c] != 0.0) return true;
    return false;
  }
};

inline Mat4 operator*(const Mat4& a, const Mat4& b) {
  Mat4 r;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      double s = 0;
      for (int k = 0; k < 4; ++k) s += a.m[i][k] * b.m[k][j];
      r.m[i][j] = s;
    }
  return r;
}

// The affine builders are Transform's (math/transform.h), with the projective row (0, 0, 0, 1).
inline Mat4 from_affine(const Transform& t) {
  Mat4 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 4; ++j) r.m[i][j] = t.m[i][j];
  return r;
}
inline Mat4 translation(const dvec3& t) { return from_affine(Transform::translation(t)); }
inline Mat4 scaling(const dvec3& s) { return from_affine(Transform::scaling(s)); }
// Right-handed rotation by `degrees` about `axis` (axis non-zero).
inline Mat4 rotation(const dvec3& axis, double degrees) { return from_affine(Transform::rotation(axis, degrees)); }

// The camera-to-world frame looking from `origin` at `target` (columns: left, up, forward, origin),
// Mitsuba's look_at; `up` must not be parallel to the view direction.
inline Mat4 look_at(const dvec3& origin, const dvec3& target, const dvec3& up) {
  const dvec3 dir = normalize(target - origin);
  const dvec3 left = normalize(cross(up, dir));
  const dvec3 new_up = cross(dir, left);
  Mat4 r;
  const dvec3 cols[4] = {left, new_up, dir, origin};
  for (int c = 0; c < 4; ++c) r.m[0][c] = cols[c].x, r.m[1][c] = cols[c].y, r.m[2][c] = cols[c].z;
  return r;
}

}  // namespace vrc
