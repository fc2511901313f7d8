// The scene description: what is in the world, nothing about how it is rendered.
// Plain data; Scene::validate() checks every invariant the renderers rely on.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>
#include "math/vec3.h"
#include "scene/density_grid.h"

namespace vrc {

struct Camera {
  vec3 origin{0, 0, 5};
  vec3 target{0, 0, 0};
  vec3 up{0, 1, 0};
  float fov_degrees = 45.0f;  // horizontal field of view
  int width = 64;
  int height = 64;
};

// Diffuse surface; emission > 0 makes every triangle of the mesh a one-sided area light
// emitting on its front side (the side its counter-clockwise winding normal points to).
struct Material {
  vec3 albedo{0.5f};
  vec3 emission{0.0f};  // radiance, W / (m^2 sr) per channel
};

struct Mesh {
  std::string name;
  std::vector<vec3> positions;
  std::vector<uint32_t> indices;  // 3 per triangle
  int material = -1;              // index into Scene::materials; -1 for a medium boundary
  int medium = -1;                // >= 0: this closed mesh is the boundary of Scene::media[medium]
                                  // (index-matched, light passes; outward-facing normals)
  size_t triangle_count() const { return indices.size() / 3; }
};

enum class MediumKind { Homogeneous, Heterogeneous };

struct Medium {
  std::string name;
  MediumKind kind = MediumKind::Homogeneous;
  vec3 sigma_t{1.0f};   // extinction, 1/m per channel; heterogeneous: per unit of the grid's density
  vec3 albedo{0.8f};    // sigma_s / sigma_t per channel, in [0,1]
  std::shared_ptr<const DensityGrid> density;  // heterogeneous: sigma_t(x) = sigma_t * density(x)
  float g = 0.0f;       // Henyey-Greenstein asymmetry, |g| < 1 (0: isotropic)
  int boundary = -1;    // index into Scene::meshes of the closed boundary mesh
};

// Constant: an environment of the same radiance from every direction at infinity (at most one).
enum class LightType { Point, Cosine, Spot, Directional, Constant };

// Delta lights and the constant environment. Area lights are emissive meshes (Material::emission).
struct Light {
  LightType type = LightType::Point;
  vec3 position{0.0f};
  vec3 direction{0, -1, 0};      // cosine/spot axis, or the direction a directional light travels
  vec3 intensity{1.0f};          // W/sr (point, cosine on-axis, spot centre); W/m^2 irradiance (directional);
                                 // W/(m^2 sr) radiance (constant)
  float cutoff_angle = 20.0f;    // spot: degrees, Mitsuba 3 semantics
  float beam_width = 15.0f;      // spot: degrees (Mitsuba 3 default: 3/4 of cutoff)
};

struct Scene {
  Camera camera;
  std::vector<Material> materials;
  std::vector<Mesh> meshes;
  std::vector<Medium> media;
  std::vector<Light> lights;
  // An animation's frames (JSON "animation"); this Scene holds frame `frame` of them.
  int frame_count = 1;
  int frame = 0;

  // Throws vrc::Error (VRC_ERROR_INVALID_ARGUMENT) with a readable message on the first problem:
  // NaN/negative coefficients, |g| >= 1, degenerate (zero-area) emissive triangles, out-of-range
  // indices, zero resolution, a camera with coincident origin/target, ...
  void validate() const;
};

// Shape helpers (lib/scene/shapes.cpp). Normals face outward / along cross(u, v).
Mesh make_rectangle(const vec3& center, const vec3& half_u, const vec3& half_v);
Mesh make_box(const vec3& min_corner, const vec3& max_corner);
Mesh make_sphere(const vec3& center, float radius, int segments = 48);
// A disk in the plane z = center.z, facing +z, as a fan of `segments` triangles (Mitsuba's `disk`).
Mesh make_disk(const vec3& center, float radius, int segments = 96);
// The default boundary of a grid medium: the box of its cells (DensityGrid::bound_lo/hi), in world space.
Mesh grid_box(const DensityGrid& g);
// Triangulated OBJ ('v' and 'f' records, polygons fanned). Throws VRC_ERROR_IO / VRC_ERROR_PARSE.
Mesh load_obj(const std::string& path);
// The same from the file's text; `path` names it in messages and gives the mesh its name.
Mesh parse_obj(const std::string& data, const std::string& path);

// Triangulated PLY (ASCII or binary; vertex x, y, z and the faces' vertex_indices, polygons fanned;
// lib/scene/ply.cpp). Throws VRC_ERROR_IO / VRC_ERROR_PARSE naming the file.
Mesh load_ply(const std::string& path);
Mesh parse_ply(const std::string& data, const std::string& path);

// Adds the contents of a Mitsuba 3 XML scene (docs/scene-format.md, "Mitsuba 3 scenes") to `scene`;
// what vrc cannot represent is refused naming the element and its line. `path` names the file in
// messages and resolves relative paths and includes. On throw, `scene` is unchanged.
void load_scene_mitsuba(Scene& scene, const std::string& xml_text, const std::string& path);

// Adds the contents of a JSON scene (docs/scene-format.md) to `scene`. Relative paths resolve
// against base_dir. Throws vrc::Error (VRC_ERROR_PARSE for malformed JSON or unknown keys,
// VRC_ERROR_INVALID_ARGUMENT for bad values, VRC_ERROR_IO for missing files); on throw, `scene`
// is unchanged.
// `frame`: which frame of an animated scene (its "animation" block, media with density "frames")
// to load, in [0, frame_count); 0 for a still scene.
void load_scene_json(Scene& scene, const std::string& json_text, const std::string& base_dir, int frame = 0);
// A file ending in .xml is read as a Mitsuba 3 scene (a still scene: frame must be 0), any other as JSON.
void load_scene_file(Scene& scene, const std::string& path, int frame = 0);

}  // namespace vrc
