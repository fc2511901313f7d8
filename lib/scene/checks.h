// Internal to lib/scene: the value checks Scene::validate() and the JSON loader share, so both
// report the same problem in the same words (only the label naming the item differs), and the
// small formatting helpers their messages use. Every check throws vrc::Error
// (VRC_ERROR_INVALID_ARGUMENT) with a one-line message "<label>: <what is wrong>".
#pragma once
#include <cstddef>
#include <string>
#include "core/quote.h"
#include "scene/scene.h"

namespace vrc::scene_detail {

// 'text' in single quotes, control characters escaped, long text shortened (core/quote.h).
using vrc::squote;
// Shortest text that reads back as the same float ("1", "0.5", "inf", "nan").
std::string fmt(float v);
// "[x, y, z]".
std::string fmt(const vec3& v);
// A colour (or a per-channel coefficient): a single number when all three channels are equal,
// as the scene format lets one write it, else "[r, g, b]".
std::string fmt_colour(const vec3& v);
// "media[0] 'fog'", or "media[0]" when the name is empty.
std::string item_label(const std::string& list, size_t index, const std::string& name);

// The whole of a regular file of at most max_bytes (lib/scene/input_file.cpp). VRC_ERROR_IO naming
// <what> and the path when it cannot be opened or read, is not a regular file (a FIFO would block,
// /dev/zero never ends) or is larger than max_bytes.
constexpr size_t kMaxSceneFileBytes = size_t(256) << 20;
constexpr size_t kMaxObjFileBytes = size_t(2) << 30;
std::string read_text_file(const std::string& path, const char* what, size_t max_bytes);

// Area of a triangle of the mesh in double precision (indices must be in range).
double triangle_area(const Mesh& mesh, size_t triangle);
// Whether an area light of this area is usable: non-zero and representable as a normal float
// (the device samples it with pdf 1/area in single precision).
bool usable_light_area(double area);
// Sum of the triangle areas.
double mesh_area(const Mesh& mesh);
// Closed and consistently oriented: every edge is crossed as often in one direction as in the
// other (vertices are matched by position, so split vertices do not open the surface).
// On failure, *bad_a / *bad_b (optional) receive the vertex indices of an unmatched edge.
bool mesh_is_closed(const Mesh& mesh, uint32_t* bad_a = nullptr, uint32_t* bad_b = nullptr);
// Volume enclosed by a closed mesh; positive when its normals face outward.
double mesh_signed_volume(const Mesh& mesh);

// Camera: finite vectors, origin != target, up not parallel to the view, fov in (0, 180),
// resolution in [1, kMaxResolution]. Label is always "camera".
constexpr int kMaxResolution = 16384;
void check_camera(const Camera& camera);
// The largest emitted quantity accepted (light intensity W/sr, irradiance W/m^2, area-light
// radiance): float32 ends at 3.4e38, and a path multiplies the emission by factors such as 1/r^2,
// the phase function and 1/pdf; 1e20 leaves them 18 orders of magnitude. A brighter scene is
// refused (a larger unit of power works) instead of rendering overflowed samples.
constexpr float kMaxEmission = 1e20f;
// albedo finite in [0, 1], emission finite, >= 0 and at most kMaxEmission.
void check_material(const Material& material, const std::string& label);
// Kind known, sigma_t finite and >= 0, albedo in [0, 1], |g| < 1 (boundary not checked).
void check_medium(const Medium& medium, const std::string& label);
// Type known, position/intensity finite, intensity in [0, kMaxEmission], direction finite and non-zero where it is
// used, spot angles: cutoff in (0, 90], beam_width in [0, cutoff].
void check_light(const Light& light, const std::string& label);
// Every triangle of an emissive mesh has a usable area ("zero-area area light").
void check_emitter_areas(const Mesh& mesh, const std::string& label);
// A medium boundary: closed, consistently oriented, enclosing positive volume (normals outward).
void check_closed_boundary(const Mesh& mesh, const std::string& label);

// Every pair of media nests or is apart: their boundaries do not cross, and neither lies partly
// inside the other (lib/scene/media_nesting.cpp). Boundaries must already be valid.
void check_media_nesting(const Scene& scene);

}  // namespace vrc::scene_detail
