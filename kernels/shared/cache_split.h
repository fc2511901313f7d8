/* Which segments of a camera path rc's caches own, host and device: the one definition that the
 * walker (device/walk.h: those segments only attenuate in the path-traced surface term) and the
 * camera pass (lib/render/camera_pass.cpp: march points on exactly those segments) both call, so
 * that every path belongs to exactly one estimator (ARCHITECTURE.md section 2).
 *
 * A segment is owned by its interaction depth (0: from the eye; 1: after the first interaction), by
 * its medium's asymmetry g and by the split's mode:
 *  - NONE: no segment (pt; the in-scattering reference from cache points);
 *  - CAMERA: the eye segments in cached media (|g| <= max_g; more anisotropic media are path traced:
 *    their lobe images what lies behind at a scale no world-space record resolves);
 *  - GATHER_ISOTROPIC: also the segments after the first interaction in isotropic media (rc's gather
 *    rays read RGB records, which hold the radiance toward the eye: only a constant phase function
 *    scatters the same along a gather ray);
 *  - GATHER_CACHED: those segments in every cached medium (spherical-harmonic records serve any
 *    direction).
 * The modes are ordered: each owns what the one before owns. On the host this is compiled inside
 * vrc::fp64 (lib/math/fp64.h): g and max_g compare as exactly the same floats there. */
#ifndef VRC_SHARED_CACHE_SPLIT_H
#define VRC_SHARED_CACHE_SPLIT_H
#include "shared/common.h"
#include "shared/phase.h"

#define VRC_SPLIT_NONE 0
#define VRC_SPLIT_CAMERA 1
#define VRC_SPLIT_GATHER_ISOTROPIC 2
#define VRC_SPLIT_GATHER_CACHED 3

/* max_g above every |g| of HG (< 1): every medium is cached (pm: photon estimates serve any g). */
#define VRC_SPLIT_EVERY_MEDIUM 2.0f

typedef struct {
  int mode;    /* VRC_SPLIT_* */
  float max_g; /* media with |g| above this are path traced */
} vrc_cache_split;

VRC_FN vrc_cache_split vrc_cache_split_make(int mode, float max_g) {
  vrc_cache_split s;
  s.mode = mode;
  s.max_g = max_g;
  return s;
}

/* rc's split: the eye segments, and with gather rays those after the first surface, in the media
 * their records can serve (sh_records: spherical-harmonic records in the cached anisotropic media). */
VRC_FN vrc_cache_split vrc_rc_cache_split(int gather, int sh_records, float max_g) {
  return vrc_cache_split_make(gather ? (sh_records ? VRC_SPLIT_GATHER_CACHED : VRC_SPLIT_GATHER_ISOTROPIC)
                                     : VRC_SPLIT_CAMERA,
                              max_g);
}

/* Whether a medium of asymmetry g is cached at all (its segments may be owned). */
VRC_FN int vrc_split_caches_medium(vrc_cache_split s, vrc_real g) { return s.mode != VRC_SPLIT_NONE && fabs(g) <= s.max_g; }

/* Whether the caches own the in-scattering of a segment at interaction depth `depth` through a
 * medium of asymmetry g (the path tracer then only attenuates along it). */
VRC_FN int vrc_split_owns(vrc_cache_split s, int depth, vrc_real g) {
  if (depth == 0) return vrc_split_caches_medium(s, g);
  if (depth == 1 && s.mode >= VRC_SPLIT_GATHER_ISOTROPIC)
    return vrc_hg_is_isotropic(g) || (s.mode >= VRC_SPLIT_GATHER_CACHED && vrc_split_caches_medium(s, g));
  return 0;
}

#endif
