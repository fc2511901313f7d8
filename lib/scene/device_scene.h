// A committed scene: the Scene validated and turned into what the integrators trace —
// flat triangles, the device BVH (built with Embree's rtcBuildBVH), lights, media — on one device,
// plus an Embree scene for host rays.
#pragma once
#include <limits>
#include <memory>
#include <vector>
#include "device/device.h"
#include "scene/scene.h"
#include "shared/types.h"

typedef struct RTCDeviceTy* RTCDevice;
typedef struct RTCSceneTy* RTCScene;

namespace vrc {

class DeviceScene {
 public:
  // Validates `scene` (throws vrc::Error) and uploads it to `device`.
  DeviceScene(std::shared_ptr<Device> device, const Scene& scene);
  ~DeviceScene();
  DeviceScene(const DeviceScene&) = delete;
  DeviceScene& operator=(const DeviceScene&) = delete;

  const Scene& scene() const { return scene_; }
  Device& device() const { return *device_; }
  const vrc_scene_info& info() const { return info_; }
  // How the kernels choose lights (VRC_LIGHT_SAMPLER_*; the hierarchy unless set): the renderers'
  // light_sampler option, set by each render before it launches (renders of one scene run one at a
  // time); the launchers copy it into their info (SceneKernel, PathTracer).
  int light_sampler() const { return light_sampler_; }
  void set_light_sampler(int sampler) const { light_sampler_ = sampler; }
  // Where the commit's time went, and the size of what it built.
  struct CommitStats {
    double triangles_s = 0, bvh_s = 0, lights_s = 0, light_tree_s = 0, media_s = 0, light_volumes_s = 0,
           embree_s = 0, upload_s = 0, total_s = 0;
    size_t triangle_bytes = 0, bvh_bytes = 0, light_bytes = 0, light_tree_bytes = 0, grid_bytes = 0;
  };
  const CommitStats& commit_stats() const { return commit_stats_; }
  // A hash of everything the light transport depends on except the camera: triangles, materials,
  // media and their grids, lights. Two frames with equal hashes differ at most in the camera.
  uint64_t content_hash() const { return content_hash_; }
  RTCScene embree_scene() const { return rtc_scene_; }        // every triangle; primID indexes `triangles`
  RTCScene embree_surfaces() const { return rtc_surfaces_; }  // surfaces only (no medium boundaries)
  // The index into `triangles` of primitive `prim` of embree_surfaces().
  int surface_triangle(int prim) const { return surface_triangles_[size_t(prim)]; }
  // The medium a ray travelling along d is in after crossing medium boundary `boundary` (the host
  // twin of the kernels' vrc_medium_after): its medium when entering against the outward normal,
  // else the one around it.
  int medium_after(const vrc_triangle& boundary, const vec3& d) const {
    const vec3 n = cross(vec3(boundary.e1.s[0], boundary.e1.s[1], boundary.e1.s[2]),
                         vec3(boundary.e2.s[0], boundary.e2.s[1], boundary.e2.s[2]));
    return dot(d, n) < 0.0f ? boundary.medium : media[size_t(boundary.medium)].parent;
  }

  // Closest triangle hit of o + t d, t in (tmin, tmax), on the host (Embree), with the kernels'
  // tie-break (vrc_intersect_tie, relative): a surface within the float32 rounding behind a medium
  // boundary wins over it, so fog resting on a floor ends a ray on the floor whatever order
  // Embree meets the two coplanar triangles in. Returns the index into `triangles` and sets t, or -1.
  int closest_hit(const vec3& o, const vec3& d, float tmin, float& t,
                  float tmax = std::numeric_limits<float>::infinity()) const;

  // Host copies of what lives on the device (the FP64 references and tests read them).
  std::vector<vrc_triangle> triangles;
  std::vector<vrc_bvh_node> bvh_nodes;
  std::vector<vrc_material> materials;
  std::vector<vrc_medium> media;
  std::vector<vrc_light> lights;
  // The light hierarchy (scene/light_tree.h): the directional lights' leaves, then the tree.
  std::vector<vrc_light_node> light_nodes;
  // The media's density grids and majorants, 32-byte aligned (vrc_medium.grid, .majorants); a
  // scene without grids holds one empty block (OpenCL has no empty buffers).
  std::vector<uint8_t> grids;

  // Lines worth a user's attention that do not stop the scene (e.g. a density spike that makes
  // tracking slow), each naming what it is about; vrcGetSceneWarnings returns them.
  std::vector<std::string> warnings;

  Buffer triangles_buf, bvh_buf, materials_buf, media_buf, lights_buf, grids_buf, light_nodes_buf;

 private:
  void build_triangles();
  void build_media();
  void add_grid(vrc_medium& d, const DensityGrid& g, const std::string& label);  // after d.sigma_t
  void build_lights();
  void build_light_volumes();  // after build_media and build_lights (scene/light_volumes.h)
  void build_bvh();
  void build_embree();
  std::shared_ptr<Device> device_;
  Scene scene_;
  vrc_scene_info info_{};
  mutable int light_sampler_ = VRC_LIGHT_SAMPLER_TREE;
  CommitStats commit_stats_;
  uint64_t content_hash_ = 0;
  RTCDevice rtc_device_ = nullptr;
  RTCScene rtc_scene_ = nullptr;
  RTCScene rtc_surfaces_ = nullptr;
  std::vector<int> surface_triangles_;  // primID of rtc_surfaces_ -> index into `triangles`
};

}  // namespace vrc
