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
  // 16 px, relMSE 3e-3: pt needs ~70 spp (past its 32-spp forecast), a few hundredths of a second,
  // less than rc's least render.
  auto scene = fog_point(16);
  const Image im = test::render(scene, "auto", {{"target_error", 3e-3}, {"seed", 5}});
  EXPECT_EQ(im.stats["integrator"], "auto");
  EXPECT_EQ(im.stats["auto"]["chose"], "pt");
  EXPECT_FALSE(im.stats["auto"].contains("race"));
  EXPECT_EQ(im.stats["stop_reason"], "target_error");
  EXPECT_LE(im.stats["error_estimate"].get<double>(), 3e-3);
  const nlohmann::json& f = im.stats["auto"]["pt_forecast"];
  EXPECT_GT(f["relmse_one_spp"].get<double>(), 0.0);
  EXPECT_GT(f["seconds_per_spp"].get<double>(), 0.0);
  EXPECT_TRUE(std::isfinite(f["seconds_to_go"].get<double>()));
}

TEST(AutoChoice, ARaceEndsWithTheTargetMetWhoeverWins) {
  // A tight target at 16 px makes pt's forecast a few seconds, long enough for rc to race
  // (race_share 1: rc may take all of it). The forecast rests on timings, so a loaded machine may
  // still put it under rc's least render; whether rc races and whether it wins depend on the
  // machine, and every way the render meets the target and says what happened.
  auto scene = fog_point(16);
  const double target = 2e-5;
  const Image im = test::render(scene, "auto", {{"target_error", target}, {"race_share", 1.0}, {"seed", 2}});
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

TEST(AutoChoice, ThePlanShowsThePrediction) {
  Renderer r(test::shared_device(), "auto");
  r.set_scene(fog_point(16));
  EXPECT_EQ(r.plan().effects.front().name, "integrator");
  EXPECT_EQ(r.plan().effects.front().method, "none chosen");  // no target, no limit
  r.set_float("target_error", 3e-3f);
  const Effect row = r.plan().effects.front();
  EXPECT_EQ(row.method, "pt");  // 3e-3 at 16 px: far below rc's least render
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
