// Time for rc against time for the path tracer to reach the same relMSE on one scene, measured in
// this one process:
//   vrc-bench-rc-vs-pt [SCENE.json] [--reference-spp N] [--rc-spp N] [--tolerance E] [--full] [--width W]
//                      [--rc-option NAME=VALUE ...] [--pt-option NAME=VALUE ...] [--light-samplers [--pt-spp N] [--repeat K]]
//                      [--pm-equal-time] [--save DIR]
// Default: rc caching single scattering from lights only, against pt restricted to the same light
// paths (max_depth 1), reference pt at --reference-spp. --full: rc with every component (single
// scattering from lights and surfaces, multiple scattering, path-traced surface term) against full
// pt, reference the scene's Mitsuba 3 render in tests/data (<scene>.exr) when there is one.
// pt is run at 1, 2, 4, ... spp until its relMSE drops below rc's, and its time at rc's relMSE is
// interpolated in log-log (relMSE of an unbiased estimator falls as 1/time). Prints one JSON object.
// --width W renders at W pixels across (the height follows the scene's aspect); the reference is
// then always pt, rendered as two halves: their relMSE / 4 estimates the reference's own noise,
// which every relMSE against it contains, and is subtracted from them before they are compared.
// The comparison is at the rendered resolution (--downsample 1, the default); --box F also reports
// the speed-up with every image box-filtered by F x F (box-filtering averages pt's noise away but
// not rc's bias, so the native figure is the one a user sees). With --full it also measures rc's
// error split (a second seed: noise = relMSE(rc1, rc2) / 2, bias = the rest), pm at its defaults
// (time, relMSE; with --pm-equal-time again with its photon count scaled to rc's time, which it
// then reports), and with --save the error images rc - ref and pt - ref at rc's time.
// --pt-option sets an option of every pt render (reference included). --light-samplers compares pt
// with itself instead: the light hierarchy (light_sampler 1) at --pt-spp N (default 16) against
// choice by power (light_sampler 0) at 1, 2, 4, ... spp, time to the hierarchy's relMSE. With
// --repeat K instead: both at --pt-spp, K times each, alternating (seeds 7, 8, ...: the same for
// both), and the ratio of their costs to equal relMSE, (median time x mean relMSE) by power over
// the same by the hierarchy (relMSE of an unbiased estimator falls as 1 / time) -- the figure for
// scenes of one or few lights, where the two choose alike and only the time can differ.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>
#include "device/device.h"
#include "io/image_io.h"
#include "reference/image_metrics.h"
#include "render/renderer.h"
#include "scene/device_scene.h"
#include "scene/scene.h"

using namespace vrc;

namespace {


struct Run {
  std::vector<float> image;
  double seconds;
  std::string stats;
};

// Extra rc options from the command line (--rc-option NAME=VALUE), set as floats or ints by their type.
std::vector<std::pair<std::string, double>> rc_options, pt_options;

void set_options(Renderer& r, const std::vector<std::pair<std::string, double>>& options) {
  for (const auto& [name, value] : options) {
    if (r.is_int_option(name)) r.set_int(name, int(value));
    else r.set_float(name, float(value));
  }
}

Run render(std::shared_ptr<Device> device, std::shared_ptr<const DeviceScene> scene, const std::string& integrator,
           int spp, int seed, float tolerance, bool full,
           const std::vector<std::pair<std::string, double>>* pm_extra = nullptr) {
  Renderer r(device, integrator);
  if (spp > 0) r.set_int("spp", spp);  // rc: 0 keeps its default
  r.set_int("seed", seed);
  if (integrator == "pt" && !full) r.set_int("max_depth", 1);
  if (integrator == "pt") set_options(r, pt_options);
  if (integrator == "pm" && pm_extra) set_options(r, *pm_extra);
  if (integrator == "rc") {
    r.set_float("tolerance", tolerance);
    if (!full) {
      r.set_int("ss_surfaces", 0);
      r.set_int("ms", 0);
      r.set_int("surface_depth", 1);
    }
    set_options(r, rc_options);
  }
  r.set_scene(scene);
  auto t0 = std::chrono::steady_clock::now();
  r.render();
  double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return {r.framebuffer(), s, r.stats_json()};
}

}  // namespace

