// Typed additions to a Scene, for a renderer that hands over its own scene data (the C API's
// vrcSceneAdd* calls) instead of JSON. Each checks its item with the checks, and in the words, of
// the JSON loader (scene/checks.h) and appends it, all or nothing. What only the whole scene can
// tell — media nesting, the density bound at a medium's coordinates — is checked at commit
// (Scene::validate), as for a JSON scene.
#pragma once
#include <cstddef>
#include "scene/scene.h"

namespace vrc {

// A delta light; its direction (where its type uses one) is normalized in double precision, as the
// loader does. Returns its index in scene.lights.
size_t add_light(Scene& scene, Light light);

// A medium of any kind (the caller fills its kind's fields) bounded by `boundary`: a closed,
// consistently oriented mesh with outward normals. The two are linked both ways. Returns the
// medium's index in scene.media.
size_t add_medium(Scene& scene, Medium medium, Mesh boundary);

}  // namespace vrc
