// Shape helpers and the OBJ reader. Winding: counter-clockwise seen from the front, so
// normalize(cross(p1 - p0, p2 - p0)) points to the front (outside for closed shapes).
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string_view>
#include "core/error.h"
#include "scene/checks.h"
#include "scene/scene.h"

namespace vrc {
namespace {

using scene_detail::fmt;
using scene_detail::squote;

void add_triangle(Mesh& mesh, uint32_t a, uint32_t b, uint32_t c) {
  mesh.indices.push_back(a);
  mesh.indices.push_back(b);
  mesh.indices.push_back(c);
}

}  // namespace

Mesh make_rectangle(const vec3& center, const vec3& half_u, const vec3& half_v) {
  require(all_finite(center) && all_finite(half_u) && all_finite(half_v),
          "make_rectangle: center, u and v must be finite");
  require(length(cross(dvec3(half_u), dvec3(half_v))) > 0.0,
          "make_rectangle: u = " + fmt(half_u) + " and v = " + fmt(half_v) + " span zero area");
  Mesh mesh;
  mesh.name = "rectangle";
  mesh.positions = {center - half_u - half_v, center + half_u - half_v, center + half_u + half_v,
                    center - half_u + half_v};
  add_triangle(mesh, 0, 1, 2);
  add_triangle(mesh, 0, 2, 3);
  return mesh;
}

Mesh make_box(const vec3& min_corner, const vec3& max_corner) {
  require(all_finite(min_corner) && all_finite(max_corner), "make_box: corners must be finite");
  require(min_corner.x < max_corner.x && min_corner.y < max_corner.y && min_corner.z < max_corner.z,
          "make_box: min = " + fmt(min_corner) + " must be < max = " + fmt(max_corner) + " in every component");
  Mesh mesh;
  mesh.name = "box";
  // Corner i: bit 0 selects max x, bit 1 max y, bit 2 max z.
  for (int i = 0; i < 8; ++i)
    mesh.positions.push_back({(i & 1) ? max_corner.x : min_corner.x, (i & 2) ? max_corner.y : min_corner.y,
                              (i & 4) ? max_corner.z : min_corner.z});
  // Each face's corners counter-clockwise seen from outside.
  static const uint32_t faces[6][4] = {
      {0, 4, 6, 2},  // -x
      {1, 3, 7, 5},  // +x
      {0, 1, 5, 4},  // -y
      {2, 6, 7, 3},  // +y
      {0, 2, 3, 1},  // -z
      {4, 5, 7, 6},  // +z
  };
  for (const auto& f : faces) {
    add_triangle(mesh, f[0], f[1], f[2]);
    add_triangle(mesh, f[0], f[2], f[3]);
  }
  return mesh;
}

Mesh make_sphere(const vec3& center, float radius, int segments) {
  require(all_finite(center), "make_sphere: center = " + fmt(center) + " must be finite");
  require(std::isfinite(radius) && radius > 0.0f, "make_sphere: radius = " + fmt(radius) + " must be > 0");
  require(segments >= 3, "make_sphere: segments = " + std::to_string(segments) + " must be >= 3");
  const int lon = segments;
  const int lat = std::max(2, segments / 2);  // latitude bands; at least one ring between the poles
  const double pi = 3.14159265358979323846;
  Mesh mesh;
  mesh.name = "sphere";
  mesh.positions.reserve(static_cast<size_t>(lon) * (lat - 1) + 2);
  auto at = [&](double theta, double phi) {
    const dvec3 d(std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi));
    return center + radius * vec3(d);
  };
  // Vertex 0: north pole (+y); then rings 1 .. lat-1 of `lon` vertices; last: south pole.
  mesh.positions.push_back(center + vec3(0.0f, radius, 0.0f));
  for (int j = 1; j < lat; ++j)
    for (int k = 0; k < lon; ++k) mesh.positions.push_back(at(pi * j / lat, 2.0 * pi * k / lon));
  mesh.positions.push_back(center - vec3(0.0f, radius, 0.0f));
  const uint32_t south = static_cast<uint32_t>(mesh.positions.size() - 1);
  auto ring = [&](int j, int k) { return static_cast<uint32_t>(1 + (j - 1) * lon + (k % lon)); };

