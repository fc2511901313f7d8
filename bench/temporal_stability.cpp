// Temporal stability of an animated scene: rc and pt render every frame at equal time per frame,
// and the flicker figure of each is the mean absolute frame-to-frame difference of luminance over
// the medium's pixels, divided by their mean luminance (averaged over the frame pairs).
//   vrc-bench-temporal SCENE.json [--width W] [--frames N]
// rc renders the sequence first with one renderer (its caches carry over between frames that
// differ only in the camera); pt's spp per frame is set from a timed pilot so its time per frame
// matches rc's mean. Prints one JSON object. The medium's pixels: those whose centre ray crosses a
// medium boundary before any surface, in both frames of a pair.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>
#include <nlohmann/json.hpp>
#include "device/device.h"
#include "render/renderer.h"
#include "scene/device_scene.h"
#include "scene/scene.h"

using namespace vrc;

namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

std::vector<uint8_t> medium_mask(const DeviceScene& ds) {
  const vrc_scene_info& info = ds.info();
  auto v = [](const cl_float4& a) { return vec3(a.s[0], a.s[1], a.s[2]); };
  std::vector<uint8_t> mask(size_t(info.width) * info.height, 0);
  for (int y = 0; y < info.height; ++y)
    for (int x = 0; x < info.width; ++x) {
      const float sx = 2.0f * (x + 0.5f) / info.width - 1.0f, sy = 1.0f - 2.0f * (y + 0.5f) / info.height;
      const vec3 d = normalize(v(info.cam_forward) + v(info.cam_right) * sx + v(info.cam_up) * sy);
      float t = 0.0f;
      bool in_medium = info.camera_medium >= 0;
      const int tri = ds.closest_hit(v(info.cam_origin), d, 0.0f, t);
      if (tri >= 0 && ds.triangles[size_t(tri)].medium >= 0) in_medium = true;
      mask[size_t(y) * info.width + x] = in_medium ? 1 : 0;
    }
  return mask;
}

double flicker(const std::vector<std::vector<float>>& frames, const std::vector<std::vector<uint8_t>>& masks) {
  double sum = 0.0;
  int pairs = 0;
  for (size_t f = 1; f < frames.size(); ++f) {
    double diff = 0.0, level = 0.0;
    size_t n = 0;
    for (size_t p = 0; p < masks[f].size(); ++p) {
      if (!masks[f][p] || !masks[f - 1][p]) continue;
      auto lum = [&](const std::vector<float>& img) {
        return 0.2126 * img[3 * p] + 0.7152 * img[3 * p + 1] + 0.0722 * img[3 * p + 2];
      };
      diff += std::fabs(lum(frames[f]) - lum(frames[f - 1]));
      level += 0.5 * (lum(frames[f]) + lum(frames[f - 1]));
      ++n;
    }
    if (n == 0 || level <= 0.0) continue;
    sum += diff / level;
    ++pairs;
  }
  return pairs ? sum / pairs : 0.0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: vrc-bench-temporal SCENE.json [--width W] [--frames N]\n");
    return 2;
  }
  const std::string path = argv[1];
  int width = 0, frames = 0;
  for (int i = 2; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--width")) width = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--frames")) frames = std::atoi(argv[i + 1]);
  }
  try {
    auto device = Device::create("");
    auto load = [&](int f) {
      Scene s;
      load_scene_file(s, path, f);
      if (width > 0) {
        s.camera.height = std::max(1, int(std::lround(double(s.camera.height) * width / s.camera.width)));
        s.camera.width = width;
      }
      return s;
    };
    Scene first = load(0);
    const int n = frames > 0 ? std::min(frames, first.frame_count) : first.frame_count;
    std::vector<std::shared_ptr<DeviceScene>> scenes;
    std::vector<std::vector<uint8_t>> masks;
    for (int f = 0; f < n; ++f) {
      scenes.push_back(std::make_shared<DeviceScene>(device, load(f)));
      masks.push_back(medium_mask(*scenes.back()));
    }
    // rc: one renderer over the whole sequence.
    Renderer rc(device, "rc");
    std::vector<std::vector<float>> rc_frames;
    double rc_time = 0.0, reused = 0.0;
    for (int f = 0; f < n; ++f) {
      rc.set_scene(scenes[size_t(f)]);
      const double t0 = now();
      rc.render();
      rc_time += now() - t0;
      rc_frames.push_back(rc.framebuffer());
      const nlohmann::json st = nlohmann::json::parse(rc.stats_json());
      if (st.contains("cache") && st["cache"].contains("reused_records")) reused += st["cache"]["reused_records"].get<double>();
    }
    const double rc_per_frame = rc_time / n;
    // pt: a pilot at 4 spp on frame 0 (after a warm-up that compiles the kernels) sets the spp.
    auto pt_render = [&](int f, int spp, double* seconds) {
      Renderer pt(device, "pt");
      pt.set_int("spp", spp);
      pt.set_int("seed", f);
      pt.set_scene(scenes[size_t(f)]);
      const double t0 = now();
      pt.render();
      if (seconds) *seconds = now() - t0;
      return pt.framebuffer();
    };
    double pilot = 0.0;
    pt_render(0, 1, nullptr);
    pt_render(0, 4, &pilot);
    const int pt_spp = std::max(1, int(std::lround(4.0 * rc_per_frame / std::max(pilot, 1e-9))));
    std::vector<std::vector<float>> pt_frames;
    double pt_time = 0.0;
    for (int f = 0; f < n; ++f) {
      double s = 0.0;
      pt_frames.push_back(pt_render(f, pt_spp, &s));
      pt_time += s;
    }
    const double f_rc = flicker(rc_frames, masks), f_pt = flicker(pt_frames, masks);
    std::printf("{\"scene\": \"%s\", \"frames\": %d, \"width\": %d, \"height\": %d, \"rc_seconds_per_frame\": %.4f, "
                "\"rc_first_frame_records_reused\": 0, \"rc_records_reused_total\": %.0f, "
                "\"pt_spp\": %d, \"pt_seconds_per_frame\": %.4f, \"flicker_rc\": %.5f, \"flicker_pt\": %.5f, "
                "\"flicker_pt_over_rc\": %.3f}\n",
                path.c_str(), n, scenes[0]->info().width, scenes[0]->info().height, rc_per_frame, reused, pt_spp,
                pt_time / n, f_rc, f_pt, f_rc > 0 ? f_pt / f_rc : 0.0);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vrc-bench-temporal: %s\n", e.what());
    return 1;
  }
  return 0;
}
