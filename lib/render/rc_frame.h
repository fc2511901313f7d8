// One rc render's decisions (render/radiance_cache.cpp), made once from the committed scene and
// the typed options before any stage runs: which caches exist and how their records are made,
// which path segments they own, the records' kind (RGB or spherical harmonics) and radius limits.
// Every stage of RadianceCacheIntegrator::render reads this and nothing else of the options.
#pragma once
#include <memory>
#include <string>
#include <vector>
#include "cache/radius.h"
#include "cache/sh_convolution.h"
#include "math/fp64.h"  // fp64::vrc_cache_split
#include "math/vec3.h"
#include "render/components.h"
#include "render/options.h"

namespace vrc {

class DeviceScene;

// One cache of the media: the registry's components it holds (render/components.h), summed at the
// same records, and how its records are made (ARCHITECTURE.md section 2: different frequency
// content, different sparsity).
struct MediumCache {
  std::string name;  // its stats key: the component's name, or "indirect" for several
  uint32_t stream;   // its waves' random stream (shared/streams.h)
  bool enabled;
  float tolerance;
  int samples;
  RadiusMetric metric;
  bool probe_boundaries;  // shrink radii at shadow/emission boundaries (the Metric radius policy)
  bool diffuse;           // world-space radii from the diffusion length (the Diffusion radius policy)
  std::vector<const Component*> parts;
  // Samples a record takes in all (each part at its own count).
  int samples_per_record(const RcOptions& opt) const;
};

// The caches of the media, from the component registry, in slot order: a component whose records
// extrapolate (ss_lights) has its own, with the single-scattering metric's radii; it runs only when
// the surface term does not evaluate it directly (direct_lights > 0). The noisy components get
// world-space radii independent of their samples (render/world_radius.h). With both on they share
// one cache ("indirect": their sum at the same records, with multiple scattering's radius): they
// would get nearly the same records anyway, and one cache halves the lookups, waves and fits.
std::vector<MediumCache> medium_caches(const RcOptions& opt);

struct RcFrame {
  RcFrame(const DeviceScene& scene, const RcOptions& options);

  const DeviceScene& scene;
  const RcOptions opt;
  size_t pixels;
  // The surface cache (on by default): at the first surface a camera ray meets, the light that
  // interacted at least once after leaving its emitter comes from records on the surfaces
  // (render/surface_irradiance.h), so the surface term's paths stop after the direct light there
  // and need no gather. Off where a medium is path traced (|g| > cache_max_g): its paths need their
  // full depth.
  bool surface_cache;
  int surface_depth;  // interactions of the surface term's paths
  int gather_rays;    // per camera ray ending on a surface; 0: no gather
  // Records in cached anisotropic media hold the incident radiance in spherical harmonics
  // (cache/sh_convolution.h), read toward each query's own direction: camera and gather rays alike.
  // Scenes whose cached media are all isotropic keep RGB records (sh_order 0, sh null).
  int sh_order;
  std::unique_ptr<ShConvolution> sh;
  // Which segments the caches own: the surface term leaves them out, the camera pass marches them.
  fp64::vrc_cache_split split;
  bool anisotropic;  // some medium is not isotropic: records depend on the query's direction
  RadiusLimits limits;
  vec3 lo, hi;  // the scene's bounds
  std::vector<MediumCache> caches;
  // Records toward the camera ray (RGB records in anisotropic media: sh_order -1, or the ss_lights
  // cache) serve no other camera; spherical-harmonic and isotropic records serve any.
  bool camera_records;
};

}  // namespace vrc
