// A renderer: one integrator (by name) over one committed scene, options by name.
#pragma once
#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>
#include <nlohmann/json.hpp>
#include "plan/planner.h"
#include "render/options.h"

namespace vrc {

class Device;
class DeviceScene;
struct PassSchedule;

using ProgressFn = std::function<bool(double)>;  // return false to cancel
// After each pass of a progressive render: the pass's index (from 0), the error estimate (relMSE,
// -1 before there is one) and the image so far (3 floats a pixel, width x height); return false to
// cancel.
using PassFn =
    std::function<bool(int pass, double error_estimate, const std::vector<float>& rgb, int width, int height)>;

struct RenderStats {
  double time_s = 0;
  double samples_per_second = 0;  // camera samples (paths) per second
  long long samples = 0;
  long long invalid_samples = 0;  // non-finite samples dropped (should stay 0; reported, never hidden)
  std::map<std::string, double> extra;                     // "a.b.c" keys become nested JSON objects
  std::map<std::string, std::vector<float>> images;        // auxiliary images (debug views), RGB
};

// Throws VRC_ERROR_INVALID_OPERATION, naming the integrator, when a render dropped non-finite
// samples (stats.invalid_samples) or left a pixel of rgb (width pixels a row) non-finite: no image
// that lost light silently reaches the caller. Renderer::render checks every integrator's result.
void require_finite_render(const std::string& integrator, const std::vector<float>& rgb, int width,
                           const RenderStats& stats);

class Integrator {
 public:
  virtual ~Integrator() = default;
  // Renders `spp` samples per pixel into rgb (3 floats per pixel, row-major, top row first).
  // `options`: every option of the integrator's table (render/options.h), read once into its struct.
  virtual void render(const DeviceScene& scene, const OptionMap& options,
                      const ProgressFn& progress, std::vector<float>& rgb, RenderStats& stats) = 0;
  // On between the passes of one progressive render (Renderer::render_passes): the renders that
  // follow differ only in their seed and size, and the camera does not move, so an integrator may
  // keep what every pass shares (rc: the records its first pass made). Off restores its own rule.
  virtual void hold_records(bool /*on*/) {}
  // Adaptive sampling (render/adaptive_sampling.h): the next render() traces only these pixels
  // (distinct row-major indices; the others' values are then undefined) and forgets the list.
  // False: the integrator renders every pixel whatever the list.
  virtual bool set_active_pixels(std::vector<int> /*pixels*/) { return false; }
  // The last render's work per sample by pixel (pt: random numbers drawn), what adaptive sampling
  // weighs a pixel's samples by; empty: not measured (every sample taken to cost the same).
  virtual std::vector<float> pixel_cost() const { return {}; }
  // pm: called in a render, before its gather ends, with its noise (relMSE) read on a random eighth
  // of its pixels (render/pm_pass_noise.h), so that auto's race can stop a pass it cannot win.
  std::function<void(double noise)> early_noise;
};

class Renderer {
 public:
  // A progressive render's passes so far: their weight (samples per pixel over the image), the last
  // pass's seconds and samples over the image (spp x the share of the pixels it rendered;
  // render/auto_choice.cpp forecasts pt from them).
  struct PassesSoFar {
    double weight = 0, last_seconds = 0, last_samples = 0;
    double noise = -1, bias = -1;  // the estimate's parts after them (-1: none yet)
    double bias_stderr = 0;        // the bias's standard error, where it has one
    double pass_noise = -1;        // pm: the last pass's own noise, from its halves (render/pm_pass_noise.h)
    double early_noise = -1;       // pm: the pass under way's, from an eighth of its pixels (Integrator::early_noise)
  };
  Renderer(std::shared_ptr<Device> device, const std::string& integrator);  // throws on unknown name
  // Options by name (the integrator's table, render/options.h); unknown names, wrong types and
  // out-of-range values throw VRC_ERROR_INVALID_ARGUMENT.
  void set_int(const std::string& name, int value);
  void set_float(const std::string& name, float value);
  int get_int(const std::string& name) const;
  bool is_int_option(const std::string& name) const;  // throws on unknown names
  float get_float(const std::string& name) const;
  void set_scene(std::shared_ptr<const DeviceScene> scene);
  // Overrides the planner's decision for one effect (lib/plan/plan.h: ss_lights, ss_surfaces, ms,
  // surface_cache, light:N; pt: lights only). Throws VRC_ERROR_INVALID_ARGUMENT for other names.
  void set_force(const std::string& effect, Force force);
  // The plan for the current scene and options (made by the planner if they changed since the last).
  const Plan& plan();
  void set_progress(ProgressFn f) { progress_ = std::move(f); }
  void set_pass_function(PassFn f) { pass_fn_ = std::move(f); }
  // One pass at the options set, or with target_error or time_limit set, passes of seeds seed,
  // seed + 1, ... until the error estimate reaches the target or the next pass would end past the
  // limit (render/progressive.h; stats: passes, error_estimate, stop_reason). Throws VRC_ERROR_CANCELLED if the progress function returned false, VRC_ERROR_INVALID_OPERATION
  // if a sample or pixel was not finite (nothing is kept of that render).
  void render();
  int width() const { return width_; }
  int height() const { return height_; }
  const std::vector<float>& framebuffer() const { return rgb_; }
  // An auxiliary image of the last render by name ("records", "heatmap" for rc); null if none.
  const std::vector<float>* image(const std::string& name) const;
  const std::string& stats_json() const { return stats_json_; }
  const std::string& integrator_name() const { return integrator_name_; }

