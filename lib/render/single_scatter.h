// Single scattering from lights at a batch of points: Ls(x, omega) and grad_x Ls, on the device
// (kernels/ss.cl); its FP64 host twin is in the reference library (reference/single_scatter_fp64.h).
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

struct _cl_mem;

namespace vrc {

class DeviceScene;

// A batch that lives on the device (vrcQueryInScatteringCL), in the kernels' layout: points and
// directions one float4 each (w = 0), value one float4 per point, gradient three (R, G, B) per point.
// The outputs stay there: nothing is read back.
struct InScatterDeviceIO {
  _cl_mem* points = nullptr;
  _cl_mem* directions = nullptr;  // null: direction-free
  _cl_mem* value = nullptr;
  _cl_mem* gradient = nullptr;
};

struct InScatterBatch {
  const float* points = nullptr;      // 3 per point
  const float* directions = nullptr;  // 3 per point (camera-ray travel direction), or null: direction-free
  // 1 per point, or null: the distance from the camera along the ray; the direction then turns with
  // the point (it is the direction from the camera), and the gradient includes that turn.
  const float* eye_distances = nullptr;
  size_t count = 0;
  int samples = 16;                   // light samples per point
  uint32_t seed = 0;
  // > 0 (ms.cl and ss_surfaces.cl only): the incident radiance projected onto spherical harmonics up
  // to this order (directions ignored), K = (order + 1)^2 coefficients per point: value 3 K and
  // gradient 9 K per point, coefficient by coefficient in the layouts below.
  int sh_order = 0;
  // Light connections through grid media read the scene's light transmittance volumes instead of
  // tracking (scene/light_volumes.h; the radiance cache's records, not the references).
  bool light_volumes = false;
  // Set: points, directions and eye_distances above are unused, and the value and gradient
  // pointers of the calls below may be null (the results are in device->value and ->gradient).
  const InScatterDeviceIO* device = nullptr;
};

// value: 3 per point (RGB); gradient: 9 per point, d/dx d/dy d/dz of R, then of G, then of B.
// metric (may be null): 7 per point, for the valid-radius metrics, in luminance: the sum over samples
// of |grad f_k| / pdf_k / n, then the Hessian estimate xx yy zz xy xz yz.
constexpr int kMetricFloats = 7;
void single_scatter_device(const DeviceScene& scene, const InScatterBatch& batch, float* value, float* gradient,
                           float* metric = nullptr);

// Shrinks radii (halving up to `halvings` times) until no probe at distance R along the six axes
// lies in another medium or sees the batch's light connections with a different visibility: the
// gradient holds visibility constant, so records must not reach across those boundaries. Probes
// stop at surfaces; near_surface[i] (may be null) is then set: the record may only serve queries
// that see its centre.
void shrink_radii_at_boundaries(const DeviceScene& scene, const InScatterBatch& batch, float* radii, int halvings,
                                uint8_t* near_surface = nullptr);

}  // namespace vrc
