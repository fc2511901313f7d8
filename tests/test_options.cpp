// The option tables (lib/render/options.h): the C API lists them, the Renderer takes its defaults and
// ranges from them, the integrators' typed structs read them, and docs/c-api.md documents every
// option of every integrator at the table's default.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "api_helpers.h"
#include "render/options.h"
#include "core/error.h"
#include "render/renderer.h"
#include "scene/device_scene.h"
#include "scene_builders.h"

namespace vrc {
namespace {

struct DocRow {
  std::string type;
  double default_value;
  std::string range;
};

// name -> (type, default, range) from the tables under "#### Options of `INTEGRATOR`" in docs/c-api.md. A
// row may name several options (`a`, `b`), with one default for all or one each ("128, 256").
std::map<std::string, DocRow> documented_options(const std::string& integrator) {
  std::ifstream in(std::string(VRC_SOURCE_DIR) + "/docs/c-api.md");
  EXPECT_TRUE(in.good()) << "docs/c-api.md not found";
  std::map<std::string, DocRow> rows;
  const std::string heading = "#### Options of `" + integrator + "`";
  bool inside = false;
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("#", 0) == 0) {
      inside = line == heading;
      continue;
    }
    if (!inside || line.rfind("| `", 0) != 0) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line.substr(1));
    std::string cell;
    while (std::getline(ss, cell, '|')) cells.push_back(cell);
    if (cells.size() < 4) continue;
    std::vector<std::string> names;
    for (size_t a = cells[0].find('`'); a != std::string::npos; a = cells[0].find('`', a + 1)) {
      const size_t b = cells[0].find('`', a + 1);
      names.push_back(cells[0].substr(a + 1, b - a - 1));
      a = b;
    }
    std::vector<double> defaults;
    std::stringstream ds(cells[2]);
    std::string d;
    while (std::getline(ds, d, ',')) defaults.push_back(std::strtod(d.c_str(), nullptr));
    std::string type = cells[1];
    type.erase(0, type.find_first_not_of(' '));
    type.erase(type.find_last_not_of(' ') + 1);
    std::string range = cells[3];
    range.erase(0, range.find_first_not_of(' '));
    range.erase(range.find_last_not_of(' ') + 1);
    for (size_t i = 0; i < names.size(); ++i)
      rows[names[i]] = {type, defaults.size() == names.size() ? defaults[i] : defaults.front(), range};
  }
  return rows;
}

TEST(OptionTables, DocsListEveryOptionAtTheTablesDefault) {
  for (const std::string& integrator : integrator_names()) {
    const std::map<std::string, DocRow> docs = documented_options(integrator);
    const std::vector<OptionSpec>& table = *option_table(integrator);
    for (const OptionSpec& s : table) {
      auto it = docs.find(s.name);
      ASSERT_NE(it, docs.end()) << "docs/c-api.md lacks option '" << s.name << "' of " << integrator;
      EXPECT_EQ(it->second.type, s.type == OptionType::Int ? "int" : "float") << integrator << " " << s.name;
      EXPECT_EQ(it->second.default_value, s.default_value) << integrator << " " << s.name;
      // The range the code enforces, as range_text writes it (the docs said (0, 10] for tolerance's
      // [1e-5, 10] and >= 1 for record_samples' [1, 65536]).
      EXPECT_EQ(it->second.range, range_text(s)) << integrator << " " << s.name;
    }
    for (const auto& [name, row] : docs) {
      bool known = false;
      for (const OptionSpec& s : table) known |= name == s.name;
      EXPECT_TRUE(known) << "docs/c-api.md documents '" << name << "', which " << integrator << " does not have";
    }
  }
}

