#include "geometry/point_in_mesh.h"

#include <algorithm>
#include <cmath>

namespace vrc {
namespace {

// Counts triangles of the mesh crossed by the ray p + t d, t > 0 (Moller-Trumbore in double).
int crossings(const Mesh& mesh, const dvec3& p, const dvec3& d) {
  int count = 0;
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    dvec3 a(mesh.positions[mesh.indices[3 * t]]);
    dvec3 e1 = dvec3(mesh.positions[mesh.indices[3 * t + 1]]) - a;
    dvec3 e2 = dvec3(mesh.positions[mesh.indices[3 * t + 2]]) - a;
    dvec3 q = cross(d, e2);
    double det = dot(e1, q);
    if (std::fabs(det) < 1e-18) continue;
    double inv = 1.0 / det;
    dvec3 s = p - a;
    double u = dot(s, q) * inv;
    if (u < 0.0 || u > 1.0) continue;
    dvec3 r = cross(s, e1);
    double v = dot(d, r) * inv;
    if (v < 0.0 || u + v > 1.0) continue;
    if (dot(e2, r) * inv > 0.0) ++count;
  }
  return count;
}

}  // namespace

BoundingBox mesh_bounds(const Mesh& mesh) {
  BoundingBox b{dvec3(mesh.positions[0]), dvec3(mesh.positions[0])};
  for (const vec3& p : mesh.positions) {
    const dvec3 q(p);
    b.lo = dvec3(std::min(b.lo.x, q.x), std::min(b.lo.y, q.y), std::min(b.lo.z, q.z));
    b.hi = dvec3(std::max(b.hi.x, q.x), std::max(b.hi.y, q.y), std::max(b.hi.z, q.z));
  }
  return b;
}

bool point_in_mesh(const Mesh& mesh, const BoundingBox& bounds, const vec3& p) {
  return bounds.contains(dvec3(p)) && point_in_mesh(mesh, p);
}

bool point_in_mesh(const Mesh& mesh, const vec3& p) {
  static const dvec3 dirs[3] = {normalize(dvec3(0.5773, 0.5871, 0.5681)), normalize(dvec3(-0.3122, 0.8214, -0.4771)),
                                normalize(dvec3(0.7071, -0.1234, -0.6963))};
  int inside = 0;
  for (const dvec3& d : dirs) inside += crossings(mesh, dvec3(p), d) % 2;
  return inside >= 2;
}

}  // namespace vrc
