// The integrators, one entry each (as render/components.h holds the components): everything the
// renderer, the C API, the memory budget and the planner need to know of an integrator by its
// name, so that none of them compares names.
#pragma once
#include <memory>
#include <string>
#include <vector>
#include "render/memory_budget.h"
#include "render/options.h"
#include "render/renderer.h"

namespace vrc {

class Device;

struct IntegratorEntry {
  const char* name;                         // "pt", "rc", "pm": the renderer's integrator
  const std::vector<OptionSpec>* options;   // its option table (render/options.h)
  // Null for "auto", which renders with another integrator of the registry (render/auto_choice.h).
  std::unique_ptr<Integrator> (*create)(Device& device);
  // What it needs besides the path tracer's launch that every integrator runs (render/memory_budget.h).
  void (*memory)(double pixels, const OptionMap& options, MemoryEstimate& e);
  const char* fewer;  // what a render too large for memory should have less of ("fewer pixels or samples")
  // The planner decides its components and surface cache (they may be forced, plan.h's
  // forceable_effects); otherwise only its lights are planned and forceable.
  bool plans_components;
  // Otherwise, how it renders the components and why the planner leaves them alone.
  const char* component_method;
  const char* component_reason;
};

// Every integrator, in the order vrc-render lists them.
const std::vector<IntegratorEntry>& integrators();
// The integrator of a name, or null.
const IntegratorEntry* find_integrator(const std::string& name);
// The integrator of a name; throws VRC_ERROR_INVALID_ARGUMENT naming the ones there are.
const IntegratorEntry& integrator_entry(const std::string& name);

}  // namespace vrc
