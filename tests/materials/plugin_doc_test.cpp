// `relief plugins --doc NAME`: the table a plugin exports, printed from the plugin itself
// (formatPluginDoc, called directly here), and the command's exit status and messages.
#include "plugins/plugin_doc.h"

#include <gtest/gtest.h>
#include <relief/plugin.h>

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

#include "support/bsdf_harness.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

const char* const kShippedPlugins[] = {"bump",     "conductor", "dielectric", "diffuse", "emissive",
                                       "gltf_pbr", "normalmap", "parallax",   "plastic", "pom"};

// A table row as formatPluginDoc prints it: "| `name` | ...".
std::string rowOf(const std::string& name) {
  return "| `" + name + "` |";
}

TEST(PluginDoc, FormatsEveryGroupAndTheExample) {
  static const ParamDoc own[] = {{"color", "colour", "0.5", "albedo | clamped"}};
  static const ParamDoc shared[] = {{"leak_guard", "bool", "true", "no leaks"}};
  static const ParamGroup groups[] = {paramGroup("", own), paramGroup("shared fixes", shared)};
  const PluginInfo info{kPluginApiVersion, "toy",  "a toy", nullptr,
                        nullptr,           groups, 2,       "{\"materials\": {}}"};
  const std::string doc = formatPluginDoc(info);
  EXPECT_EQ(doc.rfind("toy — a toy\n", 0), 0u) << doc;
  EXPECT_NE(doc.find("parameters:\n"), std::string::npos) << doc;
  EXPECT_NE(doc.find("shared fixes:\n"), std::string::npos) << doc;
  EXPECT_NE(doc.find("| `color` | colour | 0.5 | albedo \\| clamped |"), std::string::npos) << doc;
  EXPECT_NE(doc.find(rowOf("leak_guard")), std::string::npos) << doc;
  EXPECT_NE(doc.find("scene example:\n\n{\"materials\": {}}"), std::string::npos) << doc;
  EXPECT_EQ(parameterNames(info), (std::vector<std::string>{"color", "leak_guard"}));
}

TEST(PluginDoc, CommandListsEveryParameterOfEveryShippedPlugin) {
  for (const char* name : kShippedPlugins) {
    const PluginInfo& info = loadBuiltPlugin(name);
    const ProcessResult r = runRelief({"plugins", "--doc", name});
    ASSERT_TRUE(r.exited && r.exitCode == 0) << name << ": " << r.describe();
    EXPECT_EQ(r.out, formatPluginDoc(info)) << name;
    for (const auto& param : parameterNames(info))
      EXPECT_NE(r.out.find(rowOf(param)), std::string::npos) << name << " lacks " << param;
    EXPECT_NE(r.out.find(info.example), std::string::npos) << name;
  }
}

TEST(PluginDoc, UnknownNameExits2NamingIt) {
  const ProcessResult r = runRelief({"plugins", "--doc", "no_such_material"});
  ASSERT_TRUE(r.exited) << r.describe();
  EXPECT_EQ(r.exitCode, 2) << r.describe();
  EXPECT_NE(r.err.find("unknown material plugin 'no_such_material'"), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "");
}

TEST(PluginDoc, ListingStillShowsEveryPlugin) {
  const ProcessResult r = runRelief({"plugins"});
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  for (const char* name : kShippedPlugins) {
    const PluginInfo& info = loadBuiltPlugin(name);
    EXPECT_NE(r.out.find(info.summary), std::string::npos) << name << ":\n" << r.out;
  }
}

// The name is the module's file name: a plugin copied under another name is refused, since the
// name it was built with (RELIEF_PLUGIN_NAME) no longer matches what scenes would write.
TEST(PluginDoc, RenamedModuleIsRefused) {
  TempDir dir("relief-plugin-name");
  std::filesystem::copy_file(std::string(RELIEF_TEST_PLUGIN_DIR) + "/diffuse.so", dir / "matte.so");
  ScopedEnv path("RELIEF_PLUGIN_PATH", dir.path().string());
  const ProcessResult r = runRelief({"plugins", "--doc", "matte"});
  ASSERT_TRUE(r.exited) << r.describe();
  EXPECT_EQ(r.exitCode, 2) << r.describe();
  EXPECT_NE(r.err.find("registers itself as 'diffuse', not 'matte'"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace relief::test
