// The C API (include/vrc.h): argument checks, handles, reference counts and the per-thread error
// state around the internal C++ classes. No exception ever leaves this file.
#include <cctype>
#include <cmath>
#include <cstring>
#include <limits>
#include <new>
#include <string>
#include <unordered_map>

#include "api/error.h"
#include "api/handles.h"
#include "io/image_io.h"
#include "vrc.h"
#include "render/multiple_scatter.h"
#include "render/single_scatter.h"
#include "render/surface_scatter.h"

#ifndef VRC_VERSION_STRING
#define VRC_STRINGIFY2(x) #x
#define VRC_STRINGIFY(x) VRC_STRINGIFY2(x)
#define VRC_VERSION_STRING \
  VRC_STRINGIFY(VRC_VERSION_MAJOR) "." VRC_STRINGIFY(VRC_VERSION_MINOR) "." VRC_STRINGIFY(VRC_VERSION_PATCH)
#endif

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

namespace {

// ---- per-thread error state -------------------------------------------------------------------

struct ThreadError {
  VRCError code = VRC_ERROR_NONE;
  std::string message;   // of the pending (first unqueried) error
  std::string returned;  // what the last vrcGetError handed out
};
thread_local ThreadError t_error;

// The context of one API call: its name (prefixes messages) and, once known, the device whose
// error function is told about a failure.
struct Call {
  const char* function;
  VRCDeviceImpl* device = nullptr;
};

void report(const Call& call, VRCError code, const char* what) noexcept {
  if (code == VRC_ERROR_NONE) code = VRC_ERROR_UNKNOWN;
  std::string message;
  try {
    message = std::string(call.function) + ": " + what;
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

VRCDeviceImpl* get_device(Call& call, VRCDevice d, const char* arg = "device") {
  check_handle(d, HandleKind::Device, arg);
  call.device = d;
  return d;
}

VRCSceneImpl* get_scene(Call& call, VRCScene s, const char* arg = "scene") {
  check_handle(s, HandleKind::Scene, arg);
  call.device = s->device;
  return s;
}

VRCRendererImpl* get_renderer(Call& call, VRCRenderer r, const char* arg = "renderer") {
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

// Locks a renderer for one call. A call on the renderer made from inside its own vrcRender (from
// the progress function) is refused instead of deadlocking.
std::unique_lock<std::mutex> lock_renderer(VRCRendererImpl* r) {
  if (r->render_thread.load() == std::this_thread::get_id())
    fail(VRC_ERROR_INVALID_OPERATION, "the renderer is rendering on this thread (called from its progress function)");
  return std::unique_lock<std::mutex>(r->mutex);
}

// ---- object lifetime --------------------------------------------------------------------------

void retain(HandleBase* h) { h->refs.fetch_add(1, std::memory_order_relaxed); }

void destroy(VRCDeviceImpl* d);
void destroy(VRCSceneImpl* s);
void destroy(VRCRendererImpl* r);

template <class T>
void release(T* h) {
  if (h->refs.fetch_sub(1, std::memory_order_acq_rel) == 1) destroy(h);
}

void destroy(VRCDeviceImpl* d) {
  unregister_handle(d);
  d->magic = HandleKind::None;
  delete d;
}

void destroy(VRCSceneImpl* s) {
  unregister_handle(s);
  s->magic = HandleKind::None;
  VRCDeviceImpl* device = s->device;
  delete s;
  release(device);
}

void destroy(VRCRendererImpl* r) {
  unregister_handle(r);
  r->magic = HandleKind::None;
  VRCDeviceImpl* device = r->device;
  VRCSceneImpl* scene = r->scene;
  delete r;
  if (scene) release(scene);
  release(device);
}

// Registers a freshly made object; on failure the object is deleted (nothing else refers to it yet).
template <class T>
T* publish(std::unique_ptr<T> object, HandleKind kind) {
  register_handle(object.get(), kind);
  return object.release();
}

}  // namespace
}  // namespace vrc::api

using namespace vrc;
using namespace vrc::api;

extern "C" {

// ---- library ----------------------------------------------------------------------------------

VRC_API const char* vrcGetVersion(void) { return VRC_VERSION_STRING; }

VRC_API VRCError vrcGetError(VRCDevice device, const char** message) {
  // Errors are per thread; `device` is accepted for symmetry and not dereferenced.
  (void)device;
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

// ---- devices ----------------------------------------------------------------------------------

VRC_API int vrcGetDeviceCount(void) {
  return guard_value(__func__, -1, [&](Call&) { return static_cast<int>(Device::list().size()); });
}

VRC_API VRCError vrcGetDeviceDescription(int index, char* buf, size_t size) {
  return guard_code(__func__, [&](Call&) {
    require_pointer(buf, "buf");
    require(size > 0, "size is 0");
    auto devices = Device::list();
    require(index >= 0 && static_cast<size_t>(index) < devices.size(),
            "device index " + std::to_string(index) + " is out of range (" + std::to_string(devices.size()) +
                " devices)");
    const std::string& d = devices[static_cast<size_t>(index)];
    require(d.size() < size, "buf holds " + std::to_string(size) + " bytes, the description needs " +
                                 std::to_string(d.size() + 1));
    std::memcpy(buf, d.c_str(), d.size() + 1);
  });
}

VRC_API VRCDevice vrcNewDevice(const char* spec) {
  return guard_value(__func__, static_cast<VRCDevice>(nullptr), [&](Call&) {
    auto device = Device::create(spec ? spec : "");
    return publish(std::make_unique<VRCDeviceImpl>(std::move(device)), HandleKind::Device);
  });
}

VRC_API VRCDevice vrcNewDeviceFromCL(struct _cl_context* context, struct _cl_device_id* device,
                                     struct _cl_command_queue* queue) {
  return guard_value(__func__, static_cast<VRCDevice>(nullptr), [&](Call&) {
    require_pointer(context, "context");
    require_pointer(device, "device");
    require_pointer(queue, "queue");
    auto d = Device::from_cl(context, device, queue);
    return publish(std::make_unique<VRCDeviceImpl>(std::move(d)), HandleKind::Device);
  });
}

VRC_API void vrcRetainDevice(VRCDevice device) {
  guard_code(__func__, [&](Call& call) { retain(get_device(call, device)); });
}

VRC_API void vrcReleaseDevice(VRCDevice device) {
  guard_code(__func__, [&](Call& call) {
    VRCDeviceImpl* d = get_device(call, device);
    call.device = nullptr;  // it may be gone below
    release(d);
  });
}

VRC_API VRCError vrcSetDeviceErrorFunction(VRCDevice device, VRCErrorFunction f, void* user) {
  return guard_code(__func__, [&](Call& call) {
    VRCDeviceImpl* d = get_device(call, device);
    std::lock_guard<std::mutex> lock(d->callback_mutex);
    d->error_function = f;
    d->error_user = f ? user : nullptr;
  });
}

VRC_API const char* vrcGetDeviceString(VRCDevice device, const char* name) {
  return guard_value(__func__, static_cast<const char*>(nullptr), [&](Call& call) -> const char* {
    VRCDeviceImpl* d = get_device(call, device);
    require_pointer(name, "name");
    const Device& dev = *d->device;
    if (std::strcmp(name, "name") == 0) return dev.name().c_str();
    if (std::strcmp(name, "platform") == 0) return dev.platform().c_str();
    if (std::strcmp(name, "type") == 0) return dev.type().c_str();
    if (std::strcmp(name, "spec") == 0) return dev.spec().c_str();
    fail(VRC_ERROR_INVALID_ARGUMENT, std::string("unknown device property \"") + name +
                                         "\" (known: name, platform, type, spec)");
  });
}

// ---- scenes -----------------------------------------------------------------------------------

VRC_API VRCScene vrcNewScene(VRCDevice device) {
  return guard_value(__func__, static_cast<VRCScene>(nullptr), [&](Call& call) {
    VRCDeviceImpl* d = get_device(call, device);
    VRCSceneImpl* s = publish(std::make_unique<VRCSceneImpl>(d), HandleKind::Scene);
    retain(d);
    return s;
  });
}

VRC_API void vrcRetainScene(VRCScene scene) {
  guard_code(__func__, [&](Call& call) { retain(get_scene(call, scene)); });
}

VRC_API void vrcReleaseScene(VRCScene scene) {
  guard_code(__func__, [&](Call& call) {
    VRCSceneImpl* s = get_scene(call, scene);
    call.device = nullptr;
    release(s);
  });
}

VRC_API VRCError vrcSceneLoadFile(VRCScene scene, const char* path) {
  return guard_code(__func__, [&](Call& call) {
    VRCSceneImpl* s = get_scene(call, scene);
    require_string(path, "path");
    std::lock_guard<std::mutex> lock(s->mutex);
    Scene updated = s->scene;  // load into a copy: on any failure the scene stays as it was
    load_scene_file(updated, path);
    s->scene = std::move(updated);
    s->dirty = true;
  });
}

VRC_API VRCError vrcSceneLoadString(VRCScene scene, const char* json, const char* base_dir) {
  return guard_code(__func__, [&](Call& call) {
    VRCSceneImpl* s = get_scene(call, scene);
    require_pointer(json, "json");
    std::string base = base_dir && *base_dir ? base_dir : ".";
    std::lock_guard<std::mutex> lock(s->mutex);
    Scene updated = s->scene;
    load_scene_json(updated, json, base);
    s->scene = std::move(updated);
    s->dirty = true;
  });
}

VRC_API VRCError vrcSceneAddMesh(VRCScene scene, const float* positions, size_t vertex_count,
                                 const uint32_t* indices, size_t triangle_count, const float albedo[3],
                                 const float emission[3]) {
  return guard_code(__func__, [&](Call& call) {
    VRCSceneImpl* s = get_scene(call, scene);
    require_pointer(positions, "positions");
    require(vertex_count > 0, "vertex_count is 0");
    require(vertex_count <= std::numeric_limits<uint32_t>::max(),
            "vertex_count " + std::to_string(vertex_count) + " exceeds what 32-bit indices address");
    require_pointer(indices, "indices");
    require(triangle_count > 0, "triangle_count is 0");
    require(triangle_count <= std::numeric_limits<size_t>::max() / 3 / sizeof(uint32_t),
            "triangle_count " + std::to_string(triangle_count) + " is too large");
    Material material;
    material.albedo = read_vec3(albedo, "albedo");
    material.emission = read_vec3(emission, "emission");
    require(min_component(material.albedo) >= 0.0f && max_component(material.albedo) <= 1.0f,
            "albedo must lie in [0,1] per channel");
    require(min_component(material.emission) >= 0.0f, "emission must be >= 0 per channel");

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

    std::lock_guard<std::mutex> lock(s->mutex);
    mesh.name = "mesh " + std::to_string(s->scene.meshes.size());
    mesh.material = static_cast<int>(s->scene.materials.size());
    s->scene.materials.reserve(s->scene.materials.size() + 1);
    s->scene.meshes.reserve(s->scene.meshes.size() + 1);
    // Nothing below throws: the scene gets both or neither.
    s->scene.materials.push_back(material);
    s->scene.meshes.push_back(std::move(mesh));
    s->dirty = true;
  });
}

VRC_API VRCError vrcQueryInScattering(VRCScene scene, const float* points, const float* directions, size_t count,
                                      unsigned int components, int samples, unsigned int seed, float* radiance,
                                      float* gradient) {
  return guard_code(__func__, [&](Call& call) {
    VRCSceneImpl* s = get_scene(call, scene);
    require_pointer(points, "points");
    require_pointer(radiance, "radiance");
    require(count > 0, "count is 0");
    require(count <= (size_t(1) << 28), "count " + std::to_string(count) + " is too large for one batch");
    require(samples >= 1 && samples <= (1 << 20), "samples must lie in [1, 2^20], got " + std::to_string(samples));
    require(components != 0, "components is 0: ask for at least one component");
    require((components & ~(VRC_COMPONENT_SS_LIGHTS | VRC_COMPONENT_SS_SURFACES | VRC_COMPONENT_MS)) == 0,
            "components has unknown bits");
    for (size_t i = 0; i < 3 * count; ++i) {
      require(std::isfinite(points[i]), "points: point " + std::to_string(i / 3) + " has a non-finite coordinate");
      if (directions)
        require(std::isfinite(directions[i]), "directions: direction " + std::to_string(i / 3) + " is not finite");
    }
    if (directions)
      for (size_t i = 0; i < count; ++i) {
        const float* d = directions + 3 * i;
        require(d[0] != 0.0f || d[1] != 0.0f || d[2] != 0.0f, "directions: direction " + std::to_string(i) + " is zero");
      }
    std::shared_ptr<const DeviceScene> committed;
    {
      std::lock_guard<std::mutex> lock(s->mutex);
      require(s->committed != nullptr && !s->dirty, "scene is not committed (vrcCommitScene after the last edit)",
              VRC_ERROR_INVALID_OPERATION);
      committed = s->committed;
    }
    InScatterBatch batch;
    batch.points = points;
    batch.directions = directions;
    batch.count = count;
    batch.samples = samples;
    batch.seed = seed;
    // Into temporaries first: a failed query leaves the caller's buffers untouched. The components
    // are summed; each draws its own random numbers (the seed mixed with its bit).
    std::vector<float> value(3 * count, 0.0f), grad(9 * count, 0.0f), v(3 * count), g(9 * count);
    using Evaluate = void (*)(const DeviceScene&, const InScatterBatch&, float*, float*);
    const std::pair<unsigned int, Evaluate> parts[] = {
        {VRC_COMPONENT_SS_LIGHTS,
         [](const DeviceScene& sc, const InScatterBatch& b, float* val, float* gr) { single_scatter_device(sc, b, val, gr); }},
        {VRC_COMPONENT_SS_SURFACES,
         [](const DeviceScene& sc, const InScatterBatch& b, float* val, float* gr) { surface_scatter_device(sc, b, val, gr); }},
        {VRC_COMPONENT_MS,
         [](const DeviceScene& sc, const InScatterBatch& b, float* val, float* gr) { multiple_scatter_device(sc, b, val, gr); }},
    };
    for (const auto& [bit, evaluate] : parts) {
      if (!(components & bit)) continue;
      InScatterBatch b = batch;
      if (bit != VRC_COMPONENT_SS_LIGHTS) b.seed = seed ^ (0x9E3779B9u * bit);
      evaluate(*committed, b, v.data(), g.data());
      for (size_t i = 0; i < value.size(); ++i) value[i] += v[i];
      for (size_t i = 0; i < grad.size(); ++i) grad[i] += g[i];
    }
    std::copy(value.begin(), value.end(), radiance);
    if (gradient) std::copy(grad.begin(), grad.end(), gradient);
  });
}

VRC_API VRCError vrcSceneSetCamera(VRCScene scene, const float origin[3], const float target[3], const float up[3],
                                   float fov_degrees, int width, int height) {
  return guard_code(__func__, [&](Call& call) {
    VRCSceneImpl* s = get_scene(call, scene);
    Camera cam;
    cam.origin = read_vec3(origin, "origin");
    cam.target = read_vec3(target, "target");
    cam.up = read_vec3(up, "up");
    require(std::isfinite(fov_degrees) && fov_degrees > 0.0f && fov_degrees < 180.0f,
            "fov_degrees must lie in (0, 180), got " + std::to_string(fov_degrees));
    require(width >= 1 && height >= 1,
            "the resolution must be at least 1x1, got " + std::to_string(width) + "x" + std::to_string(height));
    require(width <= 16384 && height <= 16384,
            "the resolution is limited to 16384 per side, got " + std::to_string(width) + "x" +
                std::to_string(height));
    vec3 view = cam.target - cam.origin;
    require(length(view) > 0.0f, "origin and target coincide");
    require(length(cam.up) > 0.0f, "up is the zero vector");
    require(length(cross(normalize(view), normalize(cam.up))) > 1e-6f, "up is parallel to the view direction");
    cam.fov_degrees = fov_degrees;
    cam.width = width;
    cam.height = height;
    std::lock_guard<std::mutex> lock(s->mutex);
    s->scene.camera = cam;
    s->dirty = true;
  });
}

VRC_API VRCError vrcCommitScene(VRCScene scene) {
  return guard_code(__func__, [&](Call& call) {
    VRCSceneImpl* s = get_scene(call, scene);
    std::lock_guard<std::mutex> lock(s->mutex);
    // Built aside: if validation or the upload fails, the previous committed state stays.
    auto committed = std::make_shared<DeviceScene>(s->device->device, s->scene);
    s->committed = std::move(committed);
    s->dirty = false;
  });
}

// ---- renderers --------------------------------------------------------------------------------

VRC_API VRCRenderer vrcNewRenderer(VRCDevice device, const char* integrator) {
  return guard_value(__func__, static_cast<VRCRenderer>(nullptr), [&](Call& call) {
    VRCDeviceImpl* d = get_device(call, device);
    require_string(integrator, "integrator");
    VRCRendererImpl* r = publish(std::make_unique<VRCRendererImpl>(d, integrator), HandleKind::Renderer);
    retain(d);
    return r;
  });
}

VRC_API void vrcRetainRenderer(VRCRenderer renderer) {
  guard_code(__func__, [&](Call& call) { retain(get_renderer(call, renderer)); });
}

VRC_API void vrcReleaseRenderer(VRCRenderer renderer) {
  guard_code(__func__, [&](Call& call) {
    VRCRendererImpl* r = get_renderer(call, renderer);
    if (r->render_thread.load() == std::this_thread::get_id() && r->refs.load() == 1)
      fail(VRC_ERROR_INVALID_OPERATION, "the last reference of a renderer cannot be released while it renders");
    call.device = nullptr;
    release(r);
  });
}

VRC_API VRCError vrcSetRendererScene(VRCRenderer renderer, VRCScene scene) {
  return guard_code(__func__, [&](Call& call) {
    VRCRendererImpl* r = get_renderer(call, renderer);
    VRCSceneImpl* s = get_scene(call, scene);
    call.device = r->device;
    require(s->device == r->device, "the scene and the renderer belong to different devices");
    auto lock = lock_renderer(r);
    std::shared_ptr<const DeviceScene> committed;
    {
      std::lock_guard<std::mutex> scene_lock(s->mutex);
      if (!s->committed || s->dirty)
        fail(VRC_ERROR_INVALID_OPERATION, "scene is not committed (call vrcCommitScene after the last change)");
      committed = s->committed;
    }
    r->renderer.set_scene(committed);
    r->current = committed;
    if (r->scene != s) {
      retain(s);
      if (r->scene) release(r->scene);
      r->scene = s;
    }
  });
}

VRC_API VRCError vrcSetRenderer1i(VRCRenderer renderer, const char* name, int value) {
  return guard_code(__func__, [&](Call& call) {
    VRCRendererImpl* r = get_renderer(call, renderer);
    require_string(name, "name");
    auto lock = lock_renderer(r);
    r->renderer.set_int(name, value);
  });
}

VRC_API VRCError vrcSetRenderer1f(VRCRenderer renderer, const char* name, float value) {
  return guard_code(__func__, [&](Call& call) {
    VRCRendererImpl* r = get_renderer(call, renderer);
    require_string(name, "name");
    require(std::isfinite(value), std::string("option \"") + name + "\": the value is not finite");
    auto lock = lock_renderer(r);
    r->renderer.set_float(name, value);
  });
}

VRC_API VRCError vrcGetRenderer1i(VRCRenderer renderer, const char* name, int* value) {
  return guard_code(__func__, [&](Call& call) {
    VRCRendererImpl* r = get_renderer(call, renderer);
    require_string(name, "name");
    require_pointer(value, "value");
    auto lock = lock_renderer(r);
    *value = r->renderer.get_int(name);
  });
}

VRC_API VRCError vrcGetRenderer1f(VRCRenderer renderer, const char* name, float* value) {
  return guard_code(__func__, [&](Call& call) {
    VRCRendererImpl* r = get_renderer(call, renderer);
    require_string(name, "name");
    require_pointer(value, "value");
    auto lock = lock_renderer(r);
    *value = r->renderer.get_float(name);
  });
}

VRC_API VRCError vrcSetRendererProgressFunction(VRCRenderer renderer, VRCProgressFunction f, void* user) {
  return guard_code(__func__, [&](Call& call) {
    VRCRendererImpl* r = get_renderer(call, renderer);
    auto lock = lock_renderer(r);
    if (f)
      r->renderer.set_progress([f, user](double progress) { return f(user, progress); });
    else
      r->renderer.set_progress(ProgressFn());
  });
}

VRC_API VRCError vrcRender(VRCRenderer renderer) {
  return guard_code(__func__, [&](Call& call) {
    VRCRendererImpl* r = get_renderer(call, renderer);
    auto lock = lock_renderer(r);
    if (!r->scene) fail(VRC_ERROR_INVALID_OPERATION, "the renderer has no scene (call vrcSetRendererScene)");
    std::shared_ptr<const DeviceScene> committed;
    {
      std::lock_guard<std::mutex> scene_lock(r->scene->mutex);
      if (!r->scene->committed || r->scene->dirty)
        fail(VRC_ERROR_INVALID_OPERATION,
             "scene is not committed: it changed after the last vrcCommitScene");
      committed = r->scene->committed;
    }
    // A scene committed again since vrcSetRendererScene: render its latest committed state.
    if (committed != r->current) {
      r->renderer.set_scene(committed);
      r->current = committed;
    }
    struct RenderingMark {
      VRCRendererImpl* r;
      explicit RenderingMark(VRCRendererImpl* x) : r(x) { r->render_thread.store(std::this_thread::get_id()); }
      ~RenderingMark() { r->render_thread.store(std::thread::id()); }
    } mark(r);
    r->renderer.render();
  });
}

VRC_API VRCError vrcGetFramebufferSize(VRCRenderer renderer, int* width, int* height) {
  return guard_code(__func__, [&](Call& call) {
    VRCRendererImpl* r = get_renderer(call, renderer);
    require_pointer(width, "width");
    require_pointer(height, "height");
    auto lock = lock_renderer(r);
    *width = r->renderer.width();
    *height = r->renderer.height();
  });
}

VRC_API VRCError vrcGetFramebuffer(VRCRenderer renderer, float* rgb, size_t float_count) {
  return guard_code(__func__, [&](Call& call) {
    VRCRendererImpl* r = get_renderer(call, renderer);
    require_pointer(rgb, "rgb");
    require(float_count > 0, "float_count is 0");
    auto lock = lock_renderer(r);
    const std::vector<float>& fb = r->renderer.framebuffer();
    size_t need = 3 * static_cast<size_t>(r->renderer.width()) * static_cast<size_t>(r->renderer.height());
    if (need == 0 || fb.size() < need)
      fail(VRC_ERROR_INVALID_OPERATION, "nothing has been rendered yet (call vrcRender)");
    require(float_count >= need, "rgb holds " + std::to_string(float_count) + " floats, the " +
                                     std::to_string(r->renderer.width()) + "x" +
                                     std::to_string(r->renderer.height()) + " image needs " + std::to_string(need));
    std::memcpy(rgb, fb.data(), need * sizeof(float));
  });
}

VRC_API VRCError vrcGetRendererImage(VRCRenderer renderer, const char* name, float* rgb, size_t float_count) {
  return guard_code(__func__, [&](Call& call) {
    VRCRendererImpl* r = get_renderer(call, renderer);
    require_string(name, "name");
    require_pointer(rgb, "rgb");
    auto lock = lock_renderer(r);
    const std::vector<float>* img = r->renderer.image(name);
    require(img != nullptr, "the last render of integrator '" + r->renderer.integrator_name() + "' has no image '" +
                                std::string(name) + "'");
    require(float_count >= img->size(), "rgb holds " + std::to_string(float_count) + " floats, image '" +
                                            std::string(name) + "' needs " + std::to_string(img->size()));
    std::memcpy(rgb, img->data(), img->size() * sizeof(float));
  });
}

VRC_API const char* vrcGetRendererStats(VRCRenderer renderer) {
  return guard_value(__func__, static_cast<const char*>(nullptr), [&](Call& call) {
    VRCRendererImpl* r = get_renderer(call, renderer);
    auto lock = lock_renderer(r);
    return r->renderer.stats_json().c_str();
  });
}

VRC_API const char* vrcGetRendererPlan(VRCRenderer renderer) {
  return guard_value(__func__, static_cast<const char*>(nullptr), [&](Call& call) {
    VRCRendererImpl* r = get_renderer(call, renderer);
    auto lock = lock_renderer(r);
    if (!r->scene) fail(VRC_ERROR_INVALID_OPERATION, "the renderer has no scene (call vrcSetRendererScene)");
    {
      std::lock_guard<std::mutex> scene_lock(r->scene->mutex);
      if (!r->scene->committed || r->scene->dirty)
        fail(VRC_ERROR_INVALID_OPERATION, "scene is not committed: it changed after the last vrcCommitScene");
      if (r->scene->committed != r->current) {
        r->renderer.set_scene(r->scene->committed);
        r->current = r->scene->committed;
      }
    }
    std::string text = r->renderer.plan().json();
    r->plan_json.swap(text);
    return r->plan_json.c_str();
  });
}

VRC_API VRCError vrcSetRendererForce(VRCRenderer renderer, const char* effect, const char* value) {
  return guard_code(__func__, [&](Call& call) {
    VRCRendererImpl* r = get_renderer(call, renderer);
    require_string(effect, "effect");
    require_string(value, "value");
    const std::string v = value;
    require(v == "on" || v == "off" || v == "auto",
            std::string("effect '") + effect + "': value must be \"on\", \"off\" or \"auto\", got \"" + v + "\"");
    auto lock = lock_renderer(r);
    r->renderer.set_force(effect, v == "on" ? Force::On : v == "off" ? Force::Off : Force::Auto);
  });
}

// ---- images -----------------------------------------------------------------------------------

VRC_API VRCError vrcWriteImage(const char* path, const float* rgb, int width, int height) {
  return guard_code(__func__, [&](Call&) {
    require_string(path, "path");
    require_pointer(rgb, "rgb");
    require(width >= 1 && height >= 1,
            "the image size must be at least 1x1, got " + std::to_string(width) + "x" + std::to_string(height));
    std::string p = path;
    size_t dot = p.find_last_of("./");
    std::string ext = dot != std::string::npos && p[dot] == '.' ? p.substr(dot) : "";
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    require(ext == ".exr" || ext == ".png",
            "cannot write '" + p + "': the extension must be .exr or .png" +
                (ext.empty() ? std::string() : " (got " + ext + ")"));
    const size_t count = 3 * static_cast<size_t>(width) * static_cast<size_t>(height);
    std::vector<float> pixels(rgb, rgb + count);
    for (size_t i = 0; i < count; ++i)
      if (!std::isfinite(pixels[i]))
        fail(VRC_ERROR_INVALID_ARGUMENT, "pixel (" + std::to_string(i / 3 % static_cast<size_t>(width)) + ", " +
                                             std::to_string(i / 3 / static_cast<size_t>(width)) +
                                             ") has a non-finite value; nothing written to '" + p + "'");
    if (ext == ".exr")
      write_exr(p, width, height, pixels);
    else
      write_png(p, width, height, pixels);
  });
}

VRC_API VRCError vrcReadImage(const char* path, float* rgb, size_t float_count, int* width, int* height) {
  return guard_code(__func__, [&](Call&) {
    require_string(path, "path");
    require_pointer(width, "width");
    require_pointer(height, "height");
    int w = 0, h = 0;
    if (!rgb) {
      read_exr_size(path, w, h);
    } else {
      std::vector<float> pixels;
      read_exr(path, w, h, pixels);
      const size_t need = 3 * static_cast<size_t>(w) * static_cast<size_t>(h);
      require(float_count >= need, "rgb holds " + std::to_string(float_count) + " floats, the " +
                                       std::to_string(w) + "x" + std::to_string(h) + " image in '" + path +
                                       "' needs " + std::to_string(need));
      require(pixels.size() >= need, "'" + std::string(path) + "': fewer pixels read than its size says",
              VRC_ERROR_IO);
      std::memcpy(rgb, pixels.data(), need * sizeof(float));
    }
    *width = w;
    *height = h;
  });
}

}  // extern "C"
