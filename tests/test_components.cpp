// The component registry (lib/render/components.h): one entry per component, whose name is rc's
// switch option and a planner effect, whose bit is the C API's, and whose random streams differ.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "core/error.h"
#include "plan/plan.h"
#include "render/components.h"
#include "render/options.h"
#include "vrc.h"

namespace vrc {
namespace {

TEST(ComponentRegistry, NamesBitsAndStreamsAreDistinct) {
  std::set<std::string> names;
  std::set<uint32_t> query_streams, pilot_streams;
  unsigned bits = 0;
  for (const Component& c : components()) {
    EXPECT_TRUE(names.insert(c.name).second) << c.name;
    EXPECT_TRUE(query_streams.insert(c.query_stream).second) << c.name;
    EXPECT_TRUE(pilot_streams.insert(c.pilot_stream).second) << c.name;
    EXPECT_EQ(bits & c.bit, 0u) << c.name;
    bits |= c.bit;
    EXPECT_NE(c.launch, nullptr);
    EXPECT_NE(c.enabled, nullptr);
    EXPECT_NE(c.samples, nullptr);
    EXPECT_EQ(&component(c.name), &c);
  }
  EXPECT_EQ(bits, component_bits());
  EXPECT_EQ(component_bits(), unsigned(VRC_COMPONENT_SS_LIGHTS | VRC_COMPONENT_SS_SURFACES | VRC_COMPONENT_MS));
  EXPECT_EQ(component("ss_lights").bit, unsigned(VRC_COMPONENT_SS_LIGHTS));
  EXPECT_EQ(component("ss_surfaces").bit, unsigned(VRC_COMPONENT_SS_SURFACES));
  EXPECT_EQ(component("ms").bit, unsigned(VRC_COMPONENT_MS));
  EXPECT_THROW(component("surface_cache"), Error);
}

TEST(ComponentRegistry, EveryComponentIsAnRcSwitchAndAPlannerEffect) {
  const std::vector<OptionSpec>& rc = *option_table("rc");
  const RcOptions defaults;
  for (const Component& c : components()) {
    bool option = false;
    for (const OptionSpec& s : rc) option |= s.name == std::string(c.name) && s.type == OptionType::Int;
    EXPECT_TRUE(option) << c.name << " is not an int option of rc";
    EXPECT_EQ(defaults.*c.enabled, 1) << c.name;
    EXPECT_GE(defaults.*c.samples, 1) << c.name;
    int light = 0;
    EXPECT_TRUE(parse_effect_name(c.name, light)) << c.name;
    EXPECT_EQ(light, -1);
  }
}

}  // namespace
}  // namespace vrc
