// The batched in-scattering queries of vrc.h: vrcQueryInScattering (host arrays) and
// vrcQueryInScatteringCL (the caller's OpenCL buffers). Both check the same arguments, then hand
// the batch to render/inscatter_query.h.
#include <cmath>
#include <memory>
#include <mutex>
#include <string>

#include "api/call.h"
#include "api/cl_buffers.h"
#include "render/components.h"
#include "render/inscatter_query.h"

using namespace vrc;
using namespace vrc::api;

namespace {

void check_batch(size_t count, unsigned int components, int samples) {
  require(count > 0, "count is 0");
  require(count <= (size_t(1) << 28), "count " + std::to_string(count) + " is too large for one batch");
  require(samples >= 1 && samples <= (1 << 20), "samples must lie in [1, 2^20], got " + std::to_string(samples));
  require(components != 0, "components is 0: ask for at least one component");
  require((components & ~component_bits()) == 0, "components has unknown bits");
}

std::shared_ptr<const DeviceScene> committed_scene(VRCSceneImpl* s) {
  std::lock_guard<std::mutex> lock(s->mutex);
  require(s->committed != nullptr && !s->dirty, "scene is not committed (vrcCommitScene after the last edit)",
          VRC_ERROR_INVALID_OPERATION);
  return s->committed;
}

InScatterBatch batch_of(size_t count, int samples, unsigned int seed) {
  InScatterBatch batch;
  batch.count = count;
  batch.samples = samples;
  batch.seed = seed;
  return batch;
}

}  // namespace

extern "C" {

VRC_API VRCError vrcQueryInScattering(VRCScene scene, const float* points, const float* directions, size_t count,
                                      unsigned int components, int samples, unsigned int seed, float* radiance,
                                      float* gradient) {
  return guard_code(__func__, [&](Call& call) {
    VRCSceneImpl* s = get_scene(call, scene);
    require_pointer(points, "points");
    require_pointer(radiance, "radiance");
    check_batch(count, components, samples);
    for (size_t i = 0; i < 3 * count; ++i) {
      require(std::isfinite(points[i]), "points: point " + std::to_string(i / 3) + " has a non-finite coordinate");
      if (directions)
        require(std::isfinite(directions[i]), "directions: direction " + std::to_string(i / 3) + " is not finite");
    }
    if (directions)
      for (size_t i = 0; i < count; ++i) {
        const float* d = directions + 3 * i;
        require(d[0] != 0.0f || d[1] != 0.0f || d[2] != 0.0f, "directions: direction " + std::to_string(i) + " is zero");
      }
    std::shared_ptr<const DeviceScene> committed = committed_scene(s);
    InScatterBatch batch = batch_of(count, samples, seed);
    batch.points = points;
    batch.directions = directions;
    query_in_scattering(*committed, batch, components, radiance, gradient);
  });
}

VRC_API VRCError vrcQueryInScatteringCL(VRCScene scene, struct _cl_mem* points, struct _cl_mem* directions,
                                        size_t count, unsigned int components, int samples, unsigned int seed,
                                        struct _cl_mem* radiance, struct _cl_mem* gradient) {
  return guard_code(__func__, [&](Call& call) {
    VRCSceneImpl* s = get_scene(call, scene);
    require_pointer(points, "points");
    require_pointer(radiance, "radiance");
    check_batch(count, components, samples);
    const Device& device = *s->device->device;
    const size_t vec3s = 3 * count * sizeof(float);
    check_cl_buffer(points, device, vec3s, Access::Read, "points");
    if (directions) check_cl_buffer(directions, device, vec3s, Access::Read, "directions");
    check_cl_buffer(radiance, device, vec3s, Access::Write, "radiance");
    check_cl_disjoint(radiance, "radiance", points, "points");
    if (directions) check_cl_disjoint(radiance, "radiance", directions, "directions");
    if (gradient) {
      check_cl_buffer(gradient, device, 3 * vec3s, Access::Write, "gradient");
      check_cl_disjoint(gradient, "gradient", points, "points");
      if (directions) check_cl_disjoint(gradient, "gradient", directions, "directions");
      check_cl_disjoint(gradient, "gradient", radiance, "radiance");
    }
    std::shared_ptr<const DeviceScene> committed = committed_scene(s);
    query_in_scattering_cl(*committed, batch_of(count, samples, seed), components, points, directions, radiance,
                           gradient);
  });
}

}  // extern "C"
