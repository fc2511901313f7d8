#include "render/renderer.h"

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <nlohmann/json.hpp>
#include "core/error.h"
#include "core/quote.h"
#include "device/device.h"
#include "render/adaptive_sampling.h"
#include "render/cache_error.h"
#include "render/integrators.h"
#include "render/memory_budget.h"
#include "render/options.h"
#include "render/pass_kernel_bias.h"
#include "render/progressive.h"
#include "scene/device_scene.h"

namespace vrc {

// The first batch of held-out pixels of a progressive rc render's cache check (pass 1).
constexpr int kProgressiveCacheCheckPixels = 64;

Renderer::Renderer(std::shared_ptr<Device> device, const std::string& integrator)
    : device_(std::move(device)), integrator_name_(integrator) {
  require(device_ != nullptr, "renderer needs a device");
  // The integrator from the registry (render/integrators.h); its options, their types, defaults and
  // ranges from its table (render/options.h).
  const IntegratorEntry& entry = integrator_entry(integrator);
  if (entry.create)
    integrator_ = entry.create(*device_);
  else  // "auto" (render_auto): its candidates are made here, as an integrator is, their kernels' build not render time
    for (const char* name : {"pt", "pm", "rc"}) candidates_[name] = std::make_unique<Renderer>(device_, name);
  plans_components_ = entry.plans_components;
  for (const OptionSpec& s : *entry.options) options_[s.name] = {&s, s.default_value};
}

Renderer::Option& Renderer::option(const std::string& name) {
  return const_cast<Option&>(static_cast<const Renderer*>(this)->option(name));
}

const Renderer::Option& Renderer::option(const std::string& name) const {
  auto it = options_.find(name);
  require(it != options_.end(), "unknown renderer option " + squote(name) + " for integrator '" + integrator_name_ + "'");
  return it->second;
}

OptionMap Renderer::values() const {
  OptionMap values;
  for (const auto& [name, o] : options_) values[name] = o.value;
  return values;
}

void Renderer::set_int(const std::string& name, int value) {
  Option& o = option(name);
  require(o.is_int(), "renderer option '" + name + "' is a float: use vrcSetRenderer1f");
  const double lo = o.spec->min, hi = o.spec->max;
  require(value >= lo && value <= hi,
          "renderer option '" + name + "' = " + std::to_string(value) + " is out of range " + range_text(*o.spec));
  o.value = value;
}

void Renderer::set_float(const std::string& name, float value) {
  Option& o = option(name);
  require(!o.is_int(), "renderer option '" + name + "' is an integer: use vrcSetRenderer1i");
  const double lo = o.spec->min, hi = o.spec->max;
  require(lo <= hi, "renderer option '" + name + "' is not settable");
  // The range in float: a bound that float does not hold exactly (1e30) still takes the value
  // vrcGetRenderer1f gives for it.
  if (!(std::isfinite(value) && value >= float(lo) && value <= float(hi))) {
    char shown[32];
    std::snprintf(shown, sizeof shown, "%g", double(value));  // %f printed 1e-7 as 0.000000
    fail(VRC_ERROR_INVALID_ARGUMENT,
         "renderer option '" + name + "' = " + shown + " is out of range " + range_text(*o.spec));
  }
  o.value = value;
}

bool Renderer::is_int_option(const std::string& name) const { return option(name).is_int(); }

int Renderer::get_int(const std::string& name) const {
  auto it = options_.find(name);
  require(it != options_.end() && it->second.is_int(), "unknown integer renderer option " + squote(name));
  return int(it->second.value);
}

float Renderer::get_float(const std::string& name) const {
  auto it = options_.find(name);
  require(it != options_.end() && !it->second.is_int(), "unknown float renderer option " + squote(name));
  return float(it->second.value);
}

void Renderer::set_scene(std::shared_ptr<const DeviceScene> scene) {
  require(scene != nullptr, "renderer needs a committed scene");
  require(&scene->device() == device_.get(), "the scene was committed on another device", VRC_ERROR_INVALID_OPERATION);
  scene_ = std::move(scene);
  planned_ = PlannedScene();  // made again for this scene at the next render or plan query
}

void Renderer::set_force(const std::string& effect, Force force) {
  int light = -1;
  require(parse_effect_name(effect, light),
          "unknown effect '" + effect + "' (ss_lights, ss_surfaces, ms, surface_cache or light:N)");
  require(plans_components_ || light >= 0,
          "effect '" + effect + "' cannot be forced for integrator '" + integrator_name_ + "' (only light:N)");
  if (force == Force::Auto)
    forces_.erase(effect);
  else
    forces_[effect] = force;
}

const PlannedScene& Renderer::planned(const OptionMap& values) {
  nlohmann::json key;
  key["scene"] = reinterpret_cast<uintptr_t>(scene_.get());
  for (const auto& [name, v] : values) key["options"][name] = v;
  for (const auto& [name, f] : forces_) key["forces"][name] = int(f);
  std::string k = key.dump();
  if (k != plan_key_ || !planned_.scene) {
    PlannedScene p = make_plan(device_, scene_, integrator_name_, values, forces_);
    planned_ = std::move(p);
    plan_key_ = std::move(k);
  }
  return planned_;
}

const Plan& Renderer::plan() {
  require(scene_ != nullptr, "no scene set on the renderer (vrcSetRendererScene)", VRC_ERROR_INVALID_OPERATION);
  if (!integrator_) return plan_auto();
  return planned(values()).plan;
}

void Renderer::run_pass(const PlannedScene& planned_scene, const OptionMap& run, const ProgressFn& progress,
                        std::vector<float>& rgb, RenderStats& stats) {
  integrator_->render(*planned_scene.scene, run, progress, rgb, stats);
  require_finite_render(integrator_name_, rgb, scene_->info().width, stats);
}

namespace {

// An rc pass's records made: all its caches' records less those it reused.
double records_made(const RenderStats& pass) {
  double records = 0, reused = 0;
  for (const auto& [key, value] : pass.extra) {
    if (key.rfind("cache.records.", 0) == 0) records += value;
    if (key == "cache.reused_records") reused = value;
  }
  return records - std::max(reused, 0.0);
}

// Each pass's time, camera spp, photons (pm) and records made (rc), for the stats.
struct PassLog {
  std::vector<double> times, spp, photons, records, checked, check_s;  // checked: rc's pixels
  std::vector<double> pixel_share;  // pt with adaptive sampling: the share of the pixels each pass rendered
};

// The progressive render's stats: the passes, the estimate and its parts, why it stopped, the log.
void write_pass_log(nlohmann::json& progressive, const PassAccumulator& passes, double noise, const PassBias& shared,
                    const std::string& reason, const PassLog& log, bool pm, bool rc) {
  auto number_or_null = [](double v, bool known) { return known ? nlohmann::json(v) : nlohmann::json(nullptr); };
  const double estimate = PassSchedule::error_estimate(noise, shared.value());
  progressive["passes"] = log.times.size();  // rc: its records pass too
  progressive["error_estimate"] = number_or_null(estimate, estimate >= 0);       // noise + bias
  progressive["noise_estimate"] = number_or_null(noise, noise >= 0);  // the passes' spread (pm: pooled with its halves)
  progressive["bias_estimate"] = number_or_null(shared.value(), shared.known());  // null: the integrator has none
  if (shared.has_stderr()) progressive["bias_estimate_stderr"] = shared.standard_error();
  progressive["stop_reason"] = reason;
  double spp_total = 0;
  for (double s : log.spp) spp_total += s;
  progressive["spp_total"] = spp_total;
  progressive["pass_spp"] = log.spp;
  progressive["pass_time_s"] = log.times;
  if (pm) {
    progressive["photons_total"] = passes.weight();
    progressive["pass_photons"] = log.photons;
  }
  if (rc) {
    progressive["pass_records_made"] = log.records;
    progressive["pass_cache_check_pixels"] = log.checked;
    progressive["pass_cache_check_s"] = log.check_s;
  }
  if (!log.pixel_share.empty()) progressive["pass_pixel_share"] = log.pixel_share;
}

// pm: its kernel bias pooled over the passes so far (render/pass_kernel_bias.h) from a pass's
// images, in place of the passes' own estimates in `shared`; its slope and multiple in the stats.
PassKernelBias::Estimate pool_kernel_bias(PassKernelBias& pooled, RenderStats& pass, double weight,
                                          const std::vector<float>& mean, PassBias& shared, nlohmann::json& progressive) {
  // A pass without the images (none expected) adds nothing: the estimate is the passes' before it.
  pooled.add(weight, pass.images["pm.bias.outer_step"], pass.images["pm.bias.inner_step"],
             pass.images["pm.bias.outer_step_product"]);
  const PassKernelBias::Estimate e = pooled.estimate(mean);
  if (e.bias < 0) return e;  // none pooled yet: the passes' own estimates stay
  shared.set_pooled(e.bias, e.stderr_);
  progressive["pm_bias_rho"] = e.rho;
  progressive["pm_bias_rho_stderr"] = e.rho_stderr;
  progressive["pm_bias_multiple"] = e.multiple;
  return e;
}

}  // namespace

ProgressFn Renderer::pass_progress_fn(int k, int size, double done_weight, double pass_start, double noise,
                                      double bias, double predicted_pass, const PassSchedule& schedule,
                                      double& shown) const {
  // Progress over the whole render: the share of the time limit, or of the samples the estimate
  // says the target needs (the least passes' worth before there is an estimate).
  const double room = schedule.target_error - std::max(bias, 0.0);
  const double needed = noise > 0 && room > 0 ? done_weight * noise / room : double(schedule.min_passes()) * size;
  return [this, &schedule, &shown, k, done_weight, pass_start, predicted_pass, needed, size](double p) {
    if (pass_progress_ && !pass_progress_(k, p)) return false;
    if (!progress_) return true;
    const double overall = schedule.time_limit > 0 ? (pass_start + p * predicted_pass) / schedule.time_limit
                                                   : (done_weight + p * size) / std::max(needed, done_weight + size);
    shown = std::max(shown, std::min(1.0, overall));  // the progress never goes back
    return progress_(shown);
  };
}

void Renderer::render_passes(const PlannedScene& planned_scene, const OptionMap& run,
                             std::chrono::steady_clock::time_point start, std::vector<float>& rgb, RenderStats& stats,
                             nlohmann::json& progressive) {
  const double before_passes = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  auto elapsed = [&start] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  const bool rc = integrator_name_ == "rc", pm = integrator_name_ == "pm";
  const char* size_option = pm ? "photons" : "spp";  // what a pass's size is
  // pt: adaptive sampling (render/adaptive_sampling.h) picks the pixels of each pass.
  const bool adaptive = run.count("adaptive") && run.at("adaptive") != 0;
  AdaptiveSampling sampler;
  PassSchedule schedule;
  schedule.target_error = run.at("target_error");
  schedule.time_limit = run.at("time_limit");
  schedule.base_size = int(run.at(size_option));
  schedule.max_size = int(option(size_option).spec->max);
  // pt's and rc's refining passes cost in proportion to their spp (plus a per-pass part) and grow;
  // pm's stay at the photons option but the last, which may shrink to fit the limit. A pass with
  // fewer photons has larger radii (pm_k photons at the map's mean density: r ~ photons^(-1/3) in
  // a medium), so more kernel bias: no pass is below a quarter of the option's photons (r at most
  // 1.6 x), and only the last one differs (smaller to fit the limit, or larger to use its end).
  schedule.grows = !pm;
  schedule.min_size = pm ? std::max(1, schedule.base_size / 4) : 1;
  schedule.records_pass = rc;
  schedule.bias_margin = rc;
  OptionMap pass_run = run;
  // rc: the first pass makes the records, every later pass reuses them (new camera, direct-light
  // and surface-term samples with its own seed): the records' error is common to all the passes,
  // so it is not in their spread but in rc's bias_estimate. Released however the passes end.
  struct Hold {
    Integrator& integrator;
    explicit Hold(Integrator& i) : integrator(i) { integrator.hold_records(true); }
    ~Hold() { integrator.hold_records(false); }
  } hold(*integrator_);
  const double surface_spp = run.count("surface_spp") ? run.at("surface_spp") : 0.0;
  const uint32_t seed = uint32_t(int32_t(run.at("seed")));
  passes_so_far_ = PassesSoFar();
  PassAccumulator passes;
  std::vector<float> records_image;  // rc's pass 0 (see below)
  auto image = [&] { return passes.passes() > 0 ? passes.mean() : records_image; };
  std::vector<PassRecord> done;
  PassLog log;
  double noise = -1.0, shown = 0.0;
  PassBias shared;  // the integrators' bias_estimate, photon- or sample-weighted (rc: its pooled check)
  // rc: its cache check over the passes; the first batch 64 pixels or the caller's count.
  PassCacheCheck check(rc ? size_t(std::max(run.at("cache_check_pixels"), double(kProgressiveCacheCheckPixels))) : 0,
                       size_t(scene_->info().width) * size_t(scene_->info().height));
  PassOwnNoise own_noise;  // pm: each pass's noise from its halves, beside the passes' spread
  double spread = -1.0;
  PassKernelBias kernel_bias;  // pm's steps, pooled over the passes (render/pass_kernel_bias.h)
  PassKernelBias::Estimate pm_bias;
  std::string reason;
  auto bias = [&] { return shared.value(); };
  int size = schedule.first_size();
  while (size > 0) {
    const int k = int(done.size());
    pass_run[size_option] = size;
    // rc's refining passes reuse pass 0's records, so the cache's error is common to all of them:
    // each refining pass checks the last pass's new pixels again and new ones (PassCacheCheck),
    // pooled. Pass 1's batch is 64 (or the caller's count; 64 pixels x 4 points a side cost
    // 13-45 % of a 32 px render, less at larger sizes: the check's cost is per point, the
    // records' grows with the image); later batches as many as the pooled estimate's precision
    // asks (CheckSizing). Pass 0 checks none: its error is not the image's (below).
    if (rc) {
      const PassCacheCheck::Batch batch = check.next_batch();
      pass_run["cache_check_pixels"] = double(std::min(batch.pixels, size_t(1 << 24)));
      pass_run["cache_check_skip"] = double(batch.skip % size_t(1 << 24));
    }
    if (rc && surface_spp > 0)  // a set surface-term count scales with the pass as its default (16 x spp) does
      pass_run["surface_spp"] = std::max(1.0, std::round(surface_spp * size / double(schedule.base_size)));
    pass_run["seed"] = double(int32_t(seed + uint32_t(k)));  // wraps as the kernels' uint seed does
    const double pass_start = elapsed();
    const ProgressFn pass_progress = progress_ || pass_progress_
                                         ? pass_progress_fn(k, size, passes.weight(), pass_start, noise, bias(),
                                                            schedule.predict(done, size), schedule, shown)
                                         : ProgressFn();
    std::vector<float> pass_rgb;
    RenderStats pass_stats;
    // Adaptive sampling: this pass's pixels; empty: every pixel.
    std::vector<int> active = adaptive ? sampler.pixels(passes, scene_->info().width, size) : std::vector<int>();
    if (!active.empty() && !integrator_->set_active_pixels(active)) active.clear();
    passes_so_far_.early_noise = -1.0;
    if (pm) integrator_->early_noise = [this](double n) { passes_so_far_.early_noise = n; };
    run_pass(planned_scene, pass_run, pass_progress, pass_rgb, pass_stats);
    integrator_->early_noise = nullptr;
    // rc's pass 0 is not in the image the passes average: its camera points are where its records
    // were made, so its lookups sit on records while a refining pass's fall between them, and its
    // error is not theirs (the interpolation between records that the check measures). Averaged
    // in, that difference reads as neither noise nor bias: on spot_sphere at 4 passes the spread
    // came out at half of the image's noise. Its image is the render only when no refining pass fits.
    if (rc && k == 0)
      records_image = pass_rgb;
    else
      passes.add(pass_rgb, size, &active);
    PassRecord record;
    record.size = size;
    if (adaptive) record.share = sampler.add_pass(integrator_->pixel_cost(), size, active, passes.pixels());
    if (adaptive) log.pixel_share.push_back(active.empty() ? 1.0 : double(active.size()) / double(passes.pixels()));
    record.time_s = elapsed() - pass_start;
    const auto extra = [&pass_stats](const char* key) {
      auto it = pass_stats.extra.find(key);
      return it == pass_stats.extra.end() ? -1.0 : it->second;
    };
    const double pass_noise = extra("pm.noise_estimate");  // read before the stats move on
    if (pm && extra("time.photons") >= 0) record.fixed_s = std::max(record.time_s - extra("time.photons"), 0.0);
    // rc: its records' waves. Pass 0's are what the refining passes do not repeat; a refining
    // pass's (records where its new camera points fall outside every record) its fixed part until
    // passes of two sizes give the cost's split (PassSchedule::predict).
    const double records_s = std::max(extra("time.kernels"), 0.0) + std::max(extra("time.insert"), 0.0);
    if (rc) {
      // The check's time is planned apart from the pass's (its size is not the pass's).
      const double pass_check_s = std::max(extra("time.cache_check"), 0.0);
      record.time_s = std::max(record.time_s - pass_check_s, 0.0);
      record.records_s = std::min(records_s, record.time_s);
      log.checked.push_back(double(check.add_pass(pass_stats.images, pass_stats.extra, pass_rgb.size() / 3, pass_check_s)));
      log.check_s.push_back(pass_check_s);
    }
    done.push_back(record);
    log.times.push_back(record.time_s);
    log.spp.push_back(pm ? run.at("spp") : double(size));
    if (pm) log.photons.push_back(size);
    if (rc) log.records.push_back(records_made(pass_stats));
    spread = passes.rel_mse_estimate();
    double halves = -1.0;
    if (pm) {
      auto v = pass_stats.images.find("pm.noise_variance");
      own_noise.add(size, v == pass_stats.images.end() ? nullptr : &v->second);
      halves = own_noise.of_mean(passes.mean());
    }
    noise = pm && spread >= 0 ? PassOwnNoise::pooled(spread, halves, passes.passes()) : spread;
    if (rc) {
      const PooledCacheCheck::Estimate& e = check.estimate(image());
      shared.set_pooled(e.estimate, e.stderr_);
    } else {
      shared.add(size, extra("bias_estimate"), extra("bias_estimate_stderr"));
      if (pm) pm_bias = pool_kernel_bias(kernel_bias, pass_stats, size, passes.mean(), shared, progressive);
    }
    stats.samples += pass_stats.samples;
    stats.invalid_samples += pass_stats.invalid_samples;
    stats.extra = std::move(pass_stats.extra);    // the last pass's details (its records, its times)
    stats.images = std::move(pass_stats.images);
    const double reported = PassSchedule::error_estimate(noise, bias());
    passes_so_far_ = {passes.weight(), record.time_s, double(size) * record.share, noise, bias(),
                      shared.has_stderr() ? shared.standard_error() : 0.0, pass_noise, -1.0};
    if (pass_fn_ && !pass_fn_(k, reported, image(), scene_->info().width, scene_->info().height))
      fail(VRC_ERROR_CANCELLED, "render cancelled by the pass function");
    // rc: the next pass's check, and the time it takes out of the limit before the pass is sized;
    // pm: its pooled bias settles over the passes.
    const double next_check_s =
        rc ? check.plan_next(k == 0, PassSchedule::error_estimate(std::max(noise, 0.0), bias()), elapsed(),
                             schedule.predict(done, record.size))
           : 0.0;
    size = schedule.next_size(done, elapsed() + next_check_s, passes.weight(), noise, bias(), reason,
                              rc ? check.error().stderr_ : pm ? pm_bias.stderr_ : 0.0);
  }
  rgb = image();
  progressive["elapsed_s"] = elapsed();  // what the time limit bounds: the planner's time too
  stats.time_s = elapsed() - before_passes;
  stats.samples_per_second = stats.time_s > 0 ? double(stats.samples) / stats.time_s : 0.0;
  write_pass_log(progressive, passes, noise, shared, reason, log, pm, rc);
  if (pm) {  // the two readings of the noise that noise_estimate pools
    progressive["pm_noise_spread"] = spread >= 0 ? nlohmann::json(spread) : nlohmann::json(nullptr);
    const double halves = own_noise.of_mean(passes.mean());
    progressive["pm_noise_halves"] = halves >= 0 ? nlohmann::json(halves) : nlohmann::json(nullptr);
  }
}

void Renderer::render() {
  const auto start = std::chrono::steady_clock::now();  // the time limit counts the planner's time too
  require(scene_ != nullptr, "no scene set on the renderer (vrcSetRendererScene)", VRC_ERROR_INVALID_OPERATION);
  if (!integrator_) return render_auto(start);
  const OptionMap values = this->values();
  check_option_pairs(integrator_name_, values);
  const PlannedScene& planned_scene = planned(values);
  // The integrator renders what the plan kept: its option values and the scene without dropped lights.
  OptionMap run = values;
  planned_scene.plan.rc.apply(run);
  check_memory_budget(*device_, integrator_name_, scene_->info().width, scene_->info().height, run);
  std::vector<float> rgb;
  RenderStats stats;
  if (auto sampler = run.find("light_sampler"); sampler != run.end())
    planned_scene.scene->set_light_sampler(int(sampler->second));
  nlohmann::json progressive;
  if (run.at("target_error") > 0 || run.at("time_limit") > 0) {
    render_passes(planned_scene, run, start, rgb, stats, progressive);
  } else {
    run_pass(planned_scene, run, progress_, rgb, stats);
    progressive["passes"] = 1;
    progressive["error_estimate"] = nullptr;  // one pass has no spread to estimate from
    progressive["stop_reason"] = "single";
  }
  rgb_.swap(rgb);
  width_ = scene_->info().width;
  height_ = scene_->info().height;
  nlohmann::json j;
  j["integrator"] = integrator_name_;
  j["width"] = width_;
  j["height"] = height_;
  j["spp"] = int(values.at("spp"));
  j["seed"] = int(values.at("seed"));
  j["time_s"] = stats.time_s;
  j["samples"] = stats.samples;
  j["samples_per_second"] = stats.samples_per_second;
  j["invalid_samples"] = stats.invalid_samples;
  j["device"] = device_->name();
  j["device_type"] = device_->type();
  j["platform"] = device_->platform();
  for (const auto& [name, o] : options_)
    if (!j.contains(name)) j[name] = o.is_int() ? nlohmann::json(int(o.value)) : nlohmann::json(o.value);
  for (const auto& [key, value] : stats.extra) {
    // "cache.records.ss_lights" -> {"cache": {"records": {"ss_lights": value}}}
    nlohmann::json* node = &j;
    size_t begin = 0, dot;
    while ((dot = key.find('.', begin)) != std::string::npos) {
      node = &(*node)[key.substr(begin, dot - begin)];
      begin = dot + 1;
    }
    (*node)[key.substr(begin)] = value;
  }
  for (const auto& [key, value] : progressive.items()) j[key] = value;
  j["plan"] = nlohmann::json::parse(planned_scene.plan.json());
  images_.swap(stats.images);
  stats_json_ = j.dump();
}


void require_finite_render(const std::string& integrator, const std::vector<float>& rgb, int width,
                           const RenderStats& stats) {
  // Integrators drop a non-finite sample rather than let it poison a pixel; a render with any is
  // refused here (the previous image stays).
  if (stats.invalid_samples > 0)
    fail(VRC_ERROR_INVALID_OPERATION,
         integrator + ": " + std::to_string(stats.invalid_samples) + " of " + std::to_string(stats.samples) +
             " samples were not finite (float32 overflow or NaN); no image was produced");
  for (size_t i = 0; i < rgb.size(); ++i)
    if (!std::isfinite(rgb[i]))
      fail(VRC_ERROR_INVALID_OPERATION, integrator + ": pixel (" + std::to_string(i / 3 % size_t(width)) + ", " +
                                            std::to_string(i / 3 / size_t(width)) +
                                            ") is not finite (float32 overflow or NaN); no image was produced");
}

const std::vector<float>* Renderer::image(const std::string& name) const {
  auto it = images_.find(name);
  return it == images_.end() ? nullptr : &it->second;
}

}  // namespace vrc
