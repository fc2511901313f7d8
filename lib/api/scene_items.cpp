// The typed scene calls of vrc.h (vrcSceneAdd*Light, vrcSceneAddHomogeneousMedium): the caller's
// arrays read and checked here, the item checked and appended by lib/scene (scene/scene_edit.h).
// A medium of another kind (a density grid) is one more call of the same shape: its own fields,
// then the boundary mesh, into add_medium.
#include <cmath>
#include <mutex>
#include <functional>
#include <memory>
#include <string>

#include "api/call.h"
#include "scene/scene_edit.h"

using namespace vrc;
using namespace vrc::api;

namespace {

// Appends a light under the scene's lock: the scene gets it or, when a check fails, nothing.
VRCError add_light_call(const char* function, VRCScene scene, Light light,
                        void (*read)(Light&, const float*, const float*, const float*), const float* a,
                        const float* b, const float* c) {
  return guard_code(function, [&](Call& call) {
    VRCSceneImpl* s = get_scene(call, scene);
    read(light, a, b, c);
    std::lock_guard<std::mutex> lock(s->mutex);
    add_light(s->scene, light);
    s->dirty = true;
  });
}

Light light_of(LightType type) {
  Light light;
  light.type = type;
  return light;
}

}  // namespace

namespace {
// A grid medium's boundary: the caller's mesh, or the grid's own box when none is given.
Mesh grid_boundary(const DensityGrid& grid, const float* positions, size_t vertex_count, const uint32_t* indices,
                   size_t triangle_count) {
  if (!positions && vertex_count == 0 && !indices && triangle_count == 0) return grid_box(grid);
  return read_mesh(positions, vertex_count, indices, triangle_count);
}

VRCError add_grid_call(const char* fn, VRCScene scene, const std::function<std::shared_ptr<const DensityGrid>()>& load,
                       const float sigma_t[3], const float albedo[3], float g, const float* positions,
                       size_t vertex_count, const uint32_t* indices, size_t triangle_count) {
  return guard_code(fn, [&](Call& call) {
    VRCSceneImpl* s = get_scene(call, scene);
    Medium medium;
    medium.kind = MediumKind::Heterogeneous;
    medium.sigma_t = read_vec3(sigma_t, "sigma_t");
    medium.albedo = read_vec3(albedo, "albedo");
    medium.g = g;
    medium.density = load();
    Mesh boundary = grid_boundary(*medium.density, positions, vertex_count, indices, triangle_count);
    std::lock_guard<std::mutex> lock(s->mutex);
    add_medium(s->scene, medium, std::move(boundary));
    s->dirty = true;
  });
}
}  // namespace

extern "C" {

VRC_API VRCError vrcSceneAddPointLight(VRCScene scene, const float position[3], const float intensity[3]) {
  return add_light_call(__func__, scene, light_of(LightType::Point),
                        [](Light& l, const float* p, const float* i, const float*) {
                          l.position = read_vec3(p, "position");
                          l.intensity = read_vec3(i, "intensity");
                        },
                        position, intensity, nullptr);
}

VRC_API VRCError vrcSceneAddCosineLight(VRCScene scene, const float position[3], const float direction[3],
                                        const float intensity[3]) {
  return add_light_call(__func__, scene, light_of(LightType::Cosine),
                        [](Light& l, const float* p, const float* d, const float* i) {
                          l.position = read_vec3(p, "position");
                          l.direction = read_vec3(d, "direction");
                          l.intensity = read_vec3(i, "intensity");
                        },
                        position, direction, intensity);
}

VRC_API VRCError vrcSceneAddSpotLight(VRCScene scene, const float position[3], const float direction[3],
                                      const float intensity[3], float cutoff_angle, float beam_width) {
  Light light = light_of(LightType::Spot);
  light.cutoff_angle = cutoff_angle;  // range-checked with the rest (check_light)
  light.beam_width = beam_width;
  return add_light_call(__func__, scene, light,
                        [](Light& l, const float* p, const float* d, const float* i) {
                          l.position = read_vec3(p, "position");
                          l.direction = read_vec3(d, "direction");
                          l.intensity = read_vec3(i, "intensity");
                        },
                        position, direction, intensity);
}

VRC_API VRCError vrcSceneAddDirectionalLight(VRCScene scene, const float direction[3], const float irradiance[3]) {
  return add_light_call(__func__, scene, light_of(LightType::Directional),
                        [](Light& l, const float* d, const float* e, const float*) {
                          l.direction = read_vec3(d, "direction");
                          l.intensity = read_vec3(e, "irradiance");
                        },
                        direction, irradiance, nullptr);
}

VRC_API VRCError vrcSceneAddHomogeneousMedium(VRCScene scene, const float sigma_t[3], const float albedo[3], float g,
                                              const float* positions, size_t vertex_count, const uint32_t* indices,
                                              size_t triangle_count) {
  return guard_code(__func__, [&](Call& call) {
    VRCSceneImpl* s = get_scene(call, scene);
    Medium medium;
    medium.kind = MediumKind::Homogeneous;
    medium.sigma_t = read_vec3(sigma_t, "sigma_t");
    medium.albedo = read_vec3(albedo, "albedo");
    medium.g = g;  // |g| < 1 checked by add_medium
    Mesh boundary = read_mesh(positions, vertex_count, indices, triangle_count);
    std::lock_guard<std::mutex> lock(s->mutex);
    add_medium(s->scene, medium, std::move(boundary));
    s->dirty = true;
  });
}


VRC_API VRCError vrcSceneAddGridMedium(VRCScene scene, const float* density, int nx, int ny, int nz,
                                       const float origin[3], float voxel_size, const float sigma_t[3],
                                       const float albedo[3], float g, const float* positions, size_t vertex_count,
                                       const uint32_t* indices, size_t triangle_count) {
  return add_grid_call(
      __func__, scene,
      [&] { return density_grid_from_dense(density, nx, ny, nz, read_vec3(origin, "origin"), voxel_size, {}, "density array"); },
      sigma_t, albedo, g, positions, vertex_count, indices, triangle_count);
}

VRC_API VRCError vrcSceneAddGridMediumFile(VRCScene scene, const char* path, const char* grid,
                                           const float sigma_t[3], const float albedo[3], float g,
                                           const float* positions, size_t vertex_count, const uint32_t* indices,
                                           size_t triangle_count) {
  return add_grid_call(
      __func__, scene,
      [&] {
        require(path != nullptr, "path is NULL");
        return load_density_grid(path, grid ? grid : "", {});
      },
      sigma_t, albedo, g, positions, vertex_count, indices, triangle_count);
}

}  // extern "C"
