// Integrator "auto" (render/auto_choice.h): pt's forecast from its first passes, the race rule, and
// renders that keep what they promise whichever integrator the choice falls to.
#include <gtest/gtest.h>

#include <vrc.h>

#include <cmath>
#include <string>
#include <nlohmann/json.hpp>
#include "core/error.h"
#include "reference/image_metrics.h"
#include "plan/plan.h"
#include "render/auto_choice.h"
#include "render/renderer.h"
#include "render_image.h"
#include "scene/device_scene.h"
#include "scene/scene.h"

namespace vrc {
namespace {

using test::Image;

std::shared_ptr<DeviceScene> fog_point(int size) { return test::test_scene("fog_point", size); }

TEST(AutoChoice, PtForecastScalesAsOneOverTheSamples) {
  PtForecast f;
  f.relmse_one_spp = 0.2;  // two passes of 1 spp measured 0.1
  f.seconds_per_spp = 0.01;
  f.spp_done = 2;
  // 1e-3 needs 200 spp, 198 more.
  EXPECT_NEAR(f.seconds_to(1e-3), 1.98, 1e-12);
  EXPECT_EQ(f.seconds_to(0.5), 0.0);  // already there
  EXPECT_EQ(f.seconds_to(0.0), 0.0);  // no target
  EXPECT_NEAR(f.relmse_after(1.98), 1e-3, 1e-12);
  EXPECT_NEAR(f.relmse_after(0.0), 0.1, 1e-12);
  EXPECT_NEAR(f.relmse_after(f.seconds_to(3e-3)), 3e-3, 1e-12);  // the two are inverses
}

TEST(AutoChoice, RcRacesOnlyForABudgetItCouldWin) {
  const RaceRule rule{0.3};
  EXPECT_DOUBLE_EQ(rule.budget(10.0), 3.0);
  EXPECT_TRUE(rule.worth_racing(10.0));
  EXPECT_FALSE(rule.worth_racing(0.9 * RaceRule::kLeastRcSeconds / 0.3));
  EXPECT_TRUE(rule.worth_racing(1.01 * RaceRule::kLeastRcSeconds / 0.3));
}

TEST(AutoChoice, PmsPredictedTimeFromItsPasses) {
  RaceRule pm{0.5, RaceRule::kLeastPmSeconds};
  EXPECT_FALSE(pm.worth_racing(1.9 * RaceRule::kLeastPmSeconds));
  EXPECT_TRUE(pm.worth_racing(2.1 * RaceRule::kLeastPmSeconds));
  EXPECT_FALSE((RaceRule{0.0, RaceRule::kLeastPmSeconds}.worth_racing(1e9)));  // share 0: pm does not race
  // In its first pass, before half of its progress: nothing known yet.
  EXPECT_EQ(pm_race_seconds(1e-3, 0, 0.0, -1, -1, 0.2, 0.3), 0.0);
  // At 80 % of the first pass, 0.4 s in: 0.5 s a pass, two passes at least.
  EXPECT_NEAR(pm_race_seconds(1e-3, 0, 0.0, -1, -1, 0.4, 0.8), 1.0, 1e-12);
  // At 87 %, 0.435 s in, an eighth of its pixels gathered: their noise 2.5e-3 asks 3 passes of 0.5 s.
  EXPECT_NEAR(pm_race_seconds(1e-3, 0, 0.0, 2.5e-3, -1, 0.435, 0.87), 1.5, 1e-12);
  // After it (0.5 s): its own noise 2.4e-3 and bias 5e-4 against 1e-3: 2.4e-3 / 5e-4 -> 5 passes.
  EXPECT_NEAR(pm_race_seconds(1e-3, 1, 0.5, 2.4e-3, 5e-4, 0.0, 1.0), 2.5, 1e-12);
  // Two passes in 1.0 s with the mean's noise 4e-4 and no bias: two are enough.
  EXPECT_NEAR(pm_race_seconds(1e-3, 2, 1.0, 4e-4, 0.0, 0.0, 1.0), 1.0, 1e-12);
  // Four needed (2 x 1.6e-3 / 1e-3), the third 0.7 s in, slower than the mean: at least its time
  // so far, then one more pass.
  EXPECT_NEAR(pm_race_seconds(1e-3, 2, 1.0, 1.6e-3, 0.0, 0.7, 0.5), 1.0 + 0.7 + 0.5, 1e-12);
  // The bias alone at the target: it cannot get there.
  EXPECT_TRUE(std::isinf(pm_race_seconds(1e-3, 1, 0.5, 1e-4, 1e-3, 0.0, 1.0)));
}

TEST(AutoChoice, WithoutATargetOrALimitItRefusesAndChangesNothing) {
  Renderer r(test::shared_device(), "auto");
  r.set_scene(fog_point(8));
  try {
    r.render();
    FAIL() << "auto rendered without a target or a limit";
  } catch (const Error& e) {
    EXPECT_EQ(e.code, VRC_ERROR_INVALID_OPERATION);
    EXPECT_NE(std::string(e.what()).find("target_error or time_limit"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(r.framebuffer().empty());
  EXPECT_THROW(r.set_int("spp", 4), Error);  // auto has no spp: each integrator sizes its own passes
  EXPECT_THROW(r.set_force("ms", Force::Off), Error);  // components are the chosen integrator's
}

TEST(AutoChoice, AnEasyTargetIsPtsWithoutARace) {
  // 16 px, relMSE 1.5e-3: pt needs ~140 spp (past its 64-spp forecast), a few hundredths of a
  // second, less than pm's and rc's least renders.
  auto scene = fog_point(16);
  const Image im = test::render(scene, "auto", {{"target_error", 1.5e-3}, {"seed", 5}});
  EXPECT_EQ(im.stats["integrator"], "auto");
  EXPECT_EQ(im.stats["auto"]["chose"], "pt");
  EXPECT_FALSE(im.stats["auto"].contains("race"));
  EXPECT_EQ(im.stats["stop_reason"], "target_error");
  EXPECT_LE(im.stats["error_estimate"].get<double>(), 1.5e-3);
  const nlohmann::json& f = im.stats["auto"]["pt_forecast"];
  EXPECT_GT(f["relmse_one_spp"].get<double>(), 0.0);
  EXPECT_GT(f["seconds_per_spp"].get<double>(), 0.0);
  EXPECT_TRUE(std::isfinite(f["seconds_to_go"].get<double>()));
}

TEST(AutoChoice, ARaceEndsWithTheTargetMetWhoeverWins) {
  // A tight target at 16 px makes pt's forecast a few seconds, long enough for rc to race
  // (race_share 1: rc may take all of it; pm does not race). The forecast rests on timings, so a loaded machine may
  // still put it under rc's least render; whether rc races and whether it wins depend on the
  // machine, and every way the render meets the target and says what happened.
  auto scene = fog_point(16);
  const double target = 2e-5;
  const Image im = test::render(scene, "auto",
                                {{"target_error", target}, {"race_share", 1.0}, {"pm_race_share", 0.0}, {"seed", 2}});
  const nlohmann::json& a = im.stats["auto"];
  const std::string chose = a["chose"];
  EXPECT_TRUE(chose == "rc" || chose == "pt") << chose;
  if (a.contains("race")) {
    if (chose == "pt") {  // rc lost: out of its budget, or its bias alone above the target
      const std::string why = a["race"]["stop_reason"];
      EXPECT_TRUE(why == "over_budget" || why == "bias_floor") << a.dump();
    }
    EXPECT_GE(im.stats["time_s"].get<double>(), a["race"]["seconds"].get<double>());  // auto's time holds the race
  } else {
    EXPECT_EQ(chose, "pt") << a.dump();
    EXPECT_LT(a["pt_forecast"]["seconds_to_go"].get<double>(), RaceRule::kLeastRcSeconds) << a.dump();
  }
  EXPECT_EQ(im.stats["stop_reason"], "target_error");
  EXPECT_LE(im.stats["error_estimate"].get<double>(), target);
}

TEST(AutoChoice, APmRaceKeepsItsImageOrPtGoesOn) {
  // pm may take all of pt's predicted time (pm_race_share 1) and rc none: whoever the race falls
  // to (it rests on timings), the render meets the target and says what happened.
  auto scene = fog_point(16);
  const double target = 4e-4;
  const Image im =
      test::render(scene, "auto", {{"target_error", target}, {"pm_race_share", 1.0}, {"race_share", 0.01}, {"seed", 3}});
  const nlohmann::json& a = im.stats["auto"];
  const std::string chose = a["chose"];
  EXPECT_TRUE(chose == "pm" || chose == "pt") << a.dump();
  EXPECT_FALSE(a.contains("race")) << a.dump();  // rc's share is below its least render
  if (a.contains("race_pm")) {
    const nlohmann::json& r = a["race_pm"];
    if (chose == "pt") {
      const std::string why = r["stop_reason"];
      EXPECT_TRUE(why == "over_budget" || why == "bias_floor") << a.dump();
    } else {
      EXPECT_LE(r["seconds"].get<double>(), r["budget_s"].get<double>() * 1.5) << a.dump();
    }
    EXPECT_GE(im.stats["time_s"].get<double>(), r["seconds"].get<double>());
  } else {
    EXPECT_EQ(chose, "pt") << a.dump();
  }
  EXPECT_EQ(im.stats["stop_reason"], "target_error");
  EXPECT_LE(im.stats["error_estimate"].get<double>(), target);
  // With pm_race_share 0 pm never races.
  const Image none = test::render(scene, "auto", {{"target_error", target}, {"pm_race_share", 0.0}, {"seed", 3}});
  EXPECT_FALSE(none.stats["auto"].contains("race_pm")) << none.stats["auto"].dump();
}

TEST(AutoChoice, ThePlanShowsThePrediction) {
  Renderer r(test::shared_device(), "auto");
  r.set_scene(fog_point(16));
  EXPECT_EQ(r.plan().effects.front().name, "integrator");
  EXPECT_EQ(r.plan().effects.front().method, "none chosen");  // no target, no limit
  r.set_float("target_error", 1.5e-3f);
  const Effect row = r.plan().effects.front();
  EXPECT_EQ(row.method, "pt");  // 1.5e-3 at 16 px: far below pm's and rc's least renders
  EXPECT_GT(row.numbers.at("relmse_one_spp"), 0.0);
  EXPECT_GT(row.numbers.at("seconds_per_spp"), 0.0);
  EXPECT_NEAR(row.estimate, row.numbers.at("pt_seconds_to_go"), 1e-12);
  EXPECT_TRUE(r.framebuffer().empty());  // the plan renders no image
  EXPECT_NE(r.plan().find("ms"), nullptr);  // rc's components below it
}

TEST(AutoChoice, ATimeLimitAloneIsKept) {
  auto scene = fog_point(16);
  const double limit = 1.5;
  const Image im = test::render(scene, "auto", {{"time_limit", limit}});
  EXPECT_EQ(im.stats["integrator"], "auto");
  EXPECT_LE(im.stats["elapsed_s"].get<double>(), 1.25 * limit);  // generous: bench/target-error measures it
  EXPECT_GE(im.stats["elapsed_s"].get<double>(), 0.5 * limit);
  EXPECT_TRUE(im.stats["error_estimate"].is_number());
}

}  // namespace
}  // namespace vrc
