#include "render/rc_frame.h"

#include <cmath>
#include "cache/sh_convolution.h"
#include "render/camera_pass.h"  // pixel_angle
#include "render/path_tracer.h"  // kDirectAtFirstSurface
#include "scene/device_scene.h"
#include "shared/streams.h"

namespace vrc {
namespace {

vec3 v3(const cl_float4& v) { return vec3(v.s[0], v.s[1], v.s[2]); }

}  // namespace

int MediumCache::samples_per_record(const RcOptions& opt) const {
  int n = 0;
  for (const Component* part : parts) n += opt.*part->samples;
  return n;
}

std::vector<MediumCache> medium_caches(const RcOptions& opt) {
  const RadiusMetric metric = opt.metric == 1 ? RadiusMetric::First : RadiusMetric::Second;
  const bool direct_lights = opt.direct_lights != 0;
  std::vector<MediumCache> caches;
  MediumCache noisy{"", VRC_STREAM_RC_INDIRECT, false, 0.0f, 0, RadiusMetric::Fixed, false, false, {}};
  for (const Component& c : components()) {
    const bool on = opt.*c.enabled != 0;
    if (c.records == RecordModel::Extrapolated) {
      caches.push_back({c.name, c.rc_stream, on && !(c.direct_in_surface_term && direct_lights), float(opt.tolerance),
                        opt.*c.samples, metric, c.radius == RadiusPolicy::Metric, false, {&c}});
    } else if (on) {
      noisy.name = noisy.parts.empty() ? c.name : "indirect";
      noisy.stream = c.rc_stream;
      noisy.enabled = true;
      noisy.samples = opt.*c.samples;
      noisy.diffuse |= c.radius == RadiusPolicy::Diffusion;
      noisy.parts.push_back(&c);
    }
  }
  if (noisy.enabled) caches.push_back(noisy);
  return caches;
}

RcFrame::RcFrame(const DeviceScene& s, const RcOptions& options) : scene(s), opt(options) {
  const vrc_scene_info& info = scene.info();
  pixels = size_t(info.width) * info.height;
  // Media more anisotropic than the records resolve are path traced whatever cache_max_g asks.
  const float cache_max_g = float(cacheable_max_g(opt.cache_max_g, opt.sh_order, opt.tolerance));
  // Every medium cached (none path traced): the eye segments' split asks.
  const fp64::vrc_cache_split eye = fp64::vrc_cache_split_make(VRC_SPLIT_CAMERA, cache_max_g);
  surface_cache = opt.surface_cache != 0 && opt.surface_depth >= 2;
  for (const vrc_medium& m : scene.media) surface_cache &= fp64::vrc_split_caches_medium(eye, m.g) != 0;
  surface_depth = surface_cache ? kDirectAtFirstSurface : opt.surface_depth;
  gather_rays = surface_depth >= 2 ? opt.gather_rays : 0;
  std::vector<float> medium_g;
  for (const vrc_medium& m : scene.media) medium_g.push_back(m.g);
  sh_order = rc_sh_order(max_cached_anisotropy(medium_g, cache_max_g), opt.sh_order, float(opt.tolerance));
  if (sh_order > 0) sh = std::make_unique<ShConvolution>(sh_order, medium_g);
  split = fp64::vrc_rc_cache_split(gather_rays > 0, sh != nullptr, cache_max_g);
  anisotropic = false;
  for (const vrc_medium& m : scene.media) anisotropic |= !fp64::vrc_hg_is_isotropic(m.g);
  limits.min_world = float(opt.min_radius);
  limits.max_world = float(opt.max_radius);
  limits.min_px = float(opt.min_radius_px);
  limits.max_px = float(opt.max_radius_px);
  limits.pixel_angle = pixel_angle(info);
  lo = v3(info.bounds_lo);
  hi = v3(info.bounds_hi);
  caches = medium_caches(opt);
  bool rgb_records = !sh;  // a cache whose kernels do not project onto spherical harmonics
  for (const MediumCache& c : caches)
    for (const Component* part : c.parts) rgb_records |= c.enabled && !part->projects_sh;
  camera_records = anisotropic && rgb_records;
}

}  // namespace vrc
