// The effects planner (docs/plan.md): before a render, decides per effect from the committed scene
// — which lights can reach the picture, which of rc's components matter at the tolerance
// (plan_tolerance), how each kept one is simulated — and returns the plan with the numbers behind
// every decision, plus the scene to render (the committed one, or a copy without dropped lights).
#pragma once
#include <map>
#include <memory>
#include <string>
#include "plan/plan.h"
#include "render/options.h"

namespace vrc {

class Device;
class DeviceScene;

struct PlannedScene {
  Plan plan;
  std::shared_ptr<const DeviceScene> scene;  // what the integrator renders
};

// options: the renderer's option values (planner, plan_tolerance, seed and, for rc, its switches and
// radius limits). forces: effect name -> on/off (throws VRC_ERROR_INVALID_ARGUMENT for an effect
// the scene or the integrator does not have).
// The samples per record of a cached component from its option value `set`: scaled by its share
// of the image over kRecordShareFull, at least 1/16 of `set` and at least 16 (or `set`, if less).
constexpr double kRecordShareFull = 0.25;
int record_samples_for(int set, double share);

PlannedScene make_plan(const std::shared_ptr<Device>& device, const std::shared_ptr<const DeviceScene>& scene,
                       const std::string& integrator, const OptionMap& options,
                       const std::map<std::string, Force>& forces);

}  // namespace vrc
