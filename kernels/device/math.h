/* Small vector helpers for the kernels. */
#ifndef VRC_DEVICE_MATH_H
#define VRC_DEVICE_MATH_H
#include "shared/common.h"

VRC_FN float3 vrc_f3(vrc_float4 v) { return (float3)(v.x, v.y, v.z); }
VRC_FN float vrc_max3(float3 v) { return fmax(v.x, fmax(v.y, v.z)); }
VRC_FN float vrc_mean3(float3 v) { return (v.x + v.y + v.z) * (1.0f / 3.0f); }
VRC_FN float vrc_luminance(float3 v) { return 0.2126f * v.x + 0.7152f * v.y + 0.0722f * v.z; }
VRC_FN float vrc_channel(float3 v, int c) { return c == 0 ? v.x : (c == 1 ? v.y : v.z); }
VRC_FN float3 vrc_exp3(float3 v) { return (float3)(exp(v.x), exp(v.y), exp(v.z)); }
VRC_FN bool vrc_finite3(float3 v) { return isfinite(v.x) && isfinite(v.y) && isfinite(v.z); }

/* Float32 rounding: one unit in the last place relative to a coordinate's magnitude vrc_mag3. */
#define VRC_ULP 1.1920929e-7f
VRC_FN float vrc_mag3(float3 v) { return fmax(fabs(v.x), fmax(fabs(v.y), fabs(v.z))); }

/* Orthonormal basis around unit n (Duff et al. 2017, branchless). */
VRC_FN void vrc_basis(float3 n, float3* t, float3* b) {
  float s = n.z >= 0.0f ? 1.0f : -1.0f;
  float a = -1.0f / (s + n.z);
  float c = n.x * n.y * a;
  *t = (float3)(1.0f + s * n.x * n.x * a, s * c, -s * n.x);
  *b = (float3)(c, s + n.y * n.y * a, -n.y);
}

VRC_FN float3 vrc_from_local(float3 v, float3 n) {
  float3 t, b;
  vrc_basis(n, &t, &b);
  return v.x * t + v.y * b + v.z * n;
}

#endif
