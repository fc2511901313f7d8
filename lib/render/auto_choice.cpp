#include "render/auto_choice.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include "core/error.h"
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

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

bool cancelled(const Error& e) { return e.code == VRC_ERROR_CANCELLED; }

// rc's refining passes after its first, as a share of the first's time (progressive.h: they reuse
// its records; fog_point at 1e-3: 3 refining passes after a 2.9 s first, 0.5 s in all).
constexpr double kRefiningShare = 0.3;

// pt's forecast from its first passes (1, 1, 2, 4, 8, 16 spp), made in pt's pass function once they
// hold kForecastSpp samples per pixel. Fewer miss the rare bright paths: relMSE x spp, which the
// forecast takes as constant, read on cornell_aniso (32 px) 1.25 at 8 spp, 2.34 at 24, 2.4-2.7 from
// 71 to 2,507 spp (8 spp forecast 1,250 spp to 1e-3, pt took 2,507); on spot_sphere 2.76 at 11 spp,
// 3.2-4.0 from 42 on. The forecast passes are pt's own: they cost auto nothing when pt renders,
// and under a second of an rc render's time at 128 px when rc does. The time a sample costs is the difference of
// the last two passes' times over that of their sizes: a small pass's launch does not fill the
// device, and its time over its size was 2.7x what the large passes cost (spot_sphere, 32 px).
struct ForecastWatch {
  static constexpr double kForecastSpp = 32;
  bool made = false;
  PtForecast forecast;
  // True at the pass that made the forecast.
  bool update(double estimate, const Renderer::PassesSoFar& so_far) {
    if (made || estimate < 0 || so_far.weight < kForecastSpp) return false;
    forecast.spp_done = so_far.weight;
    forecast.relmse_one_spp = estimate * so_far.weight;
    const double per_spp = so_far.last_seconds / std::max(so_far.last_size, 1);
    const double growth = so_far.last_size - so_far.previous_size;
    // The fit's noise (a loaded machine's) is bounded below by a quarter of the plain ratio.
    forecast.seconds_per_spp =
        growth > 0 ? std::max((so_far.last_seconds - so_far.previous_seconds) / growth, 0.25 * per_spp) : per_spp;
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
    const RaceRule rule{o.race_share};
    const double left = o.time_limit > 0 ? o.time_limit - seconds_since(start) : INFINITY;
    const double pt_seconds = watch.made ? pt_seconds_to_go(watch.forecast, o, left) : 0.0;
    const bool race = watch.made && rule.worth_racing(pt_seconds);
    row.method = race ? "rc races, else pt" : "pt";
    row.estimate = pt_seconds;
    char text[256];
    std::snprintf(text, sizeof text,
                  "pt forecast: relMSE %.3g at 1 spp, %.3g s a spp: %.3g s to go; %s", watch.forecast.relmse_one_spp,
                  watch.forecast.seconds_per_spp, pt_seconds,
                  race ? "rc may take a share of it to reach the target" : "too short for rc to race");
    row.reason = watch.made ? text : "pt's passes ended before its forecast";
    row.numbers = {{"pt_seconds_to_go", pt_seconds},
                   {"relmse_one_spp", watch.forecast.relmse_one_spp},
                   {"seconds_per_spp", watch.forecast.seconds_per_spp},
                   {"race_budget_s", race ? rule.budget(pt_seconds) : 0.0}};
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

void Renderer::render_auto(Clock::time_point start) {
  const AutoOptions o = AutoOptions::from(values());
  require(o.target_error > 0 || o.time_limit > 0,
          "integrator 'auto' chooses by the time to a target: set target_error or time_limit (docs/accuracy.md)",
          VRC_ERROR_INVALID_OPERATION);
  const RaceRule rule{o.race_share};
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
  auto left = [&] { return o.time_limit > 0 ? o.time_limit - elapsed() : INFINITY; };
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
  std::string decision;
  double pt_seconds = 0;
  pt.set_pass_function([&](int pass, double estimate, const std::vector<float>& rgb, int w, int h) {
    if (watch.update(estimate, pt.passes_so_far_)) {
      pt_seconds = pt_seconds_to_go(forecast, o, left());
      choice["pt_forecast"] = forecast_json(forecast, pt_seconds);
      decision = rule.worth_racing(pt_seconds) ? "race" : "pt";
      if (decision == "race") return false;  // stops pt: rc races
    }
    return !pass_fn_ || pass_fn_(pass, estimate, rgb, w, h);
  });
  try {
    pt.render();
  } catch (const Error& e) {
    if (!cancelled(e) || decision != "race") throw;
  }
  if (decision != "race") {
    choice["reason"] = decision == "pt" ? "pt's predicted time leaves rc less than its least render"
                                        : "pt's passes ended before its forecast";
    keep_chosen("pt", choice, elapsed());
    return;
  }

  // rc races: it must reach the target (with a time limit alone: pt's predicted error at the
  // limit, and then it renders on to the limit) within the budget, or it is stopped and pt renders.
  const double budget = rule.budget(pt_seconds), race_start = elapsed();
  const double rc_target = o.target_error > 0 ? o.target_error : forecast.relmse_after(pt_seconds);
  Renderer& rc = candidate("rc");
  rc.set_float("target_error", float(o.target_error));
  rc.set_float("time_limit", float(o.time_limit > 0 ? std::max(left(), 1e-3) : 0.0));
  bool proven = false, over_budget = false;
  double pass0_progress = 0;
  // Past its budget rc goes on while its first pass (the records: the refining passes after it
  // cost a fraction of it) is predicted to end, with the refining passes, before pt's whole time.
  // The prediction triples the time to go that the pass's progress gives: rc's progress counts
  // paths and guesses its records' count until their waves end (RcProgress), and ran ahead of the
  // clock (32 px, one pass: spot_sphere said 73 % at 54 % of its time, fog_point 50 % at 29 %).
  auto out_of_budget = [&] {
    const double t = elapsed() - race_start;
    if (proven || t <= budget) return over_budget = false;
    const double p = std::max(pass0_progress, 1e-3);
    const double predicted = t + 3.0 * t * (1.0 / p - 1.0) + kRefiningShare * t / p;
    over_budget = predicted > 0.9 * pt_seconds;  // after pass 0 (p = 1): its refining passes only
    return over_budget;
  };
  rc.pass_progress_ = [&](int pass, double p) {
    if (pass == 0) pass0_progress = std::max(pass0_progress, p);
    return !out_of_budget();
  };
  rc.set_progress(progress);
  rc.set_pass_function([&](int pass, double estimate, const std::vector<float>& rgb, int w, int h) {
    proven = proven || (estimate >= 0 && estimate <= rc_target);
    return !out_of_budget() && (!pass_fn_ || pass_fn_(pass, estimate, rgb, w, h));
  });
  choice["race"] = {{"budget_s", budget}, {"target", rc_target}};
  try {
    rc.render();
    choice["race"]["seconds"] = elapsed() - race_start;
    choice["race"]["stop_reason"] = nlohmann::json::parse(rc.stats_json_).value("stop_reason", "");
    if (proven) {
      choice["reason"] = elapsed() - race_start <= budget
                             ? "rc reached the target within its share of pt's predicted time"
                             : "rc reached the target past its share, its progress predicting it would end before pt";
      keep_chosen("rc", choice, elapsed());
      return;
    }
  } catch (const Error& e) {
    if (!cancelled(e) || !over_budget) throw;
    choice["race"]["seconds"] = elapsed() - race_start;
    choice["race"]["stop_reason"] = "over_budget";
  }
  // rc lost: pt from the start (its forecast passes were stopped), in what is left of the limit.
  pt.set_pass_function(pass_fn_);
  pt.set_float("time_limit", float(o.time_limit > 0 ? std::max(left(), 1e-3) : 0.0));
  pt.render();
  choice["reason"] = choice["race"]["stop_reason"] == "bias_floor"
                         ? "rc's own bias estimate was above the target"
                         : "rc did not reach the target within its share of pt's predicted time";
  keep_chosen("pt", choice, elapsed());
}

}  // namespace vrc