int main(int argc, char** argv) {
  std::string scene_path = std::string(VRC_SOURCE_DIR) + "/tests/scenes/fog_point.json";
  int reference_spp = 8192, rc_spp = 0, downsample = 1, box_also = 0;
  std::string save_dir;  // --save DIR: the compared images (filtered) as EXR, for FLIP and crops
  float tolerance = 0.05f;
  bool full = false;
  int width = 0, pt_spp = 16;
  bool light_samplers = false;
  int repeat = 0;
  bool pm_equal_time = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--full")) {
      full = true;
      continue;
    }
    if (!std::strcmp(argv[i], "--reference-spp") && i + 1 < argc) reference_spp = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--rc-spp") && i + 1 < argc) rc_spp = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--tolerance") && i + 1 < argc) tolerance = float(std::atof(argv[++i]));
    else if (!std::strcmp(argv[i], "--width") && i + 1 < argc) width = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--downsample") && i + 1 < argc) downsample = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--box") && i + 1 < argc) box_also = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--save") && i + 1 < argc) save_dir = argv[++i];
    else if (!std::strcmp(argv[i], "--light-samplers")) light_samplers = true;
    else if (!std::strcmp(argv[i], "--pt-spp") && i + 1 < argc) pt_spp = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--pm-equal-time")) pm_equal_time = true;
    else if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc) repeat = std::max(1, std::atoi(argv[++i]));
    else if ((!std::strcmp(argv[i], "--rc-option") || !std::strcmp(argv[i], "--pt-option")) && i + 1 < argc) {
      const bool rc_option = !std::strcmp(argv[i], "--rc-option");
      std::string kv = argv[++i];
      size_t eq = kv.find('=');
      if (eq == std::string::npos) {
        std::fprintf(stderr, "vrc-bench-rc-vs-pt: %s wants NAME=VALUE, got %s\n", argv[i - 1], kv.c_str());
        return 1;
      }
      (rc_option ? rc_options : pt_options).emplace_back(kv.substr(0, eq), std::atof(kv.c_str() + eq + 1));
    }
    else scene_path = argv[i];
  }
  try {
    auto device = Device::create("");
    Scene s;
    load_scene_file(s, scene_path);
    if (width > 0) {
      s.camera.height = std::max(1, int(std::lround(double(s.camera.height) * width / s.camera.width)));
      s.camera.width = width;
    }
    auto scene = std::make_shared<DeviceScene>(device, s);
    {
      // Where the commit's time and memory went (scale figures for large scenes).
      const DeviceScene::CommitStats& c = scene->commit_stats();
      std::fprintf(stderr,
                   "commit: %.2f s (triangles %.2f, bvh %.2f, lights %.3f of which hierarchy %.3f, media %.2f, "
                   "light volumes %.2f, embree %.2f, upload %.2f); %zu triangles %.1f MB, bvh %.1f MB, lights %zu "
                   "%.3f MB, hierarchy %zu nodes %.3f MB, grids %.1f MB\n",
                   c.total_s, c.triangles_s, c.bvh_s, c.lights_s, c.light_tree_s, c.media_s, c.light_volumes_s,
                   c.embree_s, c.upload_s, scene->triangles.size(), c.triangle_bytes / 1e6, c.bvh_bytes / 1e6,
                   scene->lights.size(), c.light_bytes / 1e6, scene->light_nodes.size(), c.light_tree_bytes / 1e6,
                   c.grid_bytes / 1e6);
    }
    // Warm-up: kernels compiled and cached before anything is timed.
    render(device, scene, "pt", 1, 99, tolerance, full);
    if (!light_samplers) render(device, scene, "rc", 1, 99, tolerance, full);
    Run ref;
    std::string reference = "pt max_depth 1, " + std::to_string(reference_spp) + " spp";
    const std::string base = scene_path.substr(scene_path.find_last_of('/') + 1);
    const std::string mitsuba = std::string(VRC_SOURCE_DIR) + "/tests/data/" + base.substr(0, base.size() - 5) + ".exr";
    double var_ref = 0;  // the reference's own relMSE, subtracted from the measured ones
    std::vector<float> half_a, half_b;
    if (full && width <= 0 && std::ifstream(mitsuba).good()) {
      int w = 0, h = 0;
      read_exr(mitsuba, w, h, ref.image);
      reference = "Mitsuba 3 " + mitsuba;
    } else {
      Run a = render(device, scene, "pt", reference_spp / 2, 12345, tolerance, full);
      Run b = render(device, scene, "pt", reference_spp / 2, 54321, tolerance, full);
      ref.image.resize(a.image.size());
      for (size_t i = 0; i < a.image.size(); ++i) ref.image[i] = 0.5f * (a.image[i] + b.image[i]);
      var_ref = rel_mse(a.image, b.image) / 4.0;
      half_a = a.image;
      half_b = b.image;
      reference = std::string(full ? "pt " : "pt max_depth 1, ") + std::to_string(reference_spp) + " spp (noise " +
                  std::to_string(var_ref) + " subtracted)";
    }
    // --downsample F: every image is box-filtered by F x F before it is compared (the issue's
    // protocol: 512^2 renders compared at 128^2).
    const int W = s.camera.width, H = s.camera.height;
    auto box_by = [&](const std::vector<float>& img, int f) {
      if (f <= 1) return img;
      const int w = W / f, h = H / f;
      std::vector<float> out(3 * size_t(w) * h, 0.0f);
      for (int y = 0; y < h * f; ++y)
        for (int x = 0; x < w * f; ++x)
          for (int c = 0; c < 3; ++c)
            out[3 * (size_t(y / f) * w + x / f) + c] += img[3 * (size_t(y) * W + x) + c] / float(f * f);
      return out;
    };
    auto box = [&](const std::vector<float>& img) { return box_by(img, downsample); };
    // The reference's own noise, measured on the filtered halves.
    if (downsample > 1 && !half_a.empty()) var_ref = rel_mse(box(half_a), box(half_b)) / 4.0;
    const std::vector<float> ref_box = box(ref.image);
    auto error = [&](const std::vector<float>& image) { return std::max(rel_mse(box(image), ref_box) - var_ref, 1e-12); };
    // log-log interpolation between two points of pt's error against time
    auto at_error = [](double t0, double e0, double t1, double e1, double e) {
      return std::exp(std::log(t0) + (std::log(e) - std::log(e0)) * (std::log(t1) - std::log(t0)) / (std::log(e1) - std::log(e0)));
    };
    if (light_samplers) {
      // pt against itself: the hierarchy (the pt_options' light_sampler overridden) against power.
      auto pt_with = [&](int sampler, int spp, int seed = 7) {
        pt_options.emplace_back("light_sampler", sampler);
        Run r = render(device, scene, "pt", spp, seed, tolerance, full);
        pt_options.pop_back();
        return r;
      };
      if (repeat > 0) {
        // Alternating, the order swapped every round, so a change in the machine's load falls on both.
        std::vector<double> t[2], e[2];
        for (int k = 0; k < repeat; ++k)
          for (int j = 0; j < 2; ++j) {
            const int sampler = (k + j) % 2;
            const Run r = pt_with(sampler, pt_spp, 7 + k);
            t[sampler].push_back(r.seconds);
            e[sampler].push_back(error(r.image));
            std::fprintf(stderr, "pt, %s: %d spp, seed %d: %.3f s, relMSE %.4g\n", sampler ? "hierarchy" : "power",
                         pt_spp, 7 + k, r.seconds, e[sampler].back());
          }
        auto median = [](std::vector<double> v) {
          std::sort(v.begin(), v.end());
          return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
        };
        auto mean = [](const std::vector<double>& v) {
          double m = 0;
          for (double x : v) m += x / double(v.size());
          return m;
        };
        const double tt = median(t[1]), tp = median(t[0]), et = mean(e[1]), ep = mean(e[0]);
        std::fprintf(stderr, "reference: %s\n", reference.c_str());
        std::printf("{\"scene\": \"%s\", \"mode\": \"light samplers repeated, %s\", \"width\": %d, \"spp\": %d, "
                    "\"repeat\": %d, \"reference_relmse\": %.4g, \"tree_seconds_median\": %.4f, \"power_seconds_median\": %.4f, "
                    "\"tree_relmse\": %.4g, \"power_relmse\": %.4g, \"time_ratio_power_over_tree\": %.3f, "
                    "\"speedup_tree_over_power\": %.3f}\n",
                    scene_path.c_str(), full ? "full" : "max_depth 1", s.camera.width, pt_spp, repeat, var_ref, tt, tp, et,
                    ep, tp / tt, tp * ep / (tt * et));
        return 0;
      }
      const Run tree = pt_with(1, pt_spp);
      const double e_tree = error(tree.image);
      std::fprintf(stderr, "reference: %s\npt, hierarchy: %d spp: %.3f s, relMSE %.3g\n", reference.c_str(), pt_spp,
                   tree.seconds, e_tree);
      double t_prev = 0, e_prev = 0, t_power = -1, mean_tree = 0, mean_ref = 0;
      int reached = 0;
      for (int spp = 1; spp <= reference_spp / 4; spp *= 2) {
        const Run power = pt_with(0, spp);
        const double e = error(power.image);
        std::fprintf(stderr, "pt, power: %5d spp: %.3f s, relMSE %.3g\n", spp, power.seconds, e);
        if (e <= e_tree) {
          t_power = spp == 1 ? power.seconds : at_error(t_prev, e_prev, power.seconds, e, e_tree);
          reached = spp;
          break;
        }
        t_prev = power.seconds;
        e_prev = e;
      }
      const bool extrapolated = t_power < 0;
      if (extrapolated) t_power = t_prev * e_prev / e_tree;
      for (size_t i = 0; i < tree.image.size(); ++i) {
        mean_tree += tree.image[i];
        mean_ref += ref.image[i];
      }
      std::printf("{\"scene\": \"%s\", \"mode\": \"light samplers, %s\", \"width\": %d, \"device\": \"%s\", "
                  "\"tree_spp\": %d, \"tree_seconds\": %.4f, \"tree_relmse\": %.4g, \"power_seconds_at_tree_relmse\": %.4f, "
                  "\"power_spp_reached\": %d, \"power_extrapolated\": %s, \"speedup_tree_over_power\": %.2f, "
                  "\"tree_mean_over_ref\": %.4f}\n",
                  scene_path.c_str(), full ? "full" : "max_depth 1", s.camera.width, device->name().c_str(), pt_spp,
                  tree.seconds, e_tree, t_power, reached, extrapolated ? "true" : "false", t_power / tree.seconds,
                  mean_ref > 0 ? mean_tree / mean_ref : 0.0);
      return 0;
    }
    Run rc = render(device, scene, "rc", rc_spp, 1, tolerance, full);
    double e_rc = error(rc.image);
    // The second column: every image box-filtered by box_also (its own reference noise).
    const double var_ref_box = box_also > 1 && !half_a.empty() ? rel_mse(box_by(half_a, box_also), box_by(half_b, box_also)) / 4.0 : 0.0;
    const std::vector<float> ref_box_also = box_also > 1 ? box_by(ref.image, box_also) : std::vector<float>();
    auto error_box = [&](const std::vector<float>& image) {
      return std::max(rel_mse(box_by(image, box_also), ref_box_also) - var_ref_box, 1e-12);
    };
    const double e_rc_box = box_also > 1 ? error_box(rc.image) : 0.0;
    // rc's error split: the seed-to-seed part is noise, the rest bias.
    double rc_noise = -1, pm_seconds = -1, pm_relmse = -1, rc_mean = 0, ref_mean = 0, pm_mean = 0;
    for (size_t i = 0; i < rc.image.size(); ++i) {
      rc_mean += rc.image[i];
      ref_mean += ref.image[i];
    }
    if (full) {
      Run rc2 = render(device, scene, "rc", rc_spp, 2, tolerance, full);
      rc_noise = rel_mse(box(rc.image), box(rc2.image)) / 2.0;
      Run pm = render(device, scene, "pm", 0, 1, tolerance, full);
      if (pm_equal_time) {
        // pm at rc's time: the photon count scaled by the time ratio (photon tracing dominates a
        // pm render of a large scene; the result reports the time it took).
        const double photons = std::clamp(double(1 << 18) * rc.seconds / pm.seconds, 1024.0, double(1 << 28));
        const std::vector<std::pair<std::string, double>> scaled = {{"photons", photons}};
        std::fprintf(stderr, "pm at defaults: %.3f s, relMSE %.3g; again with %.0f photons for rc's %.3f s\n",
                     pm.seconds, error(pm.image), photons, rc.seconds);
        pm = render(device, scene, "pm", 0, 1, tolerance, full, &scaled);
      }
      pm_seconds = pm.seconds;
      pm_relmse = error(pm.image);
      for (float v : pm.image) pm_mean += v;
      if (!save_dir.empty()) write_exr(save_dir + "/pm.exr", W / downsample, H / downsample, box(pm.image));
    }
    // Signed error image: image - reference (EXR holds negative values).
    auto difference = [&](const std::vector<float>& img) {
      std::vector<float> d = box(img);
      for (size_t i = 0; i < d.size(); ++i) d[i] -= ref_box[i];
      return d;
    };
    if (!save_dir.empty()) write_exr(save_dir + "/rc_minus_ref.exr", W / downsample, H / downsample, difference(rc.image));
    if (!save_dir.empty()) {
      write_exr(save_dir + "/rc.exr", W / downsample, H / downsample, box(rc.image));
      write_exr(save_dir + "/reference.exr", W / downsample, H / downsample, ref_box);
    }
    std::fprintf(stderr, "reference: %s\n", reference.c_str());
    std::fprintf(stderr, "rc: %d spp, tolerance %g: %.3f s, relMSE %.3g\n", rc_spp, tolerance, rc.seconds, e_rc);
    double t_prev = 0, e_prev = 0, t_pt = -1, t_box = -1, tb_prev = 0, eb_prev = 0, closest = 1e30;
    int spp_reached = 0;
    for (int spp = 1; spp <= reference_spp / 4; spp *= 2) {
      Run pt = render(device, scene, "pt", spp, 7, tolerance, full);
      double e = error(pt.image);
      std::fprintf(stderr, "pt: %5d spp: %.3f s, relMSE %.3g\n", spp, pt.seconds, e);
      // pt - ref at rc's time: the pt image whose time is closest to rc's.
      if (!save_dir.empty() && std::fabs(std::log(pt.seconds / rc.seconds)) < closest) {
        closest = std::fabs(std::log(pt.seconds / rc.seconds));
        write_exr(save_dir + "/pt_equal_time.exr", W / downsample, H / downsample, box(pt.image));
        write_exr(save_dir + "/pt_minus_ref.exr", W / downsample, H / downsample, difference(pt.image));
      }
      if (box_also > 1 && t_box < 0) {
        const double eb = error_box(pt.image);
        if (eb <= e_rc_box) t_box = spp == 1 ? pt.seconds : at_error(tb_prev, eb_prev, pt.seconds, eb, e_rc_box);
        tb_prev = pt.seconds;
        eb_prev = eb;
      }
      if (e <= e_rc) {
        if (!save_dir.empty()) write_exr(save_dir + "/pt.exr", W / downsample, H / downsample, box(pt.image));
        // log-log interpolation between the last two points
        t_pt = spp == 1 ? pt.seconds : at_error(t_prev, e_prev, pt.seconds, e, e_rc);
        spp_reached = spp;
        if (box_also <= 1 || t_box >= 0) break;
      }
      t_prev = pt.seconds;
      e_prev = e;
    }
    // Not reached below a quarter of the reference's samples: extrapolated from the last point, with
    // relMSE proportional to 1 / time (pt is unbiased).
    const bool extrapolated = t_pt < 0;
    if (extrapolated) t_pt = t_prev * e_prev / e_rc;
    if (box_also > 1 && t_box < 0) t_box = tb_prev * eb_prev / e_rc_box;
    std::printf(
        "{\"scene\": \"%s\", \"mode\": \"%s\", \"downsample\": %d, \"width\": %d, \"device\": \"%s\", \"rc_seconds\": %.4f, \"rc_relmse\": %.4g, \"pt_seconds_at_rc_relmse\": "
        "%.4f, \"pt_spp_reached\": %d, \"pt_extrapolated\": %s, \"speedup_rc_over_pt\": %.2f, \"box\": %d, "
        "\"speedup_box\": %.2f, \"rc_noise\": %.4g, \"rc_bias2\": %.4g, \"rc_mean_over_ref\": %.4f, \"pm_seconds\": %.4f, "
        "\"pm_relmse\": %.4g, \"pm_mean_over_ref\": %.4f, \"rc_stats\": %s}\n",
        scene_path.c_str(), full ? "full" : "single scattering from lights", downsample, s.camera.width, device->name().c_str(), rc.seconds, e_rc, t_pt, spp_reached, extrapolated ? "true" : "false", t_pt / rc.seconds,
        box_also, box_also > 1 ? t_box / rc.seconds : 0.0, rc_noise, rc_noise >= 0 ? std::max(e_rc - rc_noise, 0.0) : -1.0,
        ref_mean > 0 ? rc_mean / ref_mean : 0.0, pm_seconds, pm_relmse, ref_mean > 0 ? pm_mean / ref_mean : 0.0,
        rc.stats.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vrc-bench-rc-vs-pt: %s\n", e.what());
    return 1;
  }
  return 0;
}
