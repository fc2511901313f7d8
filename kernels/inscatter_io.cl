/* The caller's side of vrcQueryInScatteringCL: its packed buffers (3 floats per point and direction,
 * 3 per radiance, 9 per gradient, as vrcQueryInScattering's host arrays) to and from the float4
 * layout of the point-batch kernels (ss.cl, ss_surfaces.cl, ms.cl), on the device, so the query
 * never goes through host memory.
 *
 * A point with a non-finite coordinate, or a direction that is zero or not finite, cannot be refused
 * without reading the buffers back: it is replaced by a harmless one for the estimators (no NaN ever
 * reaches their loops) and its outputs are NaN, so the caller sees which. */
#include "shared/common.h"

static bool vrc_io_bad(__global const float* points, __global const float* directions, int has_directions, int i) {
  const float3 p = (float3)(points[3 * i], points[3 * i + 1], points[3 * i + 2]);
  if (!all(isfinite(p))) return true;
  if (!has_directions) return false;
  const float3 d = (float3)(directions[3 * i], directions[3 * i + 1], directions[3 * i + 2]);
  return !all(isfinite(d)) || all(d == (float3)(0.0f));
}

/* Packed xyz to float4 (w = 0: no eye distance), for points and, when present, directions. */
VRC_KERNEL void vrc_io_pack(__global const float* points, __global const float* directions, int has_directions,
                          int count, __global float4* points4, __global float4* directions4) {
  const int i = get_global_id(0);
  if (i >= count) return;
  if (vrc_io_bad(points, directions, has_directions, i)) {
    points4[i] = (float4)(0.0f);
    if (has_directions) directions4[i] = (float4)(0.0f, 0.0f, 1.0f, 0.0f);
    return;
  }
  points4[i] = (float4)(points[3 * i], points[3 * i + 1], points[3 * i + 2], 0.0f);
  if (has_directions)
    directions4[i] = (float4)(directions[3 * i], directions[3 * i + 1], directions[3 * i + 2], 0.0f);
}

/* One component's float4 outputs into the caller's packed radiance (3 per point) and gradient (9 per
 * point, d/dx d/dy d/dz of R, then G, then B), added to 0 when accumulate is 0, else to what is there:
 * the same float additions, in the same order, as the host query's sum. */
VRC_KERNEL void vrc_io_unpack(__global const float4* value4, __global const float4* gradient4,
                            __global const float* points, __global const float* directions, int has_directions,
                            int count, int accumulate, int has_gradient, __global float* radiance,
                            __global float* gradient) {
  const int i = get_global_id(0);
  if (i >= count) return;
  const bool bad = vrc_io_bad(points, directions, has_directions, i);
  const float v[3] = {value4[i].x, value4[i].y, value4[i].z};
  for (int c = 0; c < 3; ++c) {
    const float add = bad ? NAN : v[c];
    radiance[3 * i + c] = (accumulate ? radiance[3 * i + c] : 0.0f) + add;
  }
  if (!has_gradient) return;
  for (int c = 0; c < 3; ++c) {
    const float4 g = gradient4[3 * i + c];
    const float ga[3] = {g.x, g.y, g.z};
    for (int a = 0; a < 3; ++a) {
      const float add = bad ? NAN : ga[a];
      const int k = 9 * i + 3 * c + a;
      gradient[k] = (accumulate ? gradient[k] : 0.0f) + add;
    }
  }
}
