#include "render/auto_choice.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include "core/error.h"
#include "render/progressive.h"
#include "render/renderer.h"

namespace vrc {

double PtForecast::seconds_to(double target) const {
  if (!(target > 0) || relmse_one_spp <= 0) return 0.0;
  const double spp_needed = relmse_one_spp / target;  // relMSE(W spp) = relMSE(1 spp) / W
  return std::max(0.0, spp_needed - spp_done) * seconds_per_spp;
}

double PtForecast::relmse_after(double seconds) const {
  const double spp = spp_done + std::max(0.0, seconds) / std::max(seconds_per_spp, 1e-12);
  return spp > 0 ? relmse_one_spp / spp : relmse_one_spp;
}

// The first pass's progress from which its time over its progress predicts it (pm_race_seconds).
constexpr double kLeastProgress = 0.5;
// The low ends of pm's noise readings before its second pass (render_auto's pm race).
constexpr double kEarlyNoiseLow = 0.6, kPassNoiseLow = 0.85;

double pm_race_seconds(double target, int done, double done_seconds, double noise, double bias, double pass_seconds,
                       double pass_progress) {
  if (!(target > 0) || bias >= target) return INFINITY;
  const double room = target - std::max(bias, 0.0);
  double needed = PassSchedule::kMinWholePasses;
  if (noise > 0) needed = std::max(needed, std::ceil(double(std::max(done, 1)) * noise / room));
  if (done > 0) {
    const double per_pass = done_seconds / double(done);
    if (needed <= done) return done_seconds;
    const double under_way = pass_progress < 1 ? std::max(pass_seconds, per_pass) : per_pass;
    return done_seconds + under_way + (needed - double(done) - 1) * per_pass;
  }
  // The first pass: its time over its progress (pm's progress follows its stages' usual times),
  // once the photons are mostly traced (before, a stage's share off by a few percent of the pass
  // is multiplied many times: after the surface term, at 5 %, cornell_aniso read 2 x its pass).
  if (pass_progress < kLeastProgress) return 0.0;
  return needed * pass_seconds / pass_progress;
}

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

bool cancelled(const Error& e) { return e.code == VRC_ERROR_CANCELLED; }

// rc's refining passes after its first, as a share of the first's time (progressive.h: they reuse
// its records; fog_point at 1e-3: 3 refining passes after a 2.9 s first, 0.5 s in all).
constexpr double kRefiningShare = 0.3;

// pt's forecast from its first passes, made in pt's pass function once they hold kForecastSpp
// samples per pixel. Fewer miss the rare bright paths: relMSE x spp, which the forecast takes as
// constant, read on cornell_aniso (32 px) 1.25 at 8 spp, 2.34 at 24, 2.4-2.7 from 71 to 2,507 spp
// (an 8-spp forecast said 1,250 spp to 1e-3, pt took 2,507); on spot_sphere 2.76 at 11 spp,
// 3.2-4.0 from 42 on. The forecast passes are pt's own: they cost auto nothing when pt renders, and
// under a second of an rc render's time at 128 px when rc does.
//
// The time a sample costs is the slope of the passes' times over their samples over the image (an
// adaptive pass renders a share of the pixels), fitted by least squares over the passes after the
// two of 1 spp: a small pass's launch does not fill the device (its time over its size was 2.7x
// what the large passes cost, spot_sphere at 32 px), and the difference of the last two passes of
// 20-40 ms alone swung with the machine's timing from 0.22 to 1.4 ms a sample (the large passes:
// 1.0) and the forecast with it from 0.7 to 4.1 s (pt took 3.9).
struct ForecastWatch {
  static constexpr double kForecastSpp = 64;
  static constexpr size_t kFirstFitted = 2;
  bool made = false;
  PtForecast forecast;
  std::vector<double> seconds, samples;  // per pass
  // True at the pass that made the forecast.
  bool update(double estimate, const Renderer::PassesSoFar& so_far) {
    if (made) return false;
    seconds.push_back(so_far.last_seconds);
    samples.push_back(so_far.last_samples);
    if (estimate < 0 || so_far.weight < kForecastSpp) return false;
    forecast.spp_done = so_far.weight;
    forecast.relmse_one_spp = estimate * so_far.weight;
    double n = 0, t = 0, s = 0, all_t = 0, all_s = 0;
    for (size_t k = 0; k < seconds.size(); ++k) {
      all_t += seconds[k];
      all_s += samples[k];
      if (k < kFirstFitted) continue;
      n += 1;
      t += seconds[k];
      s += samples[k];
    }
    const double mean_t = t / std::max(n, 1.0), mean_s = s / std::max(n, 1.0);
    double covariance = 0, variance = 0;
    for (size_t k = kFirstFitted; k < seconds.size(); ++k) {
      covariance += (samples[k] - mean_s) * (seconds[k] - mean_t);
      variance += (samples[k] - mean_s) * (samples[k] - mean_s);
    }
    const double per_sample = all_t / std::max(all_s, 1e-12);
    // The fit's noise (a loaded machine's) is bounded below by a quarter of the plain ratio.
    forecast.seconds_per_spp = variance > 0 ? std::max(covariance / variance, 0.25 * per_sample) : per_sample;
    made = true;
    return true;
  }
};

// pt's time to go: to the target, or with a time limit alone what is left of it.
double pt_seconds_to_go(const PtForecast& f, const AutoOptions& o, double left) {
  return std::min(o.target_error > 0 ? f.seconds_to(o.target_error) : left, left);
}

nlohmann::json forecast_json(const PtForecast& f, double seconds_to_go) {
  return {{"relmse_one_spp", f.relmse_one_spp},
          {"seconds_per_spp", f.seconds_per_spp},
          {"seconds_to_go", seconds_to_go},
          {"relmse_at_end", f.relmse_after(seconds_to_go)}};
}

}  // namespace

