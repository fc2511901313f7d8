// Integrator "auto": the integrator by predicted time to the caller's target (or least error at the
// caller's time limit), docs/accuracy.md "Choosing the integrator".
//
// pt's cost is predictable and rc's is not: pt's relMSE falls as 1 / samples (it is unbiased), so
// two passes of 1 spp give its error per sample and its time per sample, and with them its time to
// any target; rc's time is mostly its records, whose number the planner's pilot predicts only to
// within a factor 2 to 40 (world-space radii cover the pilot's points, but boundary halvings and
// overlapping waves make more) and whose cost per record varies tenfold between scenes. So rc is
// not predicted but raced: it may render for a share s of pt's predicted time; if it reaches the
// target within it, its image is kept (it beat pt by 1/s), otherwise it is stopped and pt renders.
// The worst case is a race rc loses: (1 + s) x pt's time, or a scene where rc would have won at
// between s and 1 x pt's time. Renderer::render_auto (auto_choice.cpp) runs it.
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
struct RaceRule {
  double share = 0.25;
  static constexpr double kLeastRcSeconds = 1.0;
  double budget(double pt_seconds) const { return share * pt_seconds; }
  bool worth_racing(double pt_seconds) const { return budget(pt_seconds) >= kLeastRcSeconds; }
};

}  // namespace vrc
