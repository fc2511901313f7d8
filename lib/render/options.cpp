#include "render/options.h"

#include <cstdio>

#include "core/error.h"

namespace vrc {
namespace {

// A name the map lacks keeps the struct's default (the table's).
template <class T>
void read(const OptionMap& options, const char* name, T& field) {
  auto it = options.find(name);
  if (it != options.end()) field = T(it->second);
}

}  // namespace

#define VRC_OPTION_SPEC(type, name, def, lo, hi, doc) {#name, OptionType::type, double(def), double(lo), double(hi), doc},
const std::vector<OptionSpec>& pt_option_table() {
  static const std::vector<OptionSpec> table = {VRC_PT_OPTIONS(VRC_OPTION_SPEC)};
  return table;
}
const std::vector<OptionSpec>& rc_option_table() {
  static const std::vector<OptionSpec> table = {VRC_RC_OPTIONS(VRC_OPTION_SPEC)};
  return table;
}
const std::vector<OptionSpec>& pm_option_table() {
  static const std::vector<OptionSpec> table = {VRC_PM_OPTIONS(VRC_OPTION_SPEC)};
  return table;
}
const std::vector<OptionSpec>& auto_option_table() {
  static const std::vector<OptionSpec> table = {VRC_AUTO_OPTIONS(VRC_OPTION_SPEC)};
  return table;
}
#undef VRC_OPTION_SPEC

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
AutoOptions AutoOptions::from(const OptionMap& options) {
  AutoOptions o;
  VRC_AUTO_OPTIONS(VRC_OPTION_READ)
  return o;
}
#undef VRC_OPTION_READ

#define VRC_OPTION_APPLY(type, name, def, lo, hi, doc) \
  if (name) options.name = *name;
void RcOverride::apply(RcOptions& options) const { VRC_RC_OPTIONS(VRC_OPTION_APPLY) }
#undef VRC_OPTION_APPLY
#define VRC_OPTION_APPLY(type, name, def, lo, hi, doc) \
  if (name) options[#name] = double(*name);
void RcOverride::apply(OptionMap& options) const { VRC_RC_OPTIONS(VRC_OPTION_APPLY) }
#undef VRC_OPTION_APPLY

std::string range_text(const OptionSpec& spec) {
  char text[64];
  std::snprintf(text, sizeof text, "[%.10g, %.10g]", spec.min, spec.max);
  return text;
}

const std::vector<OptionPair>& ordered_option_pairs() {
  static const std::vector<OptionPair> pairs = {{"min_radius", "max_radius"}, {"min_radius_px", "max_radius_px"}};
  return pairs;
}

void check_option_pairs(const std::string& integrator, const OptionMap& options) {
  for (const OptionPair& p : ordered_option_pairs()) {
    auto lo = options.find(p.lower), hi = options.find(p.upper);
    if (lo == options.end() || hi == options.end() || lo->second <= hi->second) continue;
    char text[200];
    std::snprintf(text, sizeof text, "%s: %s = %g is above %s = %g (the lower bound of a range must not exceed its upper)",
                  integrator.c_str(), p.lower, lo->second, p.upper, hi->second);
    fail(VRC_ERROR_INVALID_ARGUMENT, text);
  }
}

OptionMap default_options(const std::string& integrator) {
  const std::vector<OptionSpec>* table = option_table(integrator);
  require(table != nullptr, "no option table for integrator '" + integrator + "'");
  OptionMap out;
  for (const OptionSpec& s : *table) out[s.name] = s.default_value;
  return out;
}

}  // namespace vrc
