// Bad input must fail cleanly: exit status 2, a message on stderr that names the file (and
// the line, for JSON syntax errors) or the offending option, no crash, and an output file
// that already exists left exactly as it was (no half-written or deleted image, no stray
// temporary beside it).
#include "support/bad_input.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>

#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

const char kUntouched[] = "these bytes must survive a failed render\n";

class BadInput : public ::testing::TestWithParam<BadInputCase> {};

TEST_P(BadInput, ExitsTwoWithAMessageAndLeavesTheOutputAlone) {
  expectCleanFailure(GetParam(), "relief-bad-input", kUntouched);
}

// Writes smallValidScene() with `edit` applied to <dir>/scene.json; returns its path.
std::string sceneWith(const TempDir& dir, const std::function<void(json&)>& edit) {
  json scene = smallValidScene();
  edit(scene);
  return writeSceneFile(dir / "scene.json", scene);
}

std::vector<std::string> renderArgs(const std::string& scene, std::vector<std::string> extra = {}) {
  std::vector<std::string> args = {"render", scene, "-o", "{out}", "--quiet"};
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

// A triangle pair whose vertex 2 has a NaN coordinate.
GltfMeshData nanMesh() {
  GltfMeshData m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, std::numeric_limits<float>::quiet_NaN(), 0}, {0, 1, 0}};
  m.indices = {0, 1, 2, 0, 2, 3};
  return m;
}

// Three triangles on the edge between vertices 0 and 1 (a fin): not a 2-manifold.
GltfMeshData nonManifoldMesh() {
  GltfMeshData m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0.5f, 1, 0}, {0.5f, -1, 0}, {0.5f, 0, 1}};
  m.indices = {0, 1, 2, 1, 0, 3, 0, 1, 4};
  return m;
}

// Scene files that cannot be read or hold what relief cannot render.
std::vector<BadInputCase> sceneFileCases() {
  std::vector<BadInputCase> c;
  c.push_back({"MissingSceneFile",
               [](const TempDir& d) { return renderArgs((d / "no_such_scene.json").string()); },
               {"{dir}/no_such_scene.json"}});
  c.push_back({"InvalidJson",
               [](const TempDir& d) {
                 // The stray comma on line 4 is the error.
                 writeTextFile(d / "broken.json",
                               "{\n  \"render\": {\"width\": 16},\n  \"objects\": [\n    "
                               "{\"type\": \"plane\"},,\n  ]\n}\n");
                 return renderArgs((d / "broken.json").string());
               },
               {"{dir}/broken.json:4:", "invalid JSON"}});
  c.push_back({"UnknownPlugin",
               [](const TempDir& d) {
                 return renderArgs(sceneWith(
                     d, [](json& s) { s["materials"]["floor"]["type"] = "nosuchplugin"; }));
               },
               {"nosuchplugin", "{dir}/scene.json"}});
  c.push_back({"MissingTexture",
               [](const TempDir& d) {
                 return renderArgs(sceneWith(d, [](json& s) {
                   s["materials"]["floor"]["color"] = {{"texture", "nope.png"}};
                 }));
               },
               {"nope.png", "{dir}/scene.json"}});
  c.push_back({"GltfWithNanPosition",
               [](const TempDir& d) {
                 writeGltf(d / "nan.gltf", nanMesh(), false);
                 return renderArgs((d / "nan.gltf").string());
               },
               {"{dir}/nan.gltf", "not finite"}});
  c.push_back({"SceneReferencingGltfWithNanPosition",
               [](const TempDir& d) {
                 writeGltf(d / "nan.glb", nanMesh(), true);
                 return renderArgs(sceneWith(d, [](json& s) {
                   s["objects"].push_back({{"type", "gltf"}, {"file", "nan.glb"}});
                 }));
               },
               {"{dir}/nan.glb", "not finite"}});
  c.push_back({"NonManifoldGltf",
               [](const TempDir& d) {
                 writeGltf(d / "fin.glb", nonManifoldMesh(), true);
                 return renderArgs((d / "fin.glb").string());
               },
               {"{dir}/fin.glb", "non-manifold"}});
  return c;
}

