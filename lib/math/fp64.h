// The kernels' shared math (kernels/shared/*.h) compiled on the host in double precision, for the
// FP64 reference estimators: vrc::fp64::vrc_hg_eval, vrc_phase_term, ... are the very same source
// text the OpenCL kernels run in float.
#pragma once
#include <cmath>
#include "shared/common.h"
#include "shared/rng.h"
#include "shared/stratify.h"
#include "shared/types.h"

namespace vrc::fp64 {

using vrc_real = double;

struct vrc_real3 {
  double x = 0, y = 0, z = 0;
};
#define VRC_REAL3(a, b, c) (::vrc::fp64::vrc_real3{double(a), double(b), double(c)})

inline vrc_real3 operator+(vrc_real3 a, vrc_real3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline vrc_real3 operator-(vrc_real3 a, vrc_real3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline vrc_real3 operator-(vrc_real3 a) { return {-a.x, -a.y, -a.z}; }
inline vrc_real3 operator*(vrc_real3 a, double s) { return {a.x * s, a.y * s, a.z * s}; }
inline vrc_real3 operator*(double s, vrc_real3 a) { return a * s; }
inline vrc_real3 operator*(vrc_real3 a, vrc_real3 b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
inline vrc_real3 operator/(vrc_real3 a, double s) { return a * (1.0 / s); }
inline vrc_real3& operator+=(vrc_real3& a, vrc_real3 b) { return a = a + b; }
inline vrc_real3& operator-=(vrc_real3& a, vrc_real3 b) { return a = a - b; }
inline double dot(vrc_real3 a, vrc_real3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline vrc_real3 cross(vrc_real3 a, vrc_real3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double length(vrc_real3 a) { return std::sqrt(dot(a, a)); }
inline vrc_real3 normalize(vrc_real3 a) { return a / length(a); }
using std::acos;
using std::asin;
using std::atan;
using std::atan2;
using std::cos;
using std::exp;
using std::fabs;
using std::fmax;
using std::fmin;
using std::pow;
using std::sqrt;

// The shared headers' include guards are still open here (rng, stratify, types were included above
// outside the namespace; these are only ever included inside it on the host).
#include "shared/phase.h"
#include "shared/cache_split.h"
#include "shared/light_terms.h"
#include "shared/light_bounds.h"
#include "shared/sh.h"
#include "shared/sh_phase.h"

inline vrc_real3 from_cl(const cl_float4& v) { return {v.s[0], v.s[1], v.s[2]}; }

}  // namespace vrc::fp64
