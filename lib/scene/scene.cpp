// Scene::validate() and the checks it shares with the JSON loader (scene/checks.h).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <unordered_map>
#include "core/error.h"
#include "scene/checks.h"
#include "scene/scene.h"

namespace vrc {
namespace scene_detail {

std::string fmt(float v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  // std::to_chars: shortest round-trip representation, independent of the C locale.
  const auto result = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, result.ptr);
}

std::string fmt(const vec3& v) { return "[" + fmt(v.x) + ", " + fmt(v.y) + ", " + fmt(v.z) + "]"; }

std::string fmt_colour(const vec3& v) {
  const bool same = (v.x == v.y && v.y == v.z) || (std::isnan(v.x) && std::isnan(v.y) && std::isnan(v.z));
  return same ? fmt(v.x) : fmt(v);
}

std::string item_label(const std::string& list, size_t index, const std::string& name) {
  std::string label = list + "[" + std::to_string(index) + "]";
  if (!name.empty()) label += " " + squote(name);
  return label;
}

double triangle_area(const Mesh& mesh, size_t triangle) {
  const dvec3 p0(mesh.positions[mesh.indices[3 * triangle + 0]]);
  const dvec3 p1(mesh.positions[mesh.indices[3 * triangle + 1]]);
  const dvec3 p2(mesh.positions[mesh.indices[3 * triangle + 2]]);
  return 0.5 * length(cross(p1 - p0, p2 - p0));
}

bool usable_light_area(double area) {
  return std::isfinite(area) && static_cast<float>(area) >= std::numeric_limits<float>::min();
}

double mesh_area(const Mesh& mesh) {
  double sum = 0.0;
  for (size_t t = 0; t < mesh.triangle_count(); ++t) sum += triangle_area(mesh, t);
  return sum;
}

namespace {

// Maps each vertex to the first vertex with the same position (exact comparison; -0 == +0).
std::vector<uint32_t> weld_by_position(const Mesh& mesh) {
  struct Key {
    uint32_t x, y, z;
    bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
  };
  struct KeyHash {
    size_t operator()(const Key& k) const {
      uint64_t h = k.x;
      h = h * 0x9E3779B97F4A7C15ull ^ k.y;
      h = h * 0x9E3779B97F4A7C15ull ^ k.z;
      return static_cast<size_t>(h ^ (h >> 29));
    }
  };
  auto bits = [](float f) {
    f += 0.0f;  // -0 becomes +0
    uint32_t u;
    std::memcpy(&u, &f, sizeof u);
    return u;
  };
  std::unordered_map<Key, uint32_t, KeyHash> first;
  first.reserve(mesh.positions.size());
  std::vector<uint32_t> canon(mesh.positions.size());
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    const vec3& p = mesh.positions[i];
    const Key key{bits(p.x), bits(p.y), bits(p.z)};
    canon[i] = first.emplace(key, static_cast<uint32_t>(i)).first->second;
  }
  return canon;
}

void check_unit_colour(const vec3& c, const std::string& label, const char* key) {
  const bool ok = all_finite(c) && min_component(c) >= 0.0f && max_component(c) <= 1.0f;
  require(ok, label + ": " + key + " = " + fmt_colour(c) + " must be in [0, 1]");
}

void check_non_negative(const vec3& c, const std::string& label, const char* key) {
  const bool ok = all_finite(c) && min_component(c) >= 0.0f;
  require(ok, label + ": " + key + " = " + fmt_colour(c) + " must be finite and >= 0");
}

// Emitted quantities (intensity, irradiance, radiance): finite, >= 0 and at most kMaxEmission.
void check_emission(const vec3& c, const std::string& label, const char* key) {
  check_non_negative(c, label, key);
  require(max_component(c) <= kMaxEmission,
          label + ": " + key + " = " + fmt_colour(c) + " is above " + fmt(kMaxEmission) +
              ", where float32 paths can overflow (1/r^2, phase and pdf factors multiply it); use larger units");
}

void check_finite(const vec3& v, const std::string& label, const char* key) {
  require(all_finite(v), label + ": " + key + " = " + fmt(v) + " must be finite");
}

}  // namespace

