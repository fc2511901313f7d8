/* Every random stream of vrc, named in one place (the model: Cycles' PathTraceDimension). Each
 * estimator mixes its stream into the user's seed, so that its random numbers are independent of
 * every other estimator's at the same (point or pixel, sample, seed). The host (C++) and the kernels
 * (OpenCL C) read this file.
 *
 * The values are the salts each estimator used before they were named here: changing one changes
 * the image bits of every render that draws from it. A new estimator adds its stream here, with a
 * value no other stream has.
 *
 * Dimensions within one sample (the first and second number of a stratified pair, vrc_stratified's
 * `dim`) are not streams: they index the draws of one stream. */
#ifndef VRC_SHARED_STREAMS_H
#define VRC_SHARED_STREAMS_H

/* ---- kernels: xor-ed into the seed of vrc_rng_seed(index, sample, seed) --------------------- */
/* pt.cl, the camera paths of pt and of rc's and pm's surface term: the seed as it is (stream 0). */
#define VRC_STREAM_PT_CAMERA 0x0u
/* ss.cl, single scattering from lights: the wave's seed as it is (stream 0 too: its index is a
 * point of the wave, the camera paths' a pixel). */
#define VRC_STREAM_SS_LIGHTS 0x0u
/* ss_surfaces.cl, single scattering from surfaces: ss.cl's stream with this tag in the seed's upper
 * 32 bits (not xor-ed: shifted in), so that the two components' errors are independent. */
#define VRC_STREAM_SS_SURFACES 0x53534653UL
/* ms.cl, the walks of multiple scattering (and its stratification key). */
#define VRC_STREAM_MS 0x4D5343A7u
/* pt.cl, vrc_pt_inscatter: the path-traced reference of the cached components. */
#define VRC_STREAM_PT_INSCATTER 0x5EED1Eu
/* pt.cl, the paths of a surface-irradiance record. */
#define VRC_STREAM_SURFACE_IRRADIANCE 0x5EED5u

/* pm.cl, the photon paths: the host's seed (VRC_STREAM_PHOTONS below) as it is. */

/* ---- host: xor-ed into the seed -------------------------------------------------------------- */
/* render/camera_pass.cpp: the camera rays' jitter and the march points along them. */
#define VRC_STREAM_CAMERA_PASS 0xCA3E7A55u
/* render/photon_map.cpp: the photon paths of pm. */
#define VRC_STREAM_PHOTONS 0x9E0704u
/* plan/light_reach.cpp: the planner's walks from each light. */
#define VRC_STREAM_LIGHT_REACH 0x11647E5Au
/* plan/pilot.cpp: the pilot image (pt) and the pilot's camera pass. */
#define VRC_STREAM_PILOT_IMAGE 0x5A17u
#define VRC_STREAM_PILOT_CAMERA 0x9170Bu

/* ---- host: the caches' wave seeds (render/radiance_cache.cpp, wave_seed: added to a hash of the
 * seed and the wave) and the pilot's component shares (plan/pilot.cpp: xor-ed into seed * 2^32/phi) */
#define VRC_STREAM_RC_SS_LIGHTS 0x1u
#define VRC_STREAM_RC_INDIRECT 0x2u /* ss_surfaces, ms or their sum in one cache */
#define VRC_STREAM_RC_SURFACES 0x5u /* the surface cache */
#define VRC_STREAM_RC_CACHE_CHECK 0xC4EC29u /* the cache check's pixels and fresh evaluations (render/cache_error.h) */
#define VRC_STREAM_PILOT_SS_LIGHTS 0x1u
#define VRC_STREAM_PILOT_SS_SURFACES 0x2u
#define VRC_STREAM_PILOT_MS 0x3u
#define VRC_STREAM_PILOT_SURFACES 0x4u

/* vrcQueryInScattering (render/components.cpp): xor-ed into the caller's seed, per component
 * (2^32/phi times the component's VRC_COMPONENT_* bit; ss_lights keeps the seed as it is). */
#define VRC_STREAM_QUERY_STEP 0x9E3779B9u
#define VRC_STREAM_QUERY_SS_LIGHTS 0x0u
#define VRC_STREAM_QUERY_SS_SURFACES (VRC_STREAM_QUERY_STEP * 0x2u)
#define VRC_STREAM_QUERY_MS (VRC_STREAM_QUERY_STEP * 0x4u)

#endif
