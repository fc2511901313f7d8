/* Point i of a batch as the single-scattering kernels (ss.cl, ss_surfaces.cl) see it: its position,
 * its medium, and the direction the in-scattered radiance is wanted toward, from the common
 * point-batch arguments (lib/render/scene_kernel.h). */
#ifndef VRC_DEVICE_SS_QUERY_H
#define VRC_DEVICE_SS_QUERY_H
#include "device/math.h"
#include "device/medium.h"
#include "shared/phase.h"

typedef struct {
  float3 x;
  int medium;         /* -1: outside every medium (nothing scatters there) */
  float g;            /* the medium's asymmetry (0 outside) */
  float3 omega;       /* travel direction of the camera ray; +z without directions */
  float eye_distance; /* > 0: omega comes from a camera that far away and turns with x (vrc_phase_term) */
  int isotropic;      /* no directions, or an isotropic medium: the phase term is constant */
} vrc_ss_query;

VRC_FN vrc_ss_query vrc_ss_query_load(const vrc_scene* s, __global const float4* points,
                                      __global const float4* directions, int has_directions, int i) {
  vrc_ss_query q;
  q.x = points[i].xyz;
  q.medium = vrc_locate_medium(s, q.x);
  q.g = q.medium >= 0 ? s->media[q.medium].g : 0.0f;
  q.omega = has_directions ? normalize(directions[i].xyz) : (float3)(0.0f, 0.0f, 1.0f);
  q.eye_distance = has_directions ? directions[i].w : 0.0f;
  q.isotropic = !has_directions || vrc_hg_is_isotropic(q.g);
  return q;
}

#endif
