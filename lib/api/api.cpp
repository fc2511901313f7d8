// The C API (include/vrc.h): devices, scenes from files, renderers and images, and the handles'
// lifetimes; the frame every entry point runs in is api/call.h. No exception ever leaves this file.
#include <cctype>
#include <cmath>
#include <cstring>
#include <limits>
#include <new>
#include <string>
#include <unordered_map>
#include <nlohmann/json.hpp>

#include "api/call.h"
#include "core/error.h"
#include "api/handles.h"
#include "core/quote.h"
#include "io/image_io.h"
#include "render/integrators.h"
#include "render/options.h"
#include "vrc.h"

#ifndef VRC_VERSION_STRING
#define VRC_STRINGIFY2(x) #x
#define VRC_STRINGIFY(x) VRC_STRINGIFY2(x)
#define VRC_VERSION_STRING \
  VRC_STRINGIFY(VRC_VERSION_MAJOR) "." VRC_STRINGIFY(VRC_VERSION_MINOR) "." VRC_STRINGIFY(VRC_VERSION_PATCH)
#endif

namespace vrc::api {
namespace {

// Locks a renderer for one call. A call on the renderer made from inside its own vrcRender (from
// the progress function) is refused instead of deadlocking.
std::unique_lock<std::mutex> lock_renderer(VRCRendererImpl* r) {
  if (r->render_thread.load() == std::this_thread::get_id())
    fail(VRC_ERROR_INVALID_OPERATION, "the renderer is rendering on this thread (called from its progress function)");
  return std::unique_lock<std::mutex>(r->mutex);
}

// The option table of a named integrator, else VRC_ERROR_INVALID_ARGUMENT naming it.
const std::vector<OptionSpec>& integrator_options(const char* integrator) {
  require_string(integrator, "integrator");
  return *integrator_entry(integrator).options;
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
  return take_error(message);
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
    fail(VRC_ERROR_INVALID_ARGUMENT, "unknown device property " + squote(name) +
                                         " (known: name, platform, type, spec)");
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

VRC_API VRCError vrcSceneLoadFileFrame(VRCScene scene, const char* path, int frame) {
  return guard_code(__func__, [&](Call& call) {
    VRCSceneImpl* s = get_scene(call, scene);
    require_string(path, "path");
    Scene updated;  // replaces the content: each frame is the whole scene
    load_scene_file(updated, path, frame);
    std::lock_guard<std::mutex> lock(s->mutex);
    s->scene = std::move(updated);
    s->dirty = true;
  });
}

VRC_API VRCError vrcGetSceneFrameCount(VRCScene scene, int* count) {
  return guard_code(__func__, [&](Call& call) {
    VRCSceneImpl* s = get_scene(call, scene);
    require_pointer(count, "count");
    std::lock_guard<std::mutex> lock(s->mutex);
    *count = s->scene.frame_count;
  });
}

VRC_API VRCError vrcGetSceneCamera(VRCScene scene, float origin[3], float target[3], float up[3],
                                   float* fov_degrees, int* width, int* height) {
  return guard_code(__func__, [&](Call& call) {
    VRCSceneImpl* s = get_scene(call, scene);
    std::lock_guard<std::mutex> lock(s->mutex);
    const Camera& cam = s->scene.camera;
    auto put = [](float* out, const vec3& v) {
      if (!out) return;
      out[0] = v.x;
      out[1] = v.y;
      out[2] = v.z;
    };
    put(origin, cam.origin);
    put(target, cam.target);
    put(up, cam.up);
    if (fov_degrees) *fov_degrees = cam.fov_degrees;
    if (width) *width = cam.width;
    if (height) *height = cam.height;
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
    Mesh mesh = read_mesh(positions, vertex_count, indices, triangle_count);
    Material material;
    material.albedo = read_vec3(albedo, "albedo");
    material.emission = read_vec3(emission, "emission");
    require(min_component(material.albedo) >= 0.0f && max_component(material.albedo) <= 1.0f,
            "albedo must lie in [0,1] per channel");
    require(min_component(material.emission) >= 0.0f, "emission must be >= 0 per channel");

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
    nlohmann::json warnings = nlohmann::json::array();
    for (const std::string& w : committed->warnings) warnings.push_back(w);
    s->warnings_json = warnings.dump();
    s->committed = std::move(committed);
    s->dirty = false;
  });
}

VRC_API const char* vrcGetSceneWarnings(VRCScene scene) {
  return guard_value(__func__, static_cast<const char*>(nullptr), [&](Call& call) {
    VRCSceneImpl* s = get_scene(call, scene);
    std::lock_guard<std::mutex> lock(s->mutex);
    if (!s->committed) fail(VRC_ERROR_INVALID_OPERATION, "the scene has not been committed (call vrcCommitScene)");
    return s->warnings_json.c_str();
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

VRC_API int vrcGetIntegratorOptionCount(const char* integrator) {
  return guard_value(__func__, -1, [&](Call&) { return static_cast<int>(integrator_options(integrator).size()); });
}

VRC_API VRCError vrcGetIntegratorOption(const char* integrator, int index, VRCOptionInfo* info) {
  return guard_code(__func__, [&](Call&) {
    const std::vector<OptionSpec>& table = integrator_options(integrator);
    require_pointer(info, "info");
    require(index >= 0 && static_cast<size_t>(index) < table.size(),
            "option index " + std::to_string(index) + " is out of range (" + std::to_string(table.size()) +
                " options for integrator '" + integrator + "')");
    const OptionSpec& s = table[static_cast<size_t>(index)];
    info->name = s.name;
    info->type = s.type == OptionType::Int ? VRC_OPTION_INT : VRC_OPTION_FLOAT;
    info->default_value = s.default_value;
    info->min_value = s.min;
    info->max_value = s.max;
    info->description = s.doc;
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

VRC_API VRCError vrcSetRendererPassFunction(VRCRenderer renderer, VRCPassFunction f, void* user) {
  return guard_code(__func__, [&](Call& call) {
    VRCRendererImpl* r = get_renderer(call, renderer);
    auto lock = lock_renderer(r);
    if (!f) {
      r->renderer.set_pass_function(PassFn());
      return;
    }
    r->renderer.set_pass_function([f, user](int pass, double estimate, const std::vector<float>& rgb, int width,
                                            int height) { return f(user, pass, estimate, rgb.data(), width, height); });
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
    auto lock = lock_renderer(r);
    const std::vector<float>& fb = r->renderer.framebuffer();
    size_t need = 3 * static_cast<size_t>(r->renderer.width()) * static_cast<size_t>(r->renderer.height());
    // Before the size check: a caller asking before any render has no size to pass.
    if (need == 0 || fb.size() < need)
      fail(VRC_ERROR_INVALID_OPERATION, "no image yet: nothing has been rendered (call vrcRender)");
    require(float_count > 0, "float_count is 0");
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
    require(img != nullptr, "the last render of integrator '" + r->renderer.integrator_name() + "' has no image " +
                                squote(name));
    require(float_count >= img->size(), "rgb holds " + std::to_string(float_count) + " floats, image " +
                                            squote(name) + " needs " + std::to_string(img->size()));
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
            "cannot write " + squote(p) + ": the extension must be .exr or .png" +
                (ext.empty() ? std::string() : " (got " + squote(ext) + ")"));
    const size_t count = 3 * static_cast<size_t>(width) * static_cast<size_t>(height);
    std::vector<float> pixels(rgb, rgb + count);
    for (size_t i = 0; i < count; ++i)
      if (!std::isfinite(pixels[i]))
        fail(VRC_ERROR_INVALID_ARGUMENT, "pixel (" + std::to_string(i / 3 % static_cast<size_t>(width)) + ", " +
                                             std::to_string(i / 3 / static_cast<size_t>(width)) +
                                             ") has a non-finite value; nothing written to " + squote(p));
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
                                       std::to_string(w) + "x" + std::to_string(h) + " image in " + squote(path) +
                                       " needs " + std::to_string(need));
      require(pixels.size() >= need, squote(path) + ": fewer pixels read than its size says",
              VRC_ERROR_IO);
      std::memcpy(rgb, pixels.data(), need * sizeof(float));
    }
    *width = w;
    *height = h;
  });
}

}  // extern "C"
