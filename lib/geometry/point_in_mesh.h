// Inside/outside test for closed triangle meshes (medium bounds): parity of crossings of a ray.
#pragma once
#include "scene/scene.h"

namespace vrc {

// An axis-aligned box; mesh_bounds: the box of a mesh's vertices (double: exact for their float
// coordinates).
struct BoundingBox {
  dvec3 lo, hi;
  bool contains(const dvec3& p) const {
    return p.x >= lo.x && p.y >= lo.y && p.z >= lo.z && p.x <= hi.x && p.y <= hi.y && p.z <= hi.z;
  }
};
BoundingBox mesh_bounds(const Mesh& mesh);

// True if p lies inside the closed mesh. Casts rays along three fixed, irrational-ish directions and
// takes the majority vote, so a ray through an edge or a vertex cannot flip the answer.
bool point_in_mesh(const Mesh& mesh, const vec3& p);
// The same for a caller that holds the mesh's bounds: a point outside them is outside, found
// without the rays (each a pass over every triangle).
bool point_in_mesh(const Mesh& mesh, const BoundingBox& bounds, const vec3& p);

}  // namespace vrc
