#include "plan/plan.h"

#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include "render/components.h"

namespace vrc {

const Effect* Plan::find(const std::string& name) const {
  for (const Effect& e : effects)
    if (e.name == name) return &e;
  return nullptr;
}

std::string Plan::json() const {
  nlohmann::json j;
  j["effects"] = nlohmann::json::array();
  for (const Effect& e : effects) {
    nlohmann::json x;
    x["name"] = e.name;
    x["enabled"] = e.enabled;
    x["method"] = e.method;
    x["estimate"] = std::isfinite(e.estimate) ? nlohmann::json(e.estimate) : nlohmann::json(nullptr);
    x["reason"] = e.reason;
    if (!e.numbers.empty()) {
      nlohmann::json n = nlohmann::json::object();
      for (const auto& [k, v] : e.numbers) n[k] = std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
      x["numbers"] = n;
    }
    j["effects"].push_back(x);
  }
  j["tolerance"] = tolerance;
  j["time_s"] = seconds;
  for (const auto& [k, v] : numbers) j["numbers"][k] = v;
  return j.dump();
}

const std::vector<std::string>& forceable_effects() {
  // The components of the registry (render/components.h), then rc's surface cache.
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const Component& c : components()) out.push_back(c.name);
    out.push_back("surface_cache");
    return out;
  }();
  return names;
}

bool parse_effect_name(const std::string& name, int& light) {
  light = -1;
  for (const std::string& n : forceable_effects())
    if (n == name) return true;
  if (name.rfind("light:", 0) != 0 || name.size() == 6 || name.size() > 15) return false;
  for (size_t i = 6; i < name.size(); ++i)
    if (name[i] < '0' || name[i] > '9') return false;
  light = std::atoi(name.c_str() + 6);
  return true;
}

}  // namespace vrc