// Options and settings out of their range.
std::vector<BadInputCase> settingCases() {
  std::vector<BadInputCase> c;
  c.push_back({"AbsurdResolution",
               [](const TempDir& d) {
                 return renderArgs(sceneWith(d, [](json&) {}), {"--res", "100000x100000"});
               },
               {"100000x100000", "{dir}/scene.json"}});
  c.push_back({"ZeroWidth",
               [](const TempDir& d) {
                 return renderArgs(sceneWith(d, [](json&) {}), {"--res", "0x10"});
               },
               {"0x10", "out of range"}});
  c.push_back({"MalformedResolution",
               [](const TempDir& d) {
                 return renderArgs(sceneWith(d, [](json&) {}), {"--res", "abc"});
               },
               {"--res", "abc"}});
  c.push_back({"ResolutionWithTrailingGarbage",
               [](const TempDir& d) {
                 return renderArgs(sceneWith(d, [](json&) {}), {"--res", "16x16x3"});
               },
               {"--res", "16x16x3"}});
  c.push_back({"UnknownIntegratorOption",
               [](const TempDir& d) {
                 return renderArgs(sceneWith(d, [](json&) {}), {"--integrator", "bidir"});
               },
               {"--integrator", "bidir"}});
  c.push_back({"UnknownIntegratorInScene",
               [](const TempDir& d) {
                 return renderArgs(
                     sceneWith(d, [](json& s) { s["render"]["integrator"] = "bidir"; }));
               },
               {"bidir", "{dir}/scene.json"}});
  c.push_back({"UnknownOutputExtension",
               [](const TempDir& d) { return renderArgs(sceneWith(d, [](json&) {})); },
               {"{dir}/out.bmp", ".bmp"},
               "out.bmp"});
  c.push_back({"NegativeSpp",
               [](const TempDir& d) {
                 return renderArgs(sceneWith(d, [](json&) {}), {"--spp", "-1"});
               },
               {"spp", "-1"}});
  c.push_back({"ZeroSpp",
               [](const TempDir& d) {
                 return renderArgs(sceneWith(d, [](json&) {}), {"--spp", "0"});
               },
               {"spp"}});
  c.push_back({"ZeroMaxDepth",
               [](const TempDir& d) {
                 return renderArgs(sceneWith(d, [](json&) {}), {"--max-depth", "0"});
               },
               {"max_depth"}});
  c.push_back({"NegativeDicingRate",
               [](const TempDir& d) {
                 return renderArgs(sceneWith(d, [](json&) {}), {"--dicing-rate", "-1"});
               },
               {"dicing rate"}});
  c.push_back({"NegativeThreads",
               [](const TempDir& d) {
                 return renderArgs(sceneWith(d, [](json&) {}), {"--threads", "-2"});
               },
               {"--threads"}});
  c.push_back({"UnknownReliefMethod",
               [](const TempDir& d) {
                 return renderArgs(sceneWith(d, [](json&) {}), {"--relief", "sculpt"});
               },
               {"sculpt"}});
  c.push_back(
      {"UnknownOption",
       [](const TempDir& d) { return renderArgs(sceneWith(d, [](json&) {}), {"--frobnicate"}); },
       {"--frobnicate"}});
  return c;
}

// Paths that are not what they should be, and scenes missing what a render needs.
std::vector<BadInputCase> pathAndContentCases() {
  std::vector<BadInputCase> c;
  c.push_back({"MissingOutputFolder",
               [](const TempDir& d) {
                 return std::vector<std::string>{"render", sceneWith(d, [](json&) {}), "-o",
                                                 (d / "no_such_folder" / "x.exr").string(),
                                                 "--quiet"};
               },
               {"{dir}/no_such_folder"}});
  c.push_back({"SceneIsAFolder",
               [](const TempDir& d) {
                 fs::create_directory(d / "folder.json");
                 return renderArgs((d / "folder.json").string());
               },
               {"{dir}/folder.json"}});
  c.push_back({"NoObjects",
               [](const TempDir& d) {
                 return renderArgs(sceneWith(d, [](json& s) { s.erase("objects"); }));
               },
               {"{dir}/scene.json", "objects"}});
  c.push_back({"NonFiniteNumber",
               [](const TempDir& d) {
                 // 1e999 is valid JSON syntax but overflows to infinity.
                 writeTextFile(d / "inf.json",
                               substitute(smallValidScene().dump(2), "\"intensity\": 10",
                                          "\"intensity\": 1e999"));
                 return renderArgs((d / "inf.json").string());
               },
               {"{dir}/inf.json", "1e999"}});
  return c;
}

std::vector<BadInputCase> cases() {
  std::vector<BadInputCase> all;
  for (auto group : {sceneFileCases, settingCases, pathAndContentCases})
    for (BadInputCase& c : group()) all.push_back(std::move(c));
  return all;
}

INSTANTIATE_TEST_SUITE_P(Cli, BadInput, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<BadInputCase>& info) {
                           return info.param.name;
                         });

// The valid scene itself renders: the failures above come from what each case broke.
TEST(BadInputBaseline, ValidSceneRenders) {
  TempDir dir("relief-bad-input");
  const std::string scene = writeSceneFile(dir / "scene.json", smallValidScene());
  const ProcessResult r = runRelief({"render", scene, "-o", (dir / "ok.exr").string(), "--quiet"});
  EXPECT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  EXPECT_TRUE(fs::exists(dir / "ok.exr"));
}

TEST(CliUsage, HelpAndVersionExitZero) {
  const ProcessResult help = runRelief({"render", "--help"});
  EXPECT_TRUE(help.exited && help.exitCode == 0) << help.describe();
  EXPECT_NE(help.out.find("--spp"), std::string::npos) << help.describe();
  EXPECT_NE(help.out.find("--output"), std::string::npos) << help.describe();

  const ProcessResult version = runRelief({"--version"});
  EXPECT_TRUE(version.exited && version.exitCode == 0) << version.describe();
  EXPECT_NE(version.out.find(std::string("relief ") + RELIEF_VERSION), std::string::npos)
      << version.describe();
}

TEST(CliUsage, NoSubcommandOrUnknownSubcommandExitsTwo) {
  const ProcessResult none = runRelief({});
  EXPECT_TRUE(none.exited && none.exitCode == 2) << none.describe();
  const ProcessResult unknown = runRelief({"paint"});
  EXPECT_TRUE(unknown.exited && unknown.exitCode == 2) << unknown.describe();
}

}  // namespace
}  // namespace relief::test
