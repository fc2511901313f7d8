// Integrator "auto": the integrator by predicted time to the caller's target (or least error at the
// caller's time limit), docs/accuracy.md "Choosing the integrator".
//
// pt's cost is predictable and rc's is not: pt's relMSE falls as 1 / samples (it is unbiased), so
// two passes of 1 spp give its error per sample and its time per sample, and with them its time to
// any target; rc's time is mostly its records, whose number the planner's pilot predicts only to
// within a factor 2 to 40 (world-space radii cover the pilot's points, but boundary halvings and
// overlapping waves make more) and whose cost per record varies tenfold between scenes. So rc is
// not predicted but raced: it may render for a share s of pt's predicted time; if it reaches the
// target within it, its image is kept (it beat pt by 1/s), otherwise it is stopped and pt goes on
// from its forecast passes (the race runs while pt's render waits in its pass function).
// The worst case is a race rc loses: (1 + s) x pt's time, or a scene where rc would have won at
// between s and 1 x pt's time. pm races before rc, for its own share: its passes are whole renders
// of one size, so after its first its time to the target is predicted from that pass's time and
// its noise (from the pass's halves) and bias, and a race it cannot win ends there (or before: its
// first pass's progress). A race pm loses costs at most its share, most often its first pass.
// Renderer::render_auto (auto_choice.cpp) runs them.
#pragma once

namespace vrc {

// pt's error and cost per sample per pixel, from its first passes.
struct PtForecast {
  double relmse_one_spp = 0;    // the image relMSE of a 1-spp render (the estimate of W spp times W)
  double seconds_per_spp = 0;   // one more sample per pixel
  double spp_done = 0;          // samples per pixel rendered so far

  // Seconds of further pt passes to reach relMSE `target` (0 when already there).
  double seconds_to(double target) const;
  // The relMSE after `seconds` more of pt passes.
  double relmse_after(double seconds) const;
};

// The share of pt's predicted time rc may race for, and whether the race is worth starting: rc's
// least render (planner pilot, camera pass, a wave of records, the surface term) took 0.9 s on the
// smallest bench scene at 32 px (tests/scenes/camera_in_fog.json, idle 2-core machine), 2.6 s on
// fog_point, so a budget below kLeastRcSeconds is not raced: rc could not win it.
// pm's least render, two whole passes, took 0.18-1.7 s on the bench scenes at 32 px (the same
// machine), and a race it loses costs its first pass (0.6-0.75 s on spot_sphere and cornell_aniso):
// a budget under kLeastPmSeconds is not raced (spot_sphere at 3e-3, where pt took 1.3 s, would lose
// half a pass to find that two do not fit).
struct RaceRule {
  double share = 0.25;
  double least_seconds = kLeastRcSeconds;
  static constexpr double kLeastRcSeconds = 1.0;
  static constexpr double kLeastPmSeconds = 1.0;
  double budget(double pt_seconds) const { return share * pt_seconds; }
  bool worth_racing(double pt_seconds) const { return share > 0 && budget(pt_seconds) >= least_seconds; }
};

// pm's predicted seconds, from the start of its race, to reach `target`: its passes so far (`done`,
// ended `done_seconds` into the race; the estimate's noise and bias after them, after one pass its
// own noise from its halves, render/pm_pass_noise.h; in the first, the noise of an eighth of its
// pixels once gathered, or -1), the pass under way
// (`pass_seconds` into it, at its progress `pass_progress`). Each pass is taken to cost the mean of
// those that ended (the first: its time over its progress); the render needs two passes at least,
// and noise x passes / (target - bias) in all (noise falls as 1 / passes, the bias does not).
// Infinite when the bias alone is at the target; 0 (nothing known yet) in the first pass before
// half of its progress.
double pm_race_seconds(double target, int done, double done_seconds, double noise, double bias, double pass_seconds,
                       double pass_progress);

}  // namespace vrc
