// libFuzzer harness (scripts/fuzz.sh): sequences of C API calls read from the input bytes, on a few
// scene and renderer slots: creation, retain/release, loads, meshes and cameras with arbitrary
// numbers, commits, options by name, renders, framebuffer and image reads with arbitrary sizes,
// in-scattering queries, calls on released handles (vrc.h: a released handle is an invalid
// argument, never dereferenced) and a render on one thread while another calls the renderer.
// Findings: crashes, sanitizer reports, and an error message that spans lines (device build logs,
// VRC_ERROR_DEVICE, may). Renders stay cheap: every scene starts with a 4x4 camera, the camera
// call sets at most 8x8 (a snippet sets 16384x4), option values are small.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <thread>
#include <vector>
#include "vrc.h"

namespace {

class Input {
 public:
  Input(const uint8_t* data, size_t size) : data_(data), size_(size) {}
  bool done() const { return pos_ >= size_; }
  uint8_t byte() { return pos_ < size_ ? data_[pos_++] : 0; }
  float number() {
    // Mostly ordinary values, sometimes any bit pattern (NaN, inf, denormals).
    const uint8_t kind = byte();
    if (kind < 200) return (float(byte()) - 128.0f) / 16.0f;
    uint32_t bits = 0;
    for (int i = 0; i < 4; ++i) bits = bits << 8 | byte();
    float f;
    std::memcpy(&f, &bits, sizeof f);
    return f;
  }
  std::string text(size_t max) {
    const size_t n = byte() % (max + 1);
    std::string s;
    for (size_t i = 0; i < n && !done(); ++i) s.push_back(char(byte()));
    return s;
  }

