/* Batched ray queries against the scene's device BVH: closest hit and occlusion for a list of
 * segments. The host uses them where it needs many rays traced exactly as the kernels trace them
 * (tests against Embree, the traversal benchmark). A segment is origin (w: tmin) and unit
 * direction (w: tmax). */
#include "shared/types.h"
#include "device/math.h"
#include "device/bvh.h"

/* hit[i] = (t, b1, b2, tri as float bits) of the closest triangle in (tmin, tmax), tri = -1: none;
 * ties between boundaries and surfaces as the path tracer breaks them (vrc_intersect_tie, relative). */
VRC_KERNEL void vrc_trace_closest(VRC_SCENE_PARAMS,
                                __global const float4* origins,
                                __global const float4* dirs, int count, __global float4* hits) {
  int i = get_global_id(0);
  if (i >= count) return;
  vrc_scene s = vrc_scene_make(VRC_SCENE_ARGS);
  float4 o = origins[i], d = dirs[i];
  vrc_hit h = vrc_intersect_tie(&s, o.xyz, d.xyz, o.w, d.w, 1);
  hits[i] = (float4)(h.tri >= 0 ? h.t : d.w, h.b1, h.b2, as_float(h.tri));
}

/* blocked[i] = 1 when a surface (not a medium boundary) lies in (tmin, tmax). */
VRC_KERNEL void vrc_trace_occluded(VRC_SCENE_PARAMS,
                                __global const float4* origins,
                                 __global const float4* dirs, int count, __global int* blocked) {
  int i = get_global_id(0);
  if (i >= count) return;
  vrc_scene s = vrc_scene_make(VRC_SCENE_ARGS);
  float4 o = origins[i], d = dirs[i];
  blocked[i] = vrc_occluded(&s, o.xyz, d.xyz, o.w, d.w) ? 1 : 0;
}
