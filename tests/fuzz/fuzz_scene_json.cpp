// libFuzzer harness (scripts/fuzz.sh): the JSON scene loader and Scene::validate on arbitrary bytes.
// A vrc::Error with a one-line message is the only allowed failure; a crash, a sanitizer report, any
// other exception or a message spanning lines is a finding. Relative OBJ paths resolve against a
// folder that does not exist, so the input decides what is read.
#include <cstddef>
#include <cstdint>
#include <string>
#include "core/error.h"
#include "scene/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  vrc::Scene scene;
  try {
    vrc::load_scene_json(scene, std::string(reinterpret_cast<const char*>(data), size), "/nonexistent-vrc-fuzz");
    scene.validate();
  } catch (const vrc::Error& e) {
    if (std::string(e.what()).find('\n') != std::string::npos) __builtin_trap();
  }
  return 0;
}
