// Media may nest but must not overlap partially (docs/scene-format.md): the renderers give every
// point one innermost medium, found by nesting, so two boundaries that cross would make a region
// belong to whichever medium the walk entered last. Checked when a scene is validated.
#include <algorithm>
#include <string>
#include "core/error.h"
#include "geometry/point_in_mesh.h"
#include "scene/checks.h"

namespace vrc::scene_detail {
namespace {

// Triangles sampled per boundary: the tests are O(samples x triangles of the other boundary), and
// a partial overlap crosses many triangles, so a strided sample finds it in meshes of any size.
constexpr size_t kSampledTriangles = 512;

bool boxes_overlap(const BoundingBox& a, const BoundingBox& b) {
  return a.lo.x < b.hi.x && b.lo.x < a.hi.x && a.lo.y < b.hi.y && b.lo.y < a.hi.y && a.lo.z < b.hi.z &&
         b.lo.z < a.hi.z;
}

// Sign of the volume of the tetrahedron (a, b, c, d), in double from float coordinates.
int orient(const dvec3& a, const dvec3& b, const dvec3& c, const dvec3& d) {
  const double v = dot(cross(b - a, c - a), d - a);
  return (v > 0) - (v < 0);
}

// Whether segment pq passes through the interior of triangle abc: strictly, so a boundary that only
// touches the other (a shared face, an edge on a face) does not count as crossing it.
bool segment_crosses_triangle(const dvec3& p, const dvec3& q, const dvec3& a, const dvec3& b, const dvec3& c) {
  const int sp = orient(a, b, c, p), sq = orient(a, b, c, q);
  if (sp == 0 || sq == 0 || sp == sq) return false;
  const int s1 = orient(p, q, a, b), s2 = orient(p, q, b, c), s3 = orient(p, q, c, a);
  return s1 != 0 && s1 == s2 && s2 == s3;
}

dvec3 vertex(const Mesh& m, size_t t, int k) { return dvec3(m.positions[m.indices[3 * t + k]]); }

size_t stride_of(const Mesh& m, size_t points_per_triangle = 1) {
  return std::max<size_t>(1, m.triangle_count() * points_per_triangle / kSampledTriangles);
}

// Whether an edge of a (sampled) crosses a triangle of b.
bool edges_cross(const Mesh& a, const Mesh& b, const BoundingBox& overlap) {
  for (size_t t = 0; t < a.triangle_count(); t += stride_of(a)) {
    for (int e = 0; e < 3; ++e) {
      const dvec3 p = vertex(a, t, e), q = vertex(a, t, (e + 1) % 3);
      const BoundingBox seg{dvec3(std::min(p.x, q.x), std::min(p.y, q.y), std::min(p.z, q.z)),
                    dvec3(std::max(p.x, q.x), std::max(p.y, q.y), std::max(p.z, q.z))};
      if (seg.hi.x < overlap.lo.x || seg.lo.x > overlap.hi.x || seg.hi.y < overlap.lo.y || seg.lo.y > overlap.hi.y ||
          seg.hi.z < overlap.lo.z || seg.lo.z > overlap.hi.z)
        continue;
      for (size_t u = 0; u < b.triangle_count(); ++u)
        if (segment_crosses_triangle(p, q, vertex(b, u, 0), vertex(b, u, 1), vertex(b, u, 2))) return true;
    }
  }
  return false;
}

// Points of a just inside its boundary: each sampled triangle's centroid and a point near each of
// its corners (a hundredth of the way to the centroid), moved inward by a relative 1e-4 of the
// triangle's size; counts of those inside and outside b. Inward points are strictly inside a, so a
// boundary face shared with b (nested media on one floor) classifies correctly. The corner points
// find an overlap at a corner, where no centroid of either boundary lies inside the other and no
// edge crosses a triangle's interior (boxes overlapping at a corner meet on the other's face
// diagonals).
void classify(const Mesh& a, const Mesh& b, const BoundingBox& b_bounds, int& inside, int& outside) {
  inside = outside = 0;
  // Four points a triangle, as many points in all as the edge test samples triangles.
  for (size_t t = 0; t < a.triangle_count(); t += stride_of(a, 4)) {
    const dvec3 p[3] = {vertex(a, t, 0), vertex(a, t, 1), vertex(a, t, 2)};
    const dvec3 n = cross(p[1] - p[0], p[2] - p[0]);
    const double size = std::max({length(p[1] - p[0]), length(p[2] - p[0]), length(p[2] - p[1])});
    if (!(length(n) > 0.0)) continue;
    const dvec3 centroid = (p[0] + p[1] + p[2]) * (1.0 / 3.0), inward = normalize(n) * (-1e-4 * size);
    const dvec3 points[4] = {centroid, p[0] + (centroid - p[0]) * 0.01, p[1] + (centroid - p[1]) * 0.01,
                             p[2] + (centroid - p[2]) * 0.01};
    for (const dvec3& x : points) (point_in_mesh(b, b_bounds, vec3(x + inward)) ? inside : outside)++;
  }
}

}  // namespace

void check_media_nesting(const Scene& scene) {
  const size_t n = scene.media.size();
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) {
      const Mesh& a = scene.meshes[scene.media[i].boundary];
      const Mesh& b = scene.meshes[scene.media[j].boundary];
      const BoundingBox ba = mesh_bounds(a), bb = mesh_bounds(b);
      if (!boxes_overlap(ba, bb)) continue;
      const BoundingBox overlap{dvec3(std::max(ba.lo.x, bb.lo.x), std::max(ba.lo.y, bb.lo.y), std::max(ba.lo.z, bb.lo.z)),
                        dvec3(std::min(ba.hi.x, bb.hi.x), std::min(ba.hi.y, bb.hi.y), std::min(ba.hi.z, bb.hi.z))};
      int a_in = 0, a_out = 0, b_in = 0, b_out = 0;
      classify(a, b, bb, a_in, a_out);
      classify(b, a, ba, b_in, b_out);
      // Nested: one lies wholly inside the other (the outer one's points may be inside the inner
      // one where they share a face). Apart: neither has a point inside the other.
      const bool nested = a_out == 0 || b_out == 0, apart = a_in == 0 && b_in == 0;
      if ((!nested && !apart) || edges_cross(a, b, overlap) || edges_cross(b, a, overlap))
        fail(VRC_ERROR_INVALID_ARGUMENT,
             item_label("media", i, scene.media[i].name) + " and " + item_label("media", j, scene.media[j].name) +
                 " overlap partially: media may nest (one wholly inside the other) or be apart, but their "
                 "boundaries must not cross");
    }
  }
}

}  // namespace vrc::scene_detail
