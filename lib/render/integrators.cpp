#include "render/integrators.h"

#include "core/error.h"
#include "core/quote.h"
#include "render/path_tracer.h"
#include "render/photon_map.h"
#include "render/radiance_cache.h"

namespace vrc {
namespace {

template <class T>
std::unique_ptr<Integrator> make(Device& device) {
  return std::make_unique<T>(device);
}

}  // namespace

const std::vector<IntegratorEntry>& integrators() {
  static const std::vector<IntegratorEntry> entries = {
      {"pt", &pt_option_table(), &make<PathTracer>, nullptr, "fewer pixels or samples", false, "path traced",
       "pt is the unbiased reference: not estimated, never skipped"},
      {"rc", &rc_option_table(), &make<RadianceCacheIntegrator>, &rc_memory, "fewer pixels, samples or march points", true, "", ""},
      {"pm", &pm_option_table(), &make<PhotonMapIntegrator>, &pm_memory, "fewer pixels or samples", false, "by integrator pm",
       "not planned for this integrator"},
      {"auto", &auto_option_table(), nullptr, nullptr, "fewer pixels or a larger target error", false,
       "by the integrator auto runs", "planned by the integrator auto runs"},
  };
  return entries;
}

const IntegratorEntry* find_integrator(const std::string& name) {
  for (const IntegratorEntry& e : integrators())
    if (name == e.name) return &e;
  return nullptr;
}

const IntegratorEntry& integrator_entry(const std::string& name) {
  const IntegratorEntry* e = find_integrator(name);
  if (!e) {
    std::string names;
    for (const IntegratorEntry& i : integrators()) names += std::string(names.empty() ? "" : ", ") + i.name;
    fail(VRC_ERROR_INVALID_ARGUMENT, "unknown integrator " + squote(name) + " (available: " + names + ")");
  }
  return *e;
}

const std::vector<std::string>& integrator_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const IntegratorEntry& e : integrators()) n.push_back(e.name);
    return n;
  }();
  return names;
}

const std::vector<OptionSpec>* option_table(const std::string& name) {
  const IntegratorEntry* e = find_integrator(name);
  return e ? e->options : nullptr;
}

}  // namespace vrc