 private:
  const uint8_t* data_;
  size_t size_, pos_ = 0;
};

const char* const kSnippets[] = {
    R"({"lights": [{"type": "point", "position": [0, 1, 0], "intensity": 2}]})",
    R"({"media": [{"sigma_t": 0.5, "albedo": 0.9, "shape": {"type": "box", "min": [-1, 0, -1], "max": [1, 1, 1]}}]})",
    R"({"shapes": [{"type": "sphere", "center": [0, 0.5, 0], "radius": 0.3, "segments": 6, "emission": 2}]})",
    R"({"lights": [{"type": "spot", "position": [0, 2, 0], "direction": [0, -1, 0], "cutoff_angle": 0.01}]})",
    R"({"camera": {"width": 4, "height": 4}})",
    R"({"media": [{"sigma_t": 1e30, "shape": {"type": "box", "min": [0, 0, 0], "max": [1, 1, 1]}}]})",
    R"({"lights": [{"type": "point", "position": [0, 1, 0], "intensity": 1e38}]})",
    R"({"camera": {"width": 16384}})",
    "{\"lights\": [",
    "",
};
const char* const kOptions[] = {"spp", "seed", "max_scatter", "max_depth", "ms", "surface_cache", "tolerance",
                                "direct_lights", "gather_rays", "march_points", "metric", "no_such_option"};
const char* const kIntegrators[] = {"pt", "rc", "no-such-integrator", ""};
const char* const kImages[] = {"records", "heatmap", "no-such-image"};

void check_message(VRCDevice device) {
  const char* message = nullptr;
  const VRCError code = vrcGetError(device, &message);
  if (code != VRC_ERROR_NONE && code != VRC_ERROR_DEVICE && message && std::strchr(message, '\n')) __builtin_trap();
}

VRCDevice shared_device() {
  static VRCDevice device = vrcNewDevice("cpu");
  return device;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  VRCDevice device = shared_device();
  if (!device) return 0;
  Input in(data, size);
  VRCScene scenes[3] = {};
  VRCRenderer renderers[2] = {};
  std::vector<VRCScene> released_scenes;
  std::vector<VRCRenderer> released_renderers;
  for (int step = 0; step < 64 && !in.done(); ++step) {
    const uint8_t op = in.byte() % 18;
    const int s = in.byte() % 3, r = in.byte() % 2;
    switch (op) {
      case 0:
        if (!scenes[s]) {
          static const float o[3] = {0, 1, 4}, t[3] = {0, 0.5f, 0}, u[3] = {0, 1, 0};
          scenes[s] = vrcNewScene(device);
          vrcSceneSetCamera(scenes[s], o, t, u, 40, 4, 4);
        }
        break;
      case 1:
        if (scenes[s]) released_scenes.push_back(scenes[s]), vrcReleaseScene(scenes[s]), scenes[s] = nullptr;
        break;
      case 2:
        vrcRetainScene(scenes[s]);
        vrcReleaseScene(scenes[s]);
        break;
      case 3: {
        vrcSceneLoadString(scenes[s], kSnippets[in.byte() % (sizeof kSnippets / sizeof kSnippets[0])], nullptr);
        break;
      }
      case 4: {
        float o[3], t[3], u[3];
        for (float* v : {o, t, u})
          for (int i = 0; i < 3; ++i) v[i] = in.number();
        const float fov = in.number() * 10;
        const int w = int(in.byte() % 10) - 1, h = int(in.byte() % 10) - 1;
        vrcSceneSetCamera(scenes[s], o, t, u, fov, w, h);
        break;
      }
      case 5: {
        const size_t vertices = in.byte() % 8, triangles = in.byte() % 4;
        std::vector<float> p(3 * vertices);
        for (float& v : p) v = in.number();
        std::vector<uint32_t> idx(3 * triangles);
        for (uint32_t& i : idx) i = in.byte() % 10;
        float albedo[3], emission[3];
        for (int i = 0; i < 3; ++i) albedo[i] = in.number(), emission[i] = in.number();
        const uint8_t nulls = in.byte();
        vrcSceneAddMesh(scenes[s], nulls & 1 ? nullptr : p.data(), vertices, nulls & 2 ? nullptr : idx.data(), triangles,
                        nulls & 4 ? nullptr : albedo, nulls & 8 ? nullptr : emission);
        break;
      }
      case 6:
        vrcCommitScene(scenes[s]);
        break;
      case 7:
        if (!renderers[r]) renderers[r] = vrcNewRenderer(device, kIntegrators[in.byte() % 4]);
        break;
      case 8:
        vrcSetRendererScene(renderers[r], scenes[s]);
        break;
      case 9: {
        const char* name = kOptions[in.byte() % (sizeof kOptions / sizeof kOptions[0])];
        const int value = int(in.byte() % 6) - 1;
        if (in.byte() & 1) vrcSetRenderer1i(renderers[r], name, value);
        else vrcSetRenderer1f(renderers[r], name, float(value) * 0.5f);
        break;
      }
      case 10:
        vrcRender(renderers[r]);
        break;
      case 11: {
        int w = 0, h = 0;
        vrcGetFramebufferSize(renderers[r], &w, &h);
        std::vector<float> rgb(in.byte() % 256);
        vrcGetFramebuffer(renderers[r], rgb.data(), rgb.size());
        vrcGetRendererImage(renderers[r], kImages[in.byte() % 3], rgb.data(), rgb.size());
        break;
      }
      case 12:
        vrcGetRendererStats(renderers[r]);
        break;
      case 13: {
        const size_t n = in.byte() % 8;
        std::vector<float> pts(3 * n), dirs(3 * n), out(3 * n), grad(9 * n);
        for (float& v : pts) v = in.number();
        for (float& v : dirs) v = in.number();
        vrcQueryInScattering(scenes[s], pts.data(), in.byte() & 1 ? dirs.data() : nullptr, n, in.byte() % 9,
                             in.byte() % 4, in.byte(), out.data(), in.byte() & 1 ? grad.data() : nullptr);
        break;
      }
      case 14:
        if (renderers[r])
          released_renderers.push_back(renderers[r]), vrcReleaseRenderer(renderers[r]), renderers[r] = nullptr;
        break;
      case 15:
        // Use after release: the registry answers invalid argument.
        if (!released_scenes.empty()) vrcCommitScene(released_scenes[in.byte() % released_scenes.size()]);
        if (!released_renderers.empty()) vrcRender(released_renderers[in.byte() % released_renderers.size()]);
        break;
      case 16: {
        // A render on another thread while this one calls the same renderer.
        VRCRenderer target = renderers[r];
        std::thread t([target] { vrcRender(target); vrcGetError(nullptr, nullptr); });
        int spp = 0;
        vrcGetRenderer1i(target, "spp", &spp);
        vrcSetRenderer1i(target, "seed", 3);
        vrcGetRendererStats(target);
        t.join();
        break;
      }
      case 17: {
        const std::string name = in.text(64);
        vrcSetRenderer1i(renderers[r], name.c_str(), 1);
        vrcGetDeviceString(device, name.c_str());
        break;
      }
    }
    check_message(device);
  }
  for (VRCRenderer& rr : renderers) vrcReleaseRenderer(rr);
  for (VRCScene& ss : scenes) vrcReleaseScene(ss);
  vrcGetError(device, nullptr);
  return 0;
}