Renderer& Renderer::candidate(const std::string& name) {
  std::unique_ptr<Renderer>& r = candidates_.at(name);  // made with the renderer
  // The options auto and the integrator share, at auto's values; the rest at the integrator's defaults.
  for (const auto& [option, o] : options_)
    if (r->options_.count(option)) r->options_[option].value = o.value;
  r->forces_ = forces_;  // lights only: auto plans no components of its own
  if (r->scene_ != scene_) r->set_scene(scene_);
  return *r;
}

const Plan& Renderer::plan_auto() {
  // rc's plan (pt's has only its lights) under the integrator row: with a target or a limit, the
  // prediction the render would start from (pt's forecast passes are rendered for it).
  const AutoOptions o = AutoOptions::from(values());
  Plan plan = candidate("rc").plan();
  Effect row;
  row.name = "integrator";
  row.estimate = NAN;
  if (o.target_error <= 0 && o.time_limit <= 0) {
    row.method = "none chosen";
    row.reason = "auto chooses by the time to a target: set target_error or time_limit";
  } else {
    const auto start = Clock::now();
    Renderer& pt = candidate("pt");
    pt.set_int("spp", 1);
    pt.set_float("target_error", float(o.target_error));
    pt.set_float("time_limit", float(o.time_limit));
    pt.set_progress(nullptr);
    ForecastWatch watch;
    pt.set_pass_function([&](int, double estimate, const std::vector<float>&, int, int) {
      return !watch.update(estimate, pt.passes_so_far_);
    });
    try {
      pt.render();
    } catch (const Error& e) {
      pt.set_pass_function(nullptr);
      if (!cancelled(e)) throw;
    }
    pt.set_pass_function(nullptr);
    const RaceRule rc_rule{o.race_share}, pm_rule{o.pm_race_share, RaceRule::kLeastPmSeconds};
    const double left = o.time_limit > 0 ? o.time_limit - seconds_since(start) : INFINITY;
    const double pt_seconds = watch.made ? pt_seconds_to_go(watch.forecast, o, left) : 0.0;
    const bool pm_races = watch.made && pm_rule.worth_racing(pt_seconds);
    const bool rc_races = watch.made && rc_rule.worth_racing(pt_seconds);
    row.method = pm_races && rc_races ? "pm races, then rc, else pt"
                 : pm_races           ? "pm races, else pt"
                 : rc_races           ? "rc races, else pt"
                                      : "pt";
    row.estimate = pt_seconds;
    char text[256];
    std::snprintf(text, sizeof text,
                  "pt forecast: relMSE %.3g at 1 spp, %.3g s a spp: %.3g s to go; %s", watch.forecast.relmse_one_spp,
                  watch.forecast.seconds_per_spp, pt_seconds,
                  pm_races || rc_races ? "a challenger may take a share of it to reach the target"
                                       : "too short for pm or rc to race");
    row.reason = watch.made ? text : "pt's passes ended before its forecast";
    row.numbers = {{"pt_seconds_to_go", pt_seconds},
                   {"relmse_one_spp", watch.forecast.relmse_one_spp},
                   {"seconds_per_spp", watch.forecast.seconds_per_spp},
                   {"race_budget_s", rc_races ? rc_rule.budget(pt_seconds) : 0.0},
                   {"pm_race_budget_s", pm_races ? pm_rule.budget(pt_seconds) : 0.0}};
  }
  plan.effects.insert(plan.effects.begin(), row);
  auto_plan_ = std::move(plan);
  return auto_plan_;
}