  mesh.indices.reserve(static_cast<size_t>(6) * lon * (lat - 1));
  for (int k = 0; k < lon; ++k) add_triangle(mesh, 0, ring(1, k + 1), ring(1, k));  // north fan
  for (int j = 1; j + 1 < lat; ++j) {
    for (int k = 0; k < lon; ++k) {
      const uint32_t a = ring(j, k), b = ring(j, k + 1), c = ring(j + 1, k), d = ring(j + 1, k + 1);
      add_triangle(mesh, a, b, d);
      add_triangle(mesh, a, d, c);
    }
  }
  for (int k = 0; k < lon; ++k) add_triangle(mesh, south, ring(lat - 1, k), ring(lat - 1, k + 1));  // south fan
  return mesh;
}

Mesh make_disk(const vec3& center, float radius, int segments) {
  require(all_finite(center), "make_disk: center = " + fmt(center) + " must be finite");
  require(std::isfinite(radius) && radius > 0.0f, "make_disk: radius = " + fmt(radius) + " must be > 0");
  require(segments >= 3, "make_disk: segments = " + std::to_string(segments) + " must be >= 3");
  const double pi = 3.14159265358979323846;
  Mesh mesh;
  mesh.name = "disk";
  mesh.positions.push_back(center);
  for (int k = 0; k < segments; ++k) {
    const double phi = 2.0 * pi * k / segments;
    mesh.positions.push_back(center + radius * vec3(float(std::cos(phi)), float(std::sin(phi)), 0.0f));
  }
  // Counter-clockwise seen from +z: the front faces +z.
  for (int k = 0; k < segments; ++k)
    add_triangle(mesh, 0, uint32_t(1 + k), uint32_t(1 + (k + 1) % segments));
  return mesh;
}

namespace {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

// Splits a line into whitespace-separated tokens.
std::vector<std::string_view> tokenize(std::string_view line) {
  std::vector<std::string_view> tokens;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    size_t j = i;
    while (j < line.size() && !is_space(line[j])) ++j;
    if (j > i) tokens.push_back(line.substr(i, j - i));
    i = j;
  }
  return tokens;
}