 private:
  // An option's current value beside its entry in the integrator's table (type, default, range).
  struct Option {
    const OptionSpec* spec;
    double value;
    bool is_int() const { return spec->type == OptionType::Int; }
  };
  Option& option(const std::string& name);  // throws VRC_ERROR_INVALID_ARGUMENT for an unknown name
  const Option& option(const std::string& name) const;
  OptionMap values() const;  // every option's current value

  std::shared_ptr<Device> device_;
  std::string integrator_name_;
  bool plans_components_ = false;  // the registry's IntegratorEntry::plans_components
  std::unique_ptr<Integrator> integrator_;
  std::map<std::string, Option> options_;
  std::shared_ptr<const DeviceScene> scene_;
  ProgressFn progress_;
  PassFn pass_fn_;
  std::vector<float> rgb_;
  int width_ = 0, height_ = 0;
  std::string stats_json_ = "{}";
  std::map<std::string, std::vector<float>> images_;
  std::map<std::string, Force> forces_;
  PlannedScene planned_;
  std::string plan_key_;  // the scene, options and forces planned_ was made for
  const PlannedScene& planned(const OptionMap& values);
  // One run of the integrator (checked finite) at `run`'s options.
  void run_pass(const PlannedScene& planned_scene, const OptionMap& run, const ProgressFn& progress,
                std::vector<float>& rgb, RenderStats& stats);
  // Passes until the target or the limit (run's target_error, time_limit, counted from `start`, the
  // render's start); their mean into rgb.
  void render_passes(const PlannedScene& planned_scene, const OptionMap& run,
                     std::chrono::steady_clock::time_point start, std::vector<float>& rgb, RenderStats& stats,
                     nlohmann::json& progressive);
  // The progress function of pass k (of `size`), after passes of `done_weight` and with the
  // estimate so far: over the whole render, never going back (`shown`: the last shown).
  ProgressFn pass_progress_fn(int k, int size, double done_weight, double pass_start, double noise, double bias,
                              double predicted_pass, const PassSchedule& schedule, double& shown) const;

  // "auto" (no integrator of its own; render/auto_choice.{h,cpp}): the renderers of the integrators
  // it runs, made at first use with the options both share.
  std::map<std::string, std::unique_ptr<Renderer>> candidates_;
  // What auto watches of a candidate's progressive render: the passes so far (set before each call
  // of the pass function) and each pass's own progress (false cancels).
  PassesSoFar passes_so_far_;
  std::function<bool(int pass, double progress)> pass_progress_;
  Plan auto_plan_;  // rc's plan under the integrator row (the prediction)
  Renderer& candidate(const std::string& name);
  void render_auto(std::chrono::steady_clock::time_point start);
  const Plan& plan_auto();
  // The chosen renderer's image, images and stats as this renderer's, with `choice` in the stats.
  void keep_chosen(const std::string& name, const nlohmann::json& choice, double elapsed_s);
  // One challenger's race (render/auto_choice.h): candidate `name` renders to the caller's target
  // or limit, and is cancelled when `loses` says it can no longer beat pt; true when it reached
  // `target` (its image is then the render). `record`: what happened.
  struct RaceState {
    int pass = 0;              // the pass under way, or the one that just ended
    double pass_progress = 0;  // its own progress, 1 when it has ended
    double seconds = 0;        // since the race began
    const PassesSoFar* so_far = nullptr;
  };
  bool race(const std::string& name, double target, const std::function<double()>& left, const ProgressFn& progress,
            const std::function<bool(const RaceState&)>& loses, nlohmann::json& record);
};

}  // namespace vrc