void Renderer::keep_chosen(const std::string& name, const nlohmann::json& choice, double elapsed_s) {
  Renderer& r = *candidates_.at(name);
  rgb_ = r.rgb_;
  width_ = r.width_;
  height_ = r.height_;
  images_ = r.images_;
  nlohmann::json j = nlohmann::json::parse(r.stats_json_);
  j["integrator"] = integrator_name_;
  j["auto"] = choice;
  j["auto"]["chose"] = name;
  // auto's time is all of it: pt's forecast passes, a lost race and the chosen render.
  j["elapsed_s"] = elapsed_s;
  j["time_s"] = elapsed_s;
  stats_json_ = j.dump();
}

bool Renderer::race(const std::string& name, double target, const std::function<double()>& left,
                    const ProgressFn& progress, const std::function<bool(const RaceState&)>& loses,
                    nlohmann::json& record) {
  const AutoOptions o = AutoOptions::from(values());
  const auto race_start = Clock::now();
  Renderer& c = candidate(name);
  c.set_float("target_error", float(o.target_error));
  c.set_float("time_limit", float(o.time_limit > 0 ? std::max(left(), 1e-3) : 0.0));
  bool proven = false, lost = false;
  auto still_racing = [&](int pass, double p) {
    if (proven) return true;  // reached the target: it renders on as it would alone
    lost = loses(RaceState{pass, p, seconds_since(race_start), &c.passes_so_far_});
    return !lost;
  };
  c.pass_progress_ = still_racing;
  c.set_progress(progress);
  c.set_pass_function([&](int pass, double estimate, const std::vector<float>& rgb, int w, int h) {
    proven = proven || (estimate >= 0 && estimate <= target);
    return still_racing(pass, 1.0) && (!pass_fn_ || pass_fn_(pass, estimate, rgb, w, h));
  });
  record["target"] = target;
  try {
    c.render();
    record["stop_reason"] = nlohmann::json::parse(c.stats_json_).value("stop_reason", "");
  } catch (const Error& e) {
    if (!cancelled(e) || !lost) throw;
    record["stop_reason"] = "over_budget";
  }
  record["seconds"] = seconds_since(race_start);
  return proven;
}

