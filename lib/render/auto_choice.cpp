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

// pt's forecast from its first two passes of 1 spp, made in pt's pass function: pass 1 alone gives
// the time a sample costs (pass 0 holds the planner's and the first launch's time).
struct ForecastWatch {
  explicit ForecastWatch(Clock::time_point t) : start(t) {}
  Clock::time_point start;
  double pass0_end = 0;
  bool made = false;
  PtForecast forecast;
  // True at the pass that made the forecast (the first with an estimate).
  bool update(int pass, double estimate) {
    const double now = seconds_since(start);
    if (made) return false;
    if (estimate < 0) {
      if (pass == 0) pass0_end = now;
      return false;
    }
    forecast.spp_done = 2;
    forecast.relmse_one_spp = estimate * forecast.spp_done;
    forecast.seconds_per_spp = now - pass0_end;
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
  std::unique_ptr<Renderer>& r = candidates_[name];
  if (!r) {
    r = std::make_unique<Renderer>(device_, name);
    // The options auto and the integrator share, at auto's values; the rest at the integrator's defaults.
    for (const auto& [option, o] : options_)
      if (r->options_.count(option)) r->options_[option].value = o.value;
  }
  for (const auto& [option, o] : options_)
    if (r->options_.count(option)) r->options_[option].value = o.value;
  r->forces_ = forces_;  // lights only: auto plans no components of its own
  if (r->scene_ != scene_) r->set_scene(scene_);
  return *r;
}

const Plan& Renderer::plan_auto() {
  // rc's plan (pt's has only its lights) under the integrator row: with a target or a limit, the
  // prediction the render would start from (pt's two forecast passes are rendered for it).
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
    ForecastWatch watch(start);
    pt.set_pass_function([&](int pass, double estimate, const std::vector<float>&, int, int) {
      return !watch.update(pass, estimate);
    });
    try {
      pt.render();
    } catch (const Error& e) {
      if (!cancelled(e)) throw;
    }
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
  auto elapsed = [&start] { return seconds_since(start); };
  auto left = [&] { return o.time_limit > 0 ? o.time_limit - elapsed() : INFINITY; };
  ProgressFn progress;
  double shown = 0;
  if (progress_)
    progress = [&](double p) {
      shown = std::max(shown, p);  // a lost race's progress is not taken back
      return progress_(shown);
    };

  // pt in passes of 1 spp at first: after two, its forecast (pass 1 alone gives the time a sample
  // costs, without the planner's), and the choice.
  Renderer& pt = candidate("pt");
  pt.set_int("spp", 1);
  pt.set_float("target_error", float(o.target_error));
  pt.set_float("time_limit", float(std::isfinite(left()) ? std::max(left(), 1e-3) : 0.0));
  pt.set_progress(progress);
  ForecastWatch watch(start);
  const PtForecast& forecast = watch.forecast;
  nlohmann::json choice;
  std::string decision;
  double pt_seconds = 0;
  pt.set_pass_function([&](int pass, double estimate, const std::vector<float>& rgb, int w, int h) {
    if (watch.update(pass, estimate)) {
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
  double rc_progress = 0;
  // Past its budget rc may go on while its progress is past three quarters and says, doubled, that
  // it ends well before pt, started now, would. Doubled: rc's progress counts paths and guesses its
  // records' count until their waves end (RcProgress), and ran ahead of the clock: at 54 % of
  // spot_sphere's rc render (32 px) it said 73 %, at 29 % of fog_point's 50 %.
  auto out_of_budget = [&] {
    const double t = elapsed() - race_start;
    const double rc_to_go = 2.0 * t * (1.0 / std::max(rc_progress, 1e-3) - 1.0);
    const bool nearly_done = rc_progress >= 0.75 && rc_to_go < 0.5 * pt_seconds;
    over_budget = !proven && t > budget && !(nearly_done && t < pt_seconds);
    return over_budget;
  };
  rc.set_progress([&](double p) {
    rc_progress = std::max(rc_progress, p);
    return !out_of_budget() && (!progress || progress(p));
  });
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
      choice["reason"] = "rc reached the target within its share of pt's predicted time";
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
  choice["reason"] = "rc did not reach the target within its share of pt's predicted time";
  keep_chosen("pt", choice, elapsed());
}

}  // namespace vrc
