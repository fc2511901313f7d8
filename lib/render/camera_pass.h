// The camera pass of the radiance-cache integrator, on the host (Embree + TBB): jittered primary
// rays, the medium intervals they cross, and march points along them where the in-scattered
// radiance is needed, each with its quadrature weight Tr(eye -> x) sigma_s(x) dt.
//
// Surface gather: where a camera ray ends on a diffuse surface, `gather_rays` cosine-distributed
// rays leave it and march the media they cross that the split owns after the first interaction
// (isotropic media; with spherical-harmonic records, every cached medium), with weight
// Tr(eye -> s) albedo(s) Tr(s -> x) sigma_s(x) dt / gather_rays (the cosine/pi of the BRDF cancels
// the pdf). Their points read the same caches: the light the media scatter onto the surfaces the
// camera sees. The path-traced surface term leaves exactly these segments out (the same split,
// device/walk.h), so the two add up to the whole surface term.
#pragma once
#include <cstdint>
#include <vector>
#include "math/fp64.h"  // fp64::vrc_cache_split
#include "math/vec3.h"
#include "shared/types.h"

namespace vrc {

class DeviceScene;

struct MarchPoint {
  vec3 position;
  vec3 weight;      // Tr(eye -> x) * sigma_s * dt, per channel
  vec3 direction;   // travel direction of the camera ray
  float depth;      // distance from the camera
  int medium;
  uint32_t pixel;
  int sample = 0;   // the camera ray's index in its pixel
};

struct CameraPassOptions {
  int spp = 4;                  // camera rays per pixel
  uint32_t seed = 0;
  // March points per camera ray through an opaque medium in front of the camera; an interval gets
  // this times its share of the ray's scattering, at least one (camera_pass.cpp, march_ray).
  int points_per_ray = 8;
  int gather_rays = 0;              // per camera ray ending on a surface (0: no gather)
  int gather_points_per_ray = 4;    // the same along gather rays
  // March points on exactly the segments the caches own (shared/cache_split.h): the eye segments
  // of the cached media, and the gather rays' segments the split gives them.
  fp64::vrc_cache_split split = fp64::vrc_cache_split_make(VRC_SPLIT_CAMERA, VRC_SPLIT_EVERY_MEDIUM);
  // Only pixels whose row and column are multiples of this get rays (the planner's pilot, lib/plan).
  int pixel_stride = 1;
};

// Where a camera ray ends on a diffuse surface: the point, its unit normal on the camera's side, the
// weight Tr(eye -> x) albedo(x), the triangle and the medium on that side.
struct SurfacePoint {
  vec3 position, normal, weight;
  float depth;
  int tri, medium;
  uint32_t pixel;
  int sample = 0;  // the camera ray's index in its pixel
};

// The angle one pixel of the scene's camera spans at the image centre (shared/camera.h).
float pixel_angle(const vrc_scene_info& info);

// All march points of all camera rays, in pixel-major, sample, then ray order (deterministic); with
// `surfaces`, also every camera ray's first diffuse surface point, in the same order.
std::vector<MarchPoint> camera_pass(const DeviceScene& scene, const CameraPassOptions& options,
                                    std::vector<SurfacePoint>* surfaces = nullptr);

}  // namespace vrc
