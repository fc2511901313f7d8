// The frame of every C entry point (api/call.h): the handle registry, the per-thread error state,
// exception capture and the argument checks the entry points share.
#include "api/call.h"

#include <limits>
#include <string>
#include <unordered_map>

namespace vrc::api {

// ---- handle registry --------------------------------------------------------------------------

namespace {
struct Registry {
  std::mutex mutex;
  std::unordered_map<const void*, HandleKind> live;
};
Registry& registry() {
  static Registry* r = new Registry();  // never destroyed: handles may be released from atexit code
  return *r;
}
}  // namespace

const char* handle_kind_name(HandleKind kind) {
  switch (kind) {
    case HandleKind::Device: return "VRCDevice";
    case HandleKind::Scene: return "VRCScene";
    case HandleKind::Renderer: return "VRCRenderer";
    default: return "unknown";
  }
}

void register_handle(const void* handle, HandleKind kind) {
  std::lock_guard<std::mutex> lock(registry().mutex);
  registry().live[handle] = kind;
}

void unregister_handle(const void* handle) {
  std::lock_guard<std::mutex> lock(registry().mutex);
  registry().live.erase(handle);
}

HandleKind lookup_handle(const void* handle) {
  std::lock_guard<std::mutex> lock(registry().mutex);
  auto it = registry().live.find(handle);
  return it == registry().live.end() ? HandleKind::None : it->second;
}

// ---- per-thread error state -------------------------------------------------------------------

// ---- per-thread error state -------------------------------------------------------------------

namespace {

struct ThreadError {
  VRCError code = VRC_ERROR_NONE;
  std::string message;   // of the pending (first unqueried) error
  std::string returned;  // what the last vrcGetError handed out
};
thread_local ThreadError t_error;

// The last guard on every message the C API hands out: one line (line breaks and other control
// characters become spaces) of at most kMaxMessage bytes, cut with "..." at a UTF-8 character
// boundary, whatever a layer below or a library it calls put in it (OpenVDB's text of a corrupt file
// reached 538 MB).
constexpr size_t kMaxMessage = 1000;

std::string one_line(const std::string& text) {
  std::string out = text;
  if (out.size() > kMaxMessage) {
    size_t cut = kMaxMessage - 3;
    while (cut > 0 && (static_cast<unsigned char>(out[cut]) & 0xC0) == 0x80) --cut;
    out = out.substr(0, cut) + "...";
  }
  for (char& ch : out) {
    const auto c = static_cast<unsigned char>(ch);
    if (c < 0x20 || c == 0x7f) ch = ' ';
  }
  return out;
}

void report(const Call& call, VRCError code, const char* what) noexcept {
  if (code == VRC_ERROR_NONE) code = VRC_ERROR_UNKNOWN;
  std::string message;
  try {
    message = one_line(std::string(call.function) + ": " + what);
  } catch (...) {
    message.clear();
  }
  if (t_error.code == VRC_ERROR_NONE) {
    t_error.code = code;
    try {
      t_error.message = message;
    } catch (...) {
      t_error.message.clear();
    }
  }
  if (call.device) {
    VRCErrorFunction f = nullptr;
    void* user = nullptr;
    {
      std::lock_guard<std::mutex> lock(call.device->callback_mutex);
      f = call.device->error_function;
      user = call.device->error_user;
    }
    if (f) {
      try {
        f(user, code, message.empty() ? what : message.c_str());
      } catch (...) {
        // A C++ error function that throws must not unwind through the C boundary.
      }
    }
  }
}

}  // namespace

// Called inside a catch block: classifies the exception in flight and records it.
VRCError handle_exception(const Call& call) noexcept {
  try {
    throw;
  } catch (const vrc::Error& e) {
    VRCError code = e.code == VRC_ERROR_NONE ? VRC_ERROR_UNKNOWN : e.code;
    report(call, code, e.what());
    return code;
  } catch (const std::bad_alloc&) {
    report(call, VRC_ERROR_OUT_OF_MEMORY, "out of memory");
    return VRC_ERROR_OUT_OF_MEMORY;
  } catch (const std::exception& e) {
    report(call, VRC_ERROR_UNKNOWN, e.what());
    return VRC_ERROR_UNKNOWN;
  } catch (...) {
    report(call, VRC_ERROR_UNKNOWN, "unknown exception");
    return VRC_ERROR_UNKNOWN;
  }
}

VRCError take_error(const char** message) noexcept {
  VRCError code = t_error.code;
  try {
    t_error.returned = t_error.message;
  } catch (...) {
    t_error.returned.clear();
  }
  t_error.code = VRC_ERROR_NONE;
  t_error.message.clear();
  if (message) *message = t_error.returned.c_str();
  return code;
}

// ---- argument checks --------------------------------------------------------------------------

void check_handle(const void* handle, HandleKind want, const char* arg) {
  require(handle != nullptr, std::string(arg) + " is NULL");
  HandleKind kind = lookup_handle(handle);
  if (kind == HandleKind::None)
    fail(VRC_ERROR_INVALID_ARGUMENT,
         std::string(arg) + " is not a valid " + handle_kind_name(want) + " (released, or never created by vrc)");
  if (kind != want)
    fail(VRC_ERROR_INVALID_ARGUMENT,
         std::string(arg) + " is a " + handle_kind_name(kind) + ", not a " + handle_kind_name(want));
  require(static_cast<const HandleBase*>(handle)->magic == want,
          std::string(arg) + " is not a valid " + handle_kind_name(want) + " (corrupted handle)");
}

VRCDeviceImpl* get_device(Call& call, VRCDevice d, const char* arg) {
  check_handle(d, HandleKind::Device, arg);
  call.device = d;
  return d;
}

VRCSceneImpl* get_scene(Call& call, VRCScene s, const char* arg) {
  check_handle(s, HandleKind::Scene, arg);
  call.device = s->device;
  return s;
}

VRCRendererImpl* get_renderer(Call& call, VRCRenderer r, const char* arg) {
  check_handle(r, HandleKind::Renderer, arg);
  call.device = r->device;
  return r;
}

void require_pointer(const void* p, const char* arg) { require(p != nullptr, std::string(arg) + " is NULL"); }

void require_string(const char* s, const char* arg) {
  require_pointer(s, arg);
  require(*s != '\0', std::string(arg) + " is empty");
}

vec3 read_vec3(const float* v, const char* arg) {
  require_pointer(v, arg);
  vec3 out(v[0], v[1], v[2]);
  require(all_finite(out), std::string(arg) + " has a non-finite component");
  return out;
}

Mesh read_mesh(const float* positions, size_t vertex_count, const uint32_t* indices, size_t triangle_count) {
  require_pointer(positions, "positions");
  require(vertex_count > 0, "vertex_count is 0");
  require(vertex_count <= std::numeric_limits<uint32_t>::max(),
          "vertex_count " + std::to_string(vertex_count) + " exceeds what 32-bit indices address");
  require_pointer(indices, "indices");
  require(triangle_count > 0, "triangle_count is 0");
  require(triangle_count <= std::numeric_limits<size_t>::max() / 3 / sizeof(uint32_t),
          "triangle_count " + std::to_string(triangle_count) + " is too large");

  Mesh mesh;
  mesh.positions.resize(vertex_count);
  for (size_t i = 0; i < vertex_count; ++i) {
    vec3 p(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]);
    require(all_finite(p), "positions: vertex " + std::to_string(i) + " has a non-finite coordinate");
    mesh.positions[i] = p;
  }
  mesh.indices.assign(indices, indices + 3 * triangle_count);
  for (size_t i = 0; i < mesh.indices.size(); ++i)
    require(mesh.indices[i] < vertex_count, "indices: triangle " + std::to_string(i / 3) + " refers to vertex " +
                                                std::to_string(mesh.indices[i]) + " of " +
                                                std::to_string(vertex_count));
  return mesh;
}

}  // namespace vrc::api