bool mesh_is_closed(const Mesh& mesh, uint32_t* bad_a, uint32_t* bad_b) {
  const std::vector<uint32_t> canon = weld_by_position(mesh);
  // Per undirected edge (lo, hi): +1 for each traversal lo -> hi, -1 for each hi -> lo.
  std::unordered_map<uint64_t, int> balance;
  balance.reserve(mesh.indices.size());
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    for (int e = 0; e < 3; ++e) {
      const uint32_t a = canon[mesh.indices[3 * t + e]];
      const uint32_t b = canon[mesh.indices[3 * t + (e + 1) % 3]];
      if (a == b) continue;
      const uint64_t lo = std::min(a, b), hi = std::max(a, b);
      balance[(lo << 32) | hi] += a < b ? 1 : -1;
    }
  }
  for (const auto& [key, count] : balance) {
    if (count != 0) {
      if (bad_a) *bad_a = static_cast<uint32_t>(key >> 32);
      if (bad_b) *bad_b = static_cast<uint32_t>(key & 0xffffffffu);
      return false;
    }
  }
  return true;
}

double mesh_signed_volume(const Mesh& mesh) {
  if (mesh.positions.empty()) return 0.0;
  // Relative to a vertex, which keeps the sum well conditioned far from the origin.
  const dvec3 o(mesh.positions[0]);
  double six_v = 0.0;
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    const dvec3 p0 = dvec3(mesh.positions[mesh.indices[3 * t + 0]]) - o;
    const dvec3 p1 = dvec3(mesh.positions[mesh.indices[3 * t + 1]]) - o;
    const dvec3 p2 = dvec3(mesh.positions[mesh.indices[3 * t + 2]]) - o;
    six_v += dot(p0, cross(p1, p2));
  }
  return six_v / 6.0;
}

void check_camera(const Camera& camera) {
  check_finite(camera.origin, "camera", "origin");
  check_finite(camera.target, "camera", "target");
  check_finite(camera.up, "camera", "up");
  const dvec3 view = dvec3(camera.target) - dvec3(camera.origin);
  require(length(view) > 0.0, "camera: origin and target are the same point " + fmt(camera.origin));
  const dvec3 up(camera.up);
  require(length(up) > 0.0, "camera: up = " + fmt(camera.up) + " must be non-zero");
  const double sin_angle = length(cross(normalize(view), normalize(up)));
  require(sin_angle > 1e-6, "camera: up = " + fmt(camera.up) + " is parallel to the view direction " +
                                fmt(vec3(normalize(view))));
  require(std::isfinite(camera.fov_degrees) && camera.fov_degrees > 0.0f && camera.fov_degrees < 180.0f,
          "camera: fov = " + fmt(camera.fov_degrees) + " must be in (0, 180) degrees");
  require(camera.width >= 1 && camera.width <= kMaxResolution,
          "camera: width = " + std::to_string(camera.width) + " must be in [1, " +
              std::to_string(kMaxResolution) + "]");
  require(camera.height >= 1 && camera.height <= kMaxResolution,
          "camera: height = " + std::to_string(camera.height) + " must be in [1, " +
              std::to_string(kMaxResolution) + "]");
}

void check_material(const Material& material, const std::string& label) {
  check_unit_colour(material.albedo, label, "albedo");
  check_emission(material.emission, label, "emission");
}

// Shortest mean free path accepted, in float32 ulps of the medium's largest coordinate (Scene::validate).
constexpr double kMeanFreePathUlps = 64;

void check_medium(const Medium& medium, const std::string& label) {
  require(medium.kind == MediumKind::Homogeneous || medium.kind == MediumKind::Heterogeneous,
          label + ": unknown medium kind " + std::to_string(static_cast<int>(medium.kind)));
  require((medium.kind == MediumKind::Heterogeneous) == bool(medium.density),
          label + (medium.density ? ": a homogeneous medium has no density grid" : ": a heterogeneous medium needs a density grid"));
  check_non_negative(medium.sigma_t, label, "sigma_t");
  check_unit_colour(medium.albedo, label, "albedo");
  require(std::isfinite(medium.g) && std::fabs(medium.g) < 1.0f,
          label + ": g = " + fmt(medium.g) + " must satisfy |g| < 1");
}

