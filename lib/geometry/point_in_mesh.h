// Inside/outside test for closed triangle meshes (medium bounds): parity of crossings of a ray.
#pragma once
#include "scene/scene.h"

namespace vrc {

// True if p lies inside the closed mesh. Casts rays along three fixed, irrational-ish directions and
// takes the majority vote, so a ray through an edge or a vertex cannot flip the answer.
bool point_in_mesh(const Mesh& mesh, const vec3& p);

}  // namespace vrc
