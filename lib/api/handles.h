// What the opaque C handles of vrc.h point to. Only lib/api uses these.
//
// Every object starts with a kind tag (its magic) and an atomic reference count. Live handles are
// also recorded in a registry (address -> kind), so a released handle, a handle of another kind
// or a stray pointer is reported as an invalid argument without being dereferenced.
#pragma once
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "device/device.h"
#include "render/renderer.h"
#include "scene/device_scene.h"
#include "scene/scene.h"
#include "vrc.h"

namespace vrc::api {

enum class HandleKind : uint32_t {
  None = 0,
  Device = 0x44435256u,    // "VRCD"
  Scene = 0x53435256u,     // "VRCS"
  Renderer = 0x52435256u,  // "VRCR"
};

const char* handle_kind_name(HandleKind kind);

struct HandleBase {
  explicit HandleBase(HandleKind k) : magic(k) {}
  HandleKind magic;  // cleared when the object is destroyed
  std::atomic<int> refs{1};
};

// The registry of live handles (thread-safe). lookup returns HandleKind::None for unknown addresses.
void register_handle(const void* handle, HandleKind kind);
void unregister_handle(const void* handle);
HandleKind lookup_handle(const void* handle);

}  // namespace vrc::api

struct VRCDeviceImpl : vrc::api::HandleBase {
  explicit VRCDeviceImpl(std::shared_ptr<vrc::Device> d)
      : HandleBase(vrc::api::HandleKind::Device), device(std::move(d)) {}
  std::shared_ptr<vrc::Device> device;
  std::mutex callback_mutex;  // guards error_function and error_user
  VRCErrorFunction error_function = nullptr;
  void* error_user = nullptr;
};

struct VRCSceneImpl : vrc::api::HandleBase {
  explicit VRCSceneImpl(VRCDeviceImpl* d) : HandleBase(vrc::api::HandleKind::Scene), device(d) {}
  VRCDeviceImpl* device;  // retained
  std::mutex mutex;       // guards everything below
  vrc::Scene scene;
  std::shared_ptr<const vrc::DeviceScene> committed;  // the state of the last successful commit
  bool dirty = false;  // edited since the last commit (an uncommitted scene also has committed == null)
  std::string warnings_json = "[]";  // the last commit's warnings (vrcGetSceneWarnings)
};

struct VRCRendererImpl : vrc::api::HandleBase {
  VRCRendererImpl(VRCDeviceImpl* d, const std::string& integrator)
      : HandleBase(vrc::api::HandleKind::Renderer), device(d), renderer(d->device, integrator) {}
  VRCDeviceImpl* device;  // retained
  std::mutex mutex;       // serializes calls on this renderer; held for the whole of vrcRender
  std::atomic<std::thread::id> render_thread{};  // the thread inside vrcRender, if any
  vrc::Renderer renderer;
  VRCSceneImpl* scene = nullptr;                   // retained
  std::shared_ptr<const vrc::DeviceScene> current;  // what renderer.set_scene last received
  std::string plan_json;  // what vrcGetRendererPlan last returned
};