void check_light(const Light& light, const std::string& label) {
  const bool directional = light.type == LightType::Directional;
  switch (light.type) {
    case LightType::Point:
    case LightType::Cosine:
    case LightType::Spot:
    case LightType::Directional:
    case LightType::Constant:
      break;
    default:
      fail(VRC_ERROR_INVALID_ARGUMENT, label + ": unknown light type " + std::to_string(static_cast<int>(light.type)));
  }
  check_finite(light.position, label, "position");
  check_emission(light.intensity, label,
                 directional ? "irradiance" : (light.type == LightType::Constant ? "radiance" : "intensity"));
  if (light.type != LightType::Point && light.type != LightType::Constant) {
    check_finite(light.direction, label, "direction");
    require(length(dvec3(light.direction)) > 0.0, label + ": direction = " + fmt(light.direction) + " must be non-zero");
  }
  if (light.type == LightType::Spot) {
    const float cutoff = light.cutoff_angle, beam = light.beam_width;
    require(std::isfinite(cutoff) && cutoff > 0.0f && cutoff <= 90.0f,
            label + ": cutoff_angle = " + fmt(cutoff) + " must be in (0, 90] degrees");
    require(std::isfinite(beam) && beam >= 0.0f && beam <= cutoff,
            label + ": beam_width = " + fmt(beam) + " must be in [0, cutoff_angle = " + fmt(cutoff) + "] degrees");
  }
}

void check_emitter_areas(const Mesh& mesh, const std::string& label) {
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    const double area = triangle_area(mesh, t);
    require(usable_light_area(area), label + ": zero-area area light (triangle " + std::to_string(t) +
                                         " of " + std::to_string(mesh.triangle_count()) + " has area " +
                                         fmt(static_cast<float>(area)) + ")");
  }
}

void check_closed_boundary(const Mesh& mesh, const std::string& label) {
  uint32_t a = 0, b = 0;
  const bool closed = mesh_is_closed(mesh, &a, &b);  // before the message reads a and b
  require(closed, label + ": a medium boundary must be a closed, consistently oriented surface (the edge between vertex " +
                      std::to_string(a) + " " + fmt(mesh.positions[a]) + " and vertex " + std::to_string(b) + " " +
                      fmt(mesh.positions[b]) + " has no matching opposite edge)");
  const double volume = mesh_signed_volume(mesh);
  require(volume != 0.0, label + ": a medium boundary must enclose a volume (it encloses none)");
  require(volume > 0.0, label + ": a medium boundary must face outward (its normals face inward; reverse the winding)");
}

}  // namespace scene_detail