TEST(OptionTables, TheCApiListsTheTables) {
  clear_error();
  for (const std::string& integrator : integrator_names()) {
    const std::vector<OptionSpec>& table = *option_table(integrator);
    ASSERT_EQ(vrcGetIntegratorOptionCount(integrator.c_str()), int(table.size()));
    for (size_t i = 0; i < table.size(); ++i) {
      VRCOptionInfo info;
      ASSERT_EQ(vrcGetIntegratorOption(integrator.c_str(), int(i), &info), VRC_ERROR_NONE) << last_message();
      EXPECT_STREQ(info.name, table[i].name);
      EXPECT_EQ(info.type, table[i].type == OptionType::Int ? VRC_OPTION_INT : VRC_OPTION_FLOAT);
      EXPECT_EQ(info.default_value, table[i].default_value);
      EXPECT_EQ(info.min_value, table[i].min);
      EXPECT_EQ(info.max_value, table[i].max);
      EXPECT_TRUE(info.description && *info.description);
    }
  }
  VRCOptionInfo info;
  EXPECT_EQ(vrcGetIntegratorOptionCount(nullptr), -1);
  EXPECT_TRUE(pending_error(VRC_ERROR_INVALID_ARGUMENT, "integrator"));
  EXPECT_EQ(vrcGetIntegratorOptionCount("xx"), -1);
  EXPECT_TRUE(pending_error(VRC_ERROR_INVALID_ARGUMENT, "unknown integrator 'xx'"));
  EXPECT_TRUE(is_error(vrcGetIntegratorOption("rc", -1, &info), VRC_ERROR_INVALID_ARGUMENT, "out of range"));
  EXPECT_TRUE(is_error(vrcGetIntegratorOption("pt", vrcGetIntegratorOptionCount("pt"), &info),
                       VRC_ERROR_INVALID_ARGUMENT, "out of range"));
  EXPECT_TRUE(is_error(vrcGetIntegratorOption("pm", 0, nullptr), VRC_ERROR_INVALID_ARGUMENT, "info"));
  EXPECT_TRUE(is_error(vrcGetIntegratorOption("nope", 0, &info), VRC_ERROR_INVALID_ARGUMENT, "unknown integrator"));
}

TEST(OptionTables, TheRendererTakesTypesDefaultsAndRangesFromTheTable) {
  for (const std::string& integrator : integrator_names()) {
    Renderer r(test::shared_device(), integrator);
    for (const OptionSpec& s : *option_table(integrator)) {
      ASSERT_EQ(r.is_int_option(s.name), s.type == OptionType::Int) << s.name;
      if (s.type == OptionType::Int) {
        EXPECT_EQ(r.get_int(s.name), int(s.default_value)) << s.name;
        EXPECT_NO_THROW(r.set_int(s.name, int(s.max)));
        if (s.min > -2147483648.0) {
          EXPECT_THROW(r.set_int(s.name, int(s.min) - 1), std::exception) << s.name;
        }
      } else {
        EXPECT_EQ(r.get_float(s.name), float(s.default_value)) << s.name;
        EXPECT_NO_THROW(r.set_float(s.name, float(s.default_value)));
        EXPECT_THROW(r.set_float(s.name, float(s.min) - 1.0f - std::abs(float(s.min))), std::exception) << s.name;
      }
    }
  }
}

TEST(OptionTables, RefusalsPrintTheValueAndTheRangeAndPairsMustBeOrdered) {
  Renderer r(test::shared_device(), "rc");
  // 1e-7 printed as "tolerance = 0.000000 is out of range".
  try {
    r.set_float("tolerance", 1e-7f);
    ADD_FAILURE() << "tolerance 1e-7 accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'tolerance' = 1e-07 is out of range [1e-05, 10]"), std::string::npos) << e.what();
  }
  try {
    r.set_int("record_samples", 0);
    ADD_FAILURE() << "record_samples 0 accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'record_samples' = 0 is out of range [1, 65536]"), std::string::npos) << e.what();
  }
  // min_radius = 1 with max_radius = 1e-38 was accepted; either order of setting them is fine.
  r.set_float("min_radius", 1.0f);
  r.set_float("max_radius", 1e-38f);
  Scene empty;
  empty.camera.width = empty.camera.height = 4;
  r.set_scene(std::make_shared<DeviceScene>(test::shared_device(), empty));
  try {
    r.render();
    ADD_FAILURE() << "min_radius above max_radius rendered";
  } catch (const Error& e) {
    EXPECT_EQ(e.code, VRC_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(e.what()).find("min_radius = 1 is above max_radius = 1e-38"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(check_option_pairs("rc", default_options("rc")));
  EXPECT_THROW(check_option_pairs("rc", {{"min_radius_px", 40}, {"max_radius_px", 32}}), Error);
}

TEST(OptionTables, TypedStructsReadTheRenderersValuesOnce) {
  OptionMap values = default_options("rc");
  values["record_samples_ms"] = 77;
  values["tolerance"] = 0.125;
  const RcOptions o = RcOptions::from(values);
  EXPECT_EQ(o.record_samples_ms, 77);
  EXPECT_EQ(o.tolerance, 0.125);
  EXPECT_EQ(o.march_points, 8);  // the default
  // A name a map lacks keeps the table's default.
  EXPECT_EQ(PmOptions::from({}).photons, 1 << 18);
  EXPECT_EQ(PtOptions::from({{"max_depth", 3}}).max_depth, 3);
}

}  // namespace
}  // namespace vrc
