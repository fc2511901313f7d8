// An affine map of 3D points, x' = A x + b, in double precision: the scene format's "transform"
// (translate, scale, rotate, matrix; docs/scene-format.md) for shapes, medium boundaries and grids.
#pragma once
#include <cmath>
#include "math/vec3.h"

namespace vrc {

struct Transform {
  // Row-major 3 x 4: m[r][0..2] = A, m[r][3] = b.
  double m[3][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}};

  dvec3 point(const dvec3& p) const {
    return {m[0][0] * p.x + m[0][1] * p.y + m[0][2] * p.z + m[0][3],
            m[1][0] * p.x + m[1][1] * p.y + m[1][2] * p.z + m[1][3],
            m[2][0] * p.x + m[2][1] * p.y + m[2][2] * p.z + m[2][3]};
  }
  double determinant() const {
    return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
           m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
  }
  // `next` applied after this one: (next o this)(p) = next(this(p)).
  Transform then(const Transform& next) const {
    Transform out;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) {
        double v = c == 3 ? next.m[r][3] : 0.0;
        for (int k = 0; k < 3; ++k) v += next.m[r][k] * m[k][c];
        out.m[r][c] = v;
      }
    return out;
  }
  bool is_identity() const {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c)
        if (m[r][c] != (r == c ? 1.0 : 0.0)) return false;
    return true;
  }

  static Transform translation(const dvec3& t) {
    Transform out;
    out.m[0][3] = t.x, out.m[1][3] = t.y, out.m[2][3] = t.z;
    return out;
  }
  static Transform scaling(const dvec3& s) {
    Transform out;
    out.m[0][0] = s.x, out.m[1][1] = s.y, out.m[2][2] = s.z;
    return out;
  }
  // Right-handed rotation by `degrees` about the unit `axis` (Rodrigues' formula; Mitsuba's rotate).
  static Transform rotation(const dvec3& axis, double degrees) {
    const double a = degrees * (3.14159265358979323846 / 180.0);
    const double c = std::cos(a), s = std::sin(a), k = 1.0 - c;
    const dvec3 u = normalize(axis);
    Transform out;
    out.m[0][0] = c + u.x * u.x * k, out.m[0][1] = u.x * u.y * k - u.z * s, out.m[0][2] = u.x * u.z * k + u.y * s;
    out.m[1][0] = u.y * u.x * k + u.z * s, out.m[1][1] = c + u.y * u.y * k, out.m[1][2] = u.y * u.z * k - u.x * s;
    out.m[2][0] = u.z * u.x * k - u.y * s, out.m[2][1] = u.z * u.y * k + u.x * s, out.m[2][2] = c + u.z * u.z * k;
    return out;
  }
};

}  // namespace vrc