void Renderer::render_auto(Clock::time_point start) {
  const AutoOptions o = AutoOptions::from(values());
  require(o.target_error > 0 || o.time_limit > 0,
          "integrator 'auto' chooses by the time to a target: set target_error or time_limit (docs/accuracy.md)",
          VRC_ERROR_INVALID_OPERATION);
  const RaceRule rc_rule{o.race_share}, pm_rule{o.pm_race_share, RaceRule::kLeastPmSeconds};
  // The candidates' callbacks hold this call's locals: none outlives it.
  struct ClearCallbacks {
    Renderer& r;
    ~ClearCallbacks() {
      for (auto& [name, c] : r.candidates_) {
        c->set_progress(nullptr);
        c->set_pass_function(nullptr);
        c->pass_progress_ = nullptr;
      }
    }
  } clear_callbacks{*this};
  auto elapsed = [&start] { return seconds_since(start); };
  std::function<double()> left = [&] { return o.time_limit > 0 ? o.time_limit - elapsed() : INFINITY; };
  ProgressFn progress;
  double shown = 0;
  if (progress_)
    progress = [&](double p) {
      shown = std::max(shown, p);  // a lost race's progress is not taken back
      return progress_(shown);
    };

  // pt in passes of 1, 1, 2, 4 spp at first: after them its forecast (ForecastWatch) and the choice;
  // if pt is chosen they are the start of its render.
  Renderer& pt = candidate("pt");
  pt.set_int("spp", 1);
  pt.set_float("target_error", float(o.target_error));
  pt.set_float("time_limit", float(std::isfinite(left()) ? std::max(left(), 1e-3) : 0.0));
  pt.set_progress(progress);
  ForecastWatch watch;
  const PtForecast& forecast = watch.forecast;
  nlohmann::json choice;
  double pt_seconds = 0;
  // A challenger must reach the target (with a time limit alone: pt's predicted error at the
  // limit, and then it renders on to the limit) within what its rule allows, or it is stopped.
  auto target = [&] { return o.target_error > 0 ? o.target_error : forecast.relmse_after(pt_seconds); };

  // The races, run from pt's pass function at its forecast while pt's render waits: a challenger
  // that wins cancels pt; if none does pt goes on from its forecast passes (the race's time counts
  // in its time limit, as in auto's). Returns the winner, or "".
  auto run_races = [&]() -> std::string {
    // pm first (its least render is the shorter): it loses once its predicted time to the target
    // (pm_race_seconds) is past its budget.
    if (pm_rule.worth_racing(pt_seconds)) {
      const double budget = pm_rule.budget(pt_seconds), pm_target = target();
      int done = 0;
      double done_seconds = 0;
      auto pm_loses = [&](const RaceState& s) {
        if (s.pass_progress >= 1) {
          done = s.pass + 1;
          done_seconds = s.seconds;
        }
        // From two passes on, the render's own estimate (what it will stop on). Before, readings
        // that scatter, taken at their low end, so that a race is lost only when even they say
        // so: in the first pass the noise of an eighth of its pixels once gathered (early_noise;
        // 0.72-1.68 x the true noise over 8 seeds on spot_sphere and cornell_aniso at 32 px),
        // after it the pass's own from its halves (0.89-1.19 x), and the bias less its standard
        // error (one pass's bias estimate scatters by 35-140 %, docs/photon-mapping.md).
        const PassesSoFar& f = *s.so_far;
        const double noise = done == 0   ? kEarlyNoiseLow * f.early_noise
                             : done == 1 ? kPassNoiseLow * f.pass_noise
                                         : f.noise;
        const double bias = done >= 2 || f.bias < 0 ? f.bias : std::max(f.bias - f.bias_stderr, 0.0);
        return s.seconds > budget ||
               pm_race_seconds(pm_target, done, done_seconds, noise, bias, s.seconds - done_seconds, s.pass_progress) >
                   budget;
      };
      nlohmann::json& record = choice["race_pm"];
      record["budget_s"] = budget;
      if (race("pm", pm_target, left, progress, pm_loses, record)) {
        choice["reason"] = "pm reached the target within its share of pt's predicted time";
        return "pm";
      }
      if (o.time_limit > 0) pt_seconds = pt_seconds_to_go(forecast, o, left());  // what pm's race left
    }
    // rc: past its budget it goes on while its first pass (the records: the refining passes after
    // it cost a fraction of it) is predicted to end, with the refining passes, before pt's whole
    // time. The prediction triples the time to go that the pass's progress gives: rc's progress
    // counts paths and guesses its records' count until their waves end (RcProgress), and ran ahead
    // of the clock (32 px, one pass: spot_sphere said 73 % at 54 % of its time, fog_point 50 % at 29 %).
    if (rc_rule.worth_racing(pt_seconds)) {
      const double budget = rc_rule.budget(pt_seconds);
      double pass0_progress = 0;
      auto rc_loses = [&](const RaceState& s) {
        if (s.pass == 0) pass0_progress = std::max(pass0_progress, s.pass_progress);
        const double t = s.seconds;
        if (t <= budget) return false;
        const double p = std::max(pass0_progress, 1e-3);
        const double predicted = t + 3.0 * t * (1.0 / p - 1.0) + kRefiningShare * t / p;
        return predicted > 0.9 * pt_seconds;  // after pass 0 (p = 1): its refining passes only
      };
      nlohmann::json& record = choice["race"];
      record["budget_s"] = budget;
      if (race("rc", target(), left, progress, rc_loses, record)) {
        choice["reason"] = record["seconds"].get<double>() <= budget
                               ? "rc reached the target within its share of pt's predicted time"
                               : "rc reached the target past its share, its progress predicting it would end before pt";
        return "rc";
      }
    }
    return "";
  };

  std::string winner;
  pt.set_pass_function([&](int pass, double estimate, const std::vector<float>& rgb, int w, int h) {
    if (watch.update(estimate, pt.passes_so_far_)) {
      pt_seconds = pt_seconds_to_go(forecast, o, left());
      choice["pt_forecast"] = forecast_json(forecast, pt_seconds);
      if (pm_rule.worth_racing(pt_seconds) || rc_rule.worth_racing(pt_seconds)) {
        winner = run_races();
        if (!winner.empty()) return false;  // cancels pt: the winner's image is the render
        const nlohmann::json& last = choice.contains("race") ? choice["race"] : choice["race_pm"];
        choice["reason"] = last.value("stop_reason", "") == "bias_floor"
                               ? "the challenger's own bias estimate was above the target; pt went on"
                               : "no challenger reached the target within its share of pt's predicted time; pt went on";
      } else {
        choice["reason"] = "pt's predicted time leaves pm and rc less than their least renders";
      }
    }
    return !pass_fn_ || pass_fn_(pass, estimate, rgb, w, h);
  });
  try {
    pt.render();
  } catch (const Error& e) {
    if (!cancelled(e) || winner.empty()) throw;
    keep_chosen(winner, choice, elapsed());
    return;
  }
  if (!watch.made) choice["reason"] = "pt's passes ended before its forecast";
  keep_chosen("pt", choice, elapsed());
}

}  // namespace vrc
