#include "render/options.h"

#include "core/error.h"

namespace vrc {
namespace {

#define VRC_OPTION_SPEC(type, name, def, lo, hi, doc) {#name, OptionType::type, double(def), double(lo), double(hi), doc},
const std::vector<OptionSpec> kPt = {VRC_PT_OPTIONS(VRC_OPTION_SPEC)};
const std::vector<OptionSpec> kRc = {VRC_RC_OPTIONS(VRC_OPTION_SPEC)};
const std::vector<OptionSpec> kPm = {VRC_PM_OPTIONS(VRC_OPTION_SPEC)};
#undef VRC_OPTION_SPEC

// A name the map lacks keeps the struct's default (the table's).
template <class T>
void read(const OptionMap& options, const char* name, T& field) {
  auto it = options.find(name);
  if (it != options.end()) field = T(it->second);
}

}  // namespace

#define VRC_OPTION_READ(type, name, def, lo, hi, doc) read(options, #name, o.name);
PtOptions PtOptions::from(const OptionMap& options) {
  PtOptions o;
  VRC_PT_OPTIONS(VRC_OPTION_READ)
  return o;
}
RcOptions RcOptions::from(const OptionMap& options) {
  RcOptions o;
  VRC_RC_OPTIONS(VRC_OPTION_READ)
  return o;
}
PmOptions PmOptions::from(const OptionMap& options) {
  PmOptions o;
  VRC_PM_OPTIONS(VRC_OPTION_READ)
  return o;
}
#undef VRC_OPTION_READ

const std::vector<std::string>& integrator_names() {
  static const std::vector<std::string> names = {"pt", "rc", "pm"};
  return names;
}

const std::vector<OptionSpec>* option_table(const std::string& integrator) {
  if (integrator == "pt") return &kPt;
  if (integrator == "rc") return &kRc;
  if (integrator == "pm") return &kPm;
  return nullptr;
}

OptionMap default_options(const std::string& integrator) {
  const std::vector<OptionSpec>* table = option_table(integrator);
  require(table != nullptr, "no option table for integrator '" + integrator + "'");
  OptionMap out;
  for (const OptionSpec& s : *table) out[s.name] = s.default_value;
  return out;
}

}  // namespace vrc