void Scene::validate() const {
  using namespace scene_detail;
  check_camera(camera);

  for (size_t i = 0; i < materials.size(); ++i) check_material(materials[i], item_label("materials", i, ""));

  for (size_t i = 0; i < meshes.size(); ++i) {
    const Mesh& mesh = meshes[i];
    const std::string label = item_label("meshes", i, mesh.name);
    require(mesh.indices.size() % 3 == 0,
            label + ": index count " + std::to_string(mesh.indices.size()) + " is not a multiple of 3");
    require(mesh.triangle_count() > 0, label + ": has no triangles");
    for (size_t v = 0; v < mesh.positions.size(); ++v)
      require(all_finite(mesh.positions[v]), label + ": vertex " + std::to_string(v) + " = " +
                                                 fmt(mesh.positions[v]) + " is not finite");
    for (size_t k = 0; k < mesh.indices.size(); ++k)
      require(mesh.indices[k] < mesh.positions.size(),
              label + ": triangle " + std::to_string(k / 3) + " uses vertex " + std::to_string(mesh.indices[k]) +
                  " but the mesh has " + std::to_string(mesh.positions.size()) + " vertices");
    if (mesh.medium == -1) {
      require(mesh.material >= 0 && static_cast<size_t>(mesh.material) < materials.size(),
              label + ": material index " + std::to_string(mesh.material) + " is out of range (" +
                  std::to_string(materials.size()) + " materials)");
      if (max_component(materials[mesh.material].emission) > 0.0f) check_emitter_areas(mesh, label);
    } else {
      require(mesh.medium >= 0 && static_cast<size_t>(mesh.medium) < media.size(),
              label + ": medium index " + std::to_string(mesh.medium) + " is out of range (" +
                  std::to_string(media.size()) + " media)");
      require(mesh.material == -1, label + ": a medium boundary must have material -1, not " +
                                       std::to_string(mesh.material));
      const int back = media[mesh.medium].boundary;
      require(back == static_cast<int>(i), label + ": bounds media[" + std::to_string(mesh.medium) +
                                               "] but that medium's boundary is meshes[" + std::to_string(back) + "]");
      check_closed_boundary(mesh, label);
    }
  }

  for (size_t i = 0; i < media.size(); ++i) {
    const Medium& medium = media[i];
    const std::string label = item_label("media", i, medium.name);
    check_medium(medium, label);
    require(medium.boundary >= 0 && static_cast<size_t>(medium.boundary) < meshes.size(),
            label + ": boundary mesh index " + std::to_string(medium.boundary) + " is out of range (" +
                std::to_string(meshes.size()) + " meshes)");
    const int back = meshes[medium.boundary].medium;
    require(back == static_cast<int>(i), label + ": boundary meshes[" + std::to_string(medium.boundary) +
                                             "] does not point back to it (its medium index is " +
                                             std::to_string(back) + ")");
    // The kernels place points in float32, which resolves a coordinate of magnitude m to one ulp,
    // 2^-23 m. A walk whose mean free path spans only a few such steps is rounding, not transport
    // (at sigma_t = 1e30 no step moves a point at all: a black image); at 64 ulps and more the path
    // tracer agrees with the same medium made less dense (tests/test_pt_hard_cases.cpp). Refused
    // here, with what to change, rather than rendered wrong.
    float magnitude = 0.0f;
    for (const vec3& p : meshes[medium.boundary].positions)
      magnitude = std::max(magnitude, std::max(std::fabs(p.x), std::max(std::fabs(p.y), std::fabs(p.z))));
    const double resolution = kMeanFreePathUlps * std::ldexp(double(std::max(magnitude, 1e-30f)), -23);
    const double sigma_max = max_component(medium.sigma_t) * (medium.density ? medium.density->max_value : 1.0f);
    if (sigma_max * resolution <= 1.0) continue;
    const std::string resolves = " is below what float32 resolves at the medium's coordinates (" +
                                 std::to_string(int(kMeanFreePathUlps)) + " ulps of " + fmt(magnitude) + " m = " +
                                 fmt(float(resolution)) + " m)";
    const std::string thick = " (a medium that thick looks the same at any greater density) or move it nearer the origin";
    if (medium.density && medium.density->max_value > 1.0f) {
      // A grid: sigma_t scales its densities, so the densest voxel decides. Either change works; the
      // density bound is the one that keeps the rest of the grid as it is.
      const double density = medium.density->max_value;
      fail(VRC_ERROR_INVALID_ARGUMENT,
           label + ": the grid's largest density " + fmt(float(density)) + " times sigma_t = " +
               fmt_colour(medium.sigma_t) + " gives a mean free path of " + fmt(float(1.0 / sigma_max)) + " m, which" +
               resolves + "; clamp the grid's densities to at most " +
               fmt(float(1.0 / (resolution * max_component(medium.sigma_t)))) + " or lower sigma_t to at most " +
               fmt(float(1.0 / (resolution * density))) + thick);
    }
    fail(VRC_ERROR_INVALID_ARGUMENT,
         label + ": sigma_t = " + fmt_colour(medium.sigma_t) + ": a mean free path of " + fmt(float(1.0 / sigma_max)) +
             " m" + resolves + "; lower sigma_t to at most " + fmt(float(1.0 / (resolution * (medium.density ? medium.density->max_value : 1.0f)))) + thick);
  }

  check_media_nesting(*this);

  for (size_t i = 0; i < lights.size(); ++i) check_light(lights[i], item_label("lights", i, ""));
}

}  // namespace vrc
