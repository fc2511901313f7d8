// The effects plan (docs/plan.md): for each effect of the light transport, whether a render
// simulates it, how, the number the decision rests on and why. Made by make_plan (planner.h) from
// the committed scene before rendering; read by the integrators, the stats and the C API.
#pragma once
#include <map>
#include <string>
#include <vector>
#include "render/options.h"  // RcOverride

namespace vrc {

// A user's override of one decision (vrc-render --force EFFECT=on|off, vrcSetRendererForce).
enum class Force { Auto, On, Off };

struct Effect {
  std::string name;    // "light:0", "transmittance", "ss_lights", "ss_surfaces", "ms", "surface_cache", "sh"
  bool enabled = true;
  std::string method;  // how it is simulated ("direct", "cache", "path traced", "closed-form", "rgb", ...)
  // The number the decision rests on: for the components, their estimated share of the image (its
  // sum over pixels and channels); for a light, the fraction of its reach walks' vertices that see
  // the camera; NaN where nothing was estimated (written as null).
  double estimate = 0.0;
  std::string reason;
  std::map<std::string, double> numbers;  // the other measured numbers behind the decision
};

struct Plan {
  std::vector<Effect> effects;
  double tolerance = 0.01;
  double seconds = 0.0;  // time the planner took (reach walks and pilot)
  std::vector<int> dropped_lights;  // indices into Scene::lights
  std::vector<int> dropped_area_meshes;  // indices into Scene::meshes (emissive meshes)
  // Option values rc renders with instead of the renderer's (ms, ss_surfaces, ...); none for the others.
  RcOverride rc;
  std::map<std::string, double> numbers;  // the sum of the skipped shares' bounds; the pilot's image mean, times, grid

  const Effect* find(const std::string& name) const;
  std::string json() const;  // {"effects": [{"name","enabled","method","estimate","reason","numbers"}], ...}
};

// The names an effect force may use besides "light:N" (N >= 0).
const std::vector<std::string>& forceable_effects();
// True if `name` is one of forceable_effects() or "light:N"; sets light to N for a light (else -1).
bool parse_effect_name(const std::string& name, int& light);

}  // namespace vrc
