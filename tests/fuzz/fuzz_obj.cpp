// libFuzzer harness (scripts/fuzz.sh): the OBJ reader on arbitrary bytes, then the closed-boundary
// checks a medium's mesh goes through. Only a vrc::Error with a one-line message may come out.
#include <cstddef>
#include <cstdint>
#include <string>
#include "core/error.h"
#include "scene/checks.h"
#include "scene/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const vrc::Mesh mesh = vrc::parse_obj(std::string(reinterpret_cast<const char*>(data), size), "fuzz.obj");
    for (uint32_t i : mesh.indices)
      if (i >= mesh.positions.size()) __builtin_trap();  // the reader promises indices in range
    vrc::scene_detail::check_closed_boundary(mesh, "fuzz");
  } catch (const vrc::Error& e) {
    if (std::string(e.what()).find('\n') != std::string::npos) __builtin_trap();
  }
  return 0;
}