bool parse_double(std::string_view s, double& out) {
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

bool parse_long(std::string_view s, long long& out) {
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

// Statements that carry nothing a triangle mesh of positions needs.
bool ignored_statement(std::string_view k) {
  static const char* const names[] = {"vn", "vt", "vp", "o", "g", "s", "usemtl", "mtllib", "l", "p", "mg",
                                      "lod", "bevel", "c_interp", "d_interp", "usemap", "maplib",
                                      "shadow_obj", "trace_obj"};
  for (const char* n : names)
    if (k == n) return true;
  return false;
}

}  // namespace

Mesh load_obj(const std::string& path) {
  return parse_obj(scene_detail::read_text_file(path, "OBJ file", scene_detail::kMaxObjFileBytes), path);
}

Mesh parse_obj(const std::string& data, const std::string& path) {
  Mesh mesh;
  mesh.name = std::filesystem::path(path).stem().string();
  const std::string where = "OBJ file " + squote(path);

  // Positive indices may refer to vertices defined later in the file; they are checked at the end.
  long long max_index = 0;
  size_t max_index_line = 0;
  std::vector<uint32_t> polygon;

  size_t pos = 0, line_no = 0;
  std::string joined;
  while (pos < data.size()) {
    // One logical line: physical lines ending in '\' continue on the next one.
    joined.clear();
    const size_t first_line = line_no + 1;
    for (;;) {
      size_t end = data.find('\n', pos);
      if (end == std::string::npos) end = data.size();
      ++line_no;
      std::string_view phys(data.data() + pos, end - pos);
      pos = end + 1;
      while (!phys.empty() && (phys.back() == '\r' || is_space(phys.back()))) phys.remove_suffix(1);
      if (!phys.empty() && phys.back() == '\\' && pos < data.size()) {
        phys.remove_suffix(1);
        joined.append(phys);
        joined.push_back(' ');
        continue;
      }
      joined.append(phys);
      break;
    }
    std::string_view line(joined);
    const size_t hash = line.find('#');
    if (hash != std::string_view::npos) line = line.substr(0, hash);
    const std::vector<std::string_view> tok = tokenize(line);
    if (tok.empty()) continue;
    const std::string at = where + " line " + std::to_string(first_line);

    if (tok[0] == "v") {
      // x y z, optionally w, optionally an r g b vertex colour (ignored).
      const size_t n = tok.size() - 1;
      if (n != 3 && n != 4 && n != 6 && n != 7)
        fail(VRC_ERROR_PARSE, at + ": a 'v' record needs 3 coordinates (optionally w and/or r g b), got " +
                                  std::to_string(n) + " values");
      double c[7];
      for (size_t i = 0; i < n; ++i)
        if (!parse_double(tok[1 + i], c[i]))
          fail(VRC_ERROR_PARSE, at + ": bad number " + squote(std::string(tok[1 + i])));
      double w = (n == 4 || n == 7) ? c[3] : 1.0;
      if (w == 0.0 || !std::isfinite(w)) fail(VRC_ERROR_PARSE, at + ": vertex weight w must be finite and non-zero");
      const vec3 p(static_cast<float>(c[0] / w), static_cast<float>(c[1] / w), static_cast<float>(c[2] / w));
      if (!all_finite(p)) fail(VRC_ERROR_PARSE, at + ": vertex " + fmt(p) + " is not finite");
      if (mesh.positions.size() >= 0xffffffffull) fail(VRC_ERROR_PARSE, at + ": too many vertices");
      mesh.positions.push_back(p);
    } else if (tok[0] == "f") {
      if (tok.size() < 4)
        fail(VRC_ERROR_PARSE, at + ": a face needs at least 3 vertices, got " + std::to_string(tok.size() - 1));
      polygon.clear();
      for (size_t i = 1; i < tok.size(); ++i) {
        // "v", "v/vt", "v/vt/vn" or "v//vn": only v is used, the others must still be integers.
        const std::string_view ref = tok[i];
        std::string_view parts[3];
        size_t part_count = 0, start = 0;
        bool ok = true;
        for (;;) {
          const size_t slash = ref.find('/', start);
          if (part_count == 3) {
            ok = false;
            break;
          }
          parts[part_count++] = ref.substr(start, slash == std::string_view::npos ? std::string_view::npos : slash - start);
          if (slash == std::string_view::npos) break;
          start = slash + 1;
        }
        long long idx = 0, other = 0;
        ok = ok && parse_long(parts[0], idx) && idx != 0;
        if (ok && part_count >= 2) ok = (part_count == 3 && parts[1].empty()) || parse_long(parts[1], other);
        if (ok && part_count == 3) ok = parse_long(parts[2], other);
        if (!ok) fail(VRC_ERROR_PARSE, at + ": bad face vertex " + squote(std::string(ref)));
        long long absolute;
        if (idx < 0) {
          absolute = static_cast<long long>(mesh.positions.size()) + idx;  // -1: the last vertex so far
          if (absolute < 0)
            fail(VRC_ERROR_PARSE, at + ": relative index " + std::to_string(idx) + " reaches before the first vertex (" +
                                      std::to_string(mesh.positions.size()) + " defined so far)");
        } else {
          absolute = idx - 1;
          if (idx > max_index) {
            max_index = idx;
            max_index_line = first_line;
          }
          if (absolute >= 0xffffffffll) fail(VRC_ERROR_PARSE, at + ": index " + std::to_string(idx) + " is too large");
        }
        polygon.push_back(static_cast<uint32_t>(absolute));
      }
      for (size_t i = 1; i + 1 < polygon.size(); ++i) add_triangle(mesh, polygon[0], polygon[i], polygon[i + 1]);
    } else if (!ignored_statement(tok[0])) {
      fail(VRC_ERROR_PARSE, at + ": unsupported record " + squote(std::string(tok[0])) +
                                " (only polygonal 'v' and 'f' geometry is read)");
    }
  }
  if (max_index > static_cast<long long>(mesh.positions.size()))
    fail(VRC_ERROR_PARSE, where + " line " + std::to_string(max_index_line) + ": vertex index " +
                              std::to_string(max_index) + " is out of range (" +
                              std::to_string(mesh.positions.size()) + " vertices)");
  if (mesh.indices.empty()) fail(VRC_ERROR_PARSE, where + " has no faces");
  return mesh;
}

Mesh grid_box(const DensityGrid& g) {
  Mesh m = make_box(g.bound_lo, g.bound_hi);
  const float* A = g.index_to_world.data();
  for (vec3& p : m.positions)
    p = vec3(A[0] * p.x + A[1] * p.y + A[2] * p.z + A[3], A[4] * p.x + A[5] * p.y + A[6] * p.z + A[7],
             A[8] * p.x + A[9] * p.y + A[10] * p.z + A[11]);
  // A mirroring transform turns the box inside out: keep its normals outward.
  const float det = A[0] * (A[5] * A[10] - A[6] * A[9]) - A[1] * (A[4] * A[10] - A[6] * A[8]) +
                    A[2] * (A[4] * A[9] - A[5] * A[8]);
  if (det < 0.0f)
    for (size_t t = 0; t < m.indices.size(); t += 3) std::swap(m.indices[t + 1], m.indices[t + 2]);
  return m;
}

}  // namespace vrc
