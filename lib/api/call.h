// The frame of every C entry point: each runs its body inside guard_code / guard_value, which turn
// any exception into the calling thread's error (code + "function: message") and tell the device's
// error function; the checks below throw vrc::Error for bad arguments before anything changes.
#pragma once
#include <string>
#include "core/error.h"
#include "api/handles.h"
#include "math/vec3.h"
#include "scene/scene.h"
#include "vrc.h"

namespace vrc::api {

// The context of one API call: its name (prefixes messages) and, once known, the device whose
// error function is told about a failure.
struct Call {
  const char* function;
  VRCDeviceImpl* device = nullptr;
};

// Called inside a catch block: classifies the exception in flight, records and reports it.
VRCError handle_exception(const Call& call) noexcept;
// vrcGetError: the pending error of this thread and its message, cleared.
VRCError take_error(const char** message) noexcept;

template <class F>
VRCError guard_code(const char* function, F&& body) noexcept {
  Call call{function};
  try {
    body(call);
    return VRC_ERROR_NONE;
  } catch (...) {
    return handle_exception(call);
  }
}

template <class R, class F>
R guard_value(const char* function, R on_error, F&& body) noexcept {
  Call call{function};
  try {
    return body(call);
  } catch (...) {
    handle_exception(call);
    return on_error;
  }
}

// A live handle of kind `want`, else VRC_ERROR_INVALID_ARGUMENT naming `arg` (never dereferences an unknown pointer).
void check_handle(const void* handle, HandleKind want, const char* arg);
// The handle checked, and its device made the call's (for the error function).
VRCDeviceImpl* get_device(Call& call, VRCDevice d, const char* arg = "device");
VRCSceneImpl* get_scene(Call& call, VRCScene s, const char* arg = "scene");
VRCRendererImpl* get_renderer(Call& call, VRCRenderer r, const char* arg = "renderer");
void require_pointer(const void* p, const char* arg);
void require_string(const char* s, const char* arg);
// Three finite floats.
vec3 read_vec3(const float* v, const char* arg);
// A triangle mesh from the caller's arrays (3 floats per vertex, 3 indices per triangle), every
// coordinate finite and every index in range.
Mesh read_mesh(const float* positions, size_t vertex_count, const uint32_t* indices, size_t triangle_count);

}  // namespace vrc::api
