// Hostile scene files end in a clear message and exit 2, never a crash or a quiet wrong
// answer: JSON nested 100,000 deep inside a value and wrapper materials 20,000 deep (stack
// overflows before), huge values quoted in errors (cut), integers beyond 32 bits (wrapped
// before: "spp": 4294967298 rendered 2 spp), out-of-range filter radii, and unknown keys
// anywhere in the file (warned with the nearest known key, once).
#include <gtest/gtest.h>

#include <functional>

#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

std::string nestedArrays(size_t depth, const std::string& inner = "0.5") {
  return std::string(depth, '[') + inner + std::string(depth, ']');
}

class HostileScene : public ::testing::Test {
 protected:
  // Writes `text` as <dir>/scene.json and renders it.
  ProcessResult renderText(const std::string& text, std::vector<std::string> extra = {}) {
    writeTextFile(scenePath(), text);
    std::vector<std::string> args = {"render", scenePath(), "-o", out(), "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    return runRelief(args, 120);
  }
  ProcessResult renderScene(const json& scene, std::vector<std::string> extra = {}) {
    return renderText(scene.dump(), std::move(extra));
  }
  ProcessResult renderEdited(const std::function<void(json&)>& edit) {
    json scene = smallValidScene();
    edit(scene);
    return renderScene(scene);
  }
  // Exit 2 without a crash, the scene file named, every `expected` in the message, which
  // stays short (no value echoed whole), and no output.
  void expectBadInput(const ProcessResult& r, const std::vector<std::string>& expected) {
    ASSERT_TRUE(r.exited) << "crashed: " << r.describe().substr(0, 400);
    EXPECT_EQ(r.exitCode, 2) << r.describe().substr(0, 400);
    EXPECT_NE(r.err.find(scenePath()), std::string::npos) << r.err.substr(0, 400);
    for (const auto& e : expected)
      EXPECT_NE(r.err.find(e), std::string::npos) << r.err.substr(0, 400);
    EXPECT_LT(r.err.size(), 600u) << r.err.substr(0, 400);
    EXPECT_FALSE(fs::exists(out()));
  }
  std::string scenePath() const { return (dir_ / "scene.json").string(); }
  std::string out() const { return (dir_ / "out.exr").string(); }
  TempDir dir_{"relief-hostile-scene"};
};

// ---- nesting -------------------------------------------------------------------------------

TEST_F(HostileScene, DeeplyNestedColourIsRefused) {
  std::string text = smallValidScene().dump();
  const std::string key = "\"color\":0.5";
  ASSERT_NE(text.find(key), std::string::npos);
  text.replace(text.find(key), key.size(), "\"color\":" + nestedArrays(100000));
  expectBadInput(renderText(text), {"nested deeper than 256 levels"});
}

TEST_F(HostileScene, DeeplyNestedPositionIsRefused) {
  std::string text = smallValidScene().dump();
  const std::string key = "\"size\":4";
  ASSERT_NE(text.find(key), std::string::npos);
  text.replace(text.find(key), key.size(), "\"size\":4,\"position\":" + nestedArrays(100000, "0"));
  expectBadInput(renderText(text), {"nested deeper than 256 levels"});
}

TEST_F(HostileScene, NestingInsideStringsDoesNotCount) {
  // Brackets inside a string (escaped quotes too) are text, not nesting.
  json scene = smallValidScene();
  scene["comment"] = "\\\"" + nestedArrays(1000, "x");
  const ProcessResult r = renderScene(scene);
  EXPECT_EQ(r.exitCode, 0) << r.describe().substr(0, 400);
}

TEST_F(HostileScene, WrapperMaterialsNested20000DeepInlineAreRefused) {
  // {"type": "bump", "material": {"type": "bump", "material": ... {"type": "diffuse"}}}
  std::string text;
  const std::string open = "{\"type\":\"bump\",\"height\":{\"type\":\"noise\"},\"material\":";
  for (int i = 0; i < 20000; ++i) text += open;
  text += "{\"type\":\"diffuse\"}" + std::string(20000, '}');
  json scene = smallValidScene();
  scene["objects"][0]["material"] = "PLACEHOLDER";
  std::string sceneText = scene.dump();
  sceneText.replace(sceneText.find("\"PLACEHOLDER\""), 13, text);
  expectBadInput(renderText(sceneText), {"nested deeper than 256 levels"});
}

TEST_F(HostileScene, WrapperMaterialsChained20000DeepByNameAreRefused) {
  // m0 wraps m1, which wraps m2, ... : shallow JSON, deep material recursion.
  json scene = smallValidScene();
  const int depth = 20000;
  for (int i = 0; i < depth; ++i)
    scene["materials"]["m" + std::to_string(i)] = {{"type", "bump"},
                                                   {"height", {{"type", "noise"}}},
                                                   {"material", "m" + std::to_string(i + 1)}};
  scene["materials"]["m" + std::to_string(depth)] = {{"type", "diffuse"}};
  scene["objects"][0]["material"] = "m0";
  expectBadInput(renderScene(scene), {"materials nested more than 64 levels deep"});
}

TEST_F(HostileScene, WrapperMaterialsWithinTheLimitRender) {
  json scene = smallValidScene();
  for (int i = 0; i < 30; ++i)
    scene["materials"]["m" + std::to_string(i)] = {{"type", "bump"},
                                                   {"height", {{"type", "noise"}}},
                                                   {"material", "m" + std::to_string(i + 1)}};
  scene["materials"]["m30"] = {{"type", "diffuse"}};
  scene["objects"][0]["material"] = "m0";
  const ProcessResult r = renderScene(scene);
  EXPECT_EQ(r.exitCode, 0) << r.describe().substr(0, 400);
}

TEST_F(HostileScene, StudyAndSuiteFilesAreDepthChecked) {
  const std::string deep = "{\"comment\": " + nestedArrays(100000, "1") + "}";
  writeTextFile(dir_ / "study.json", deep);
  ProcessResult r =
      runRelief({"study", (dir_ / "study.json").string(), "-o", (dir_ / "s").string()});
  ASSERT_TRUE(r.exited) << r.describe().substr(0, 400);
  EXPECT_EQ(r.exitCode, 2) << r.describe().substr(0, 400);
  EXPECT_NE(r.err.find("study.json:1: JSON nested deeper than 256 levels"), std::string::npos)
      << r.err.substr(0, 400);
  writeTextFile(dir_ / "suite.json", deep);
  r = runRelief({"regress", (dir_ / "suite.json").string(), "-o", (dir_ / "r").string()});
  ASSERT_TRUE(r.exited) << r.describe().substr(0, 400);
  EXPECT_EQ(r.exitCode, 2) << r.describe().substr(0, 400);
  EXPECT_NE(r.err.find("suite.json:1: JSON nested deeper than 256 levels"), std::string::npos)
      << r.err.substr(0, 400);
}

TEST_F(HostileScene, DeeplyNestedGltfExtrasAreRefused) {
  const std::string gltf =
      "{\"asset\": {\"version\": \"2.0\"}, \"extras\": " + nestedArrays(100000, "1") + "}";
  writeTextFile(dir_ / "deep.gltf", gltf);
  const ProcessResult r =
      runRelief({"render", (dir_ / "deep.gltf").string(), "-o", out(), "--quiet"});
  ASSERT_TRUE(r.exited) << r.describe().substr(0, 400);
  EXPECT_EQ(r.exitCode, 2) << r.describe().substr(0, 400);
  EXPECT_NE(r.err.find("deep.gltf:1: JSON nested deeper than 256 levels"), std::string::npos)
      << r.err.substr(0, 400);
}

// ---- values quoted in messages ------------------------------------------------------------

TEST_F(HostileScene, AHugeValueInAnErrorIsCut) {
  const std::string huge(1 << 20, 'x');
  expectBadInput(renderEdited([&](json& s) { s["materials"]["floor"]["color"] = huge; }),
                 {"materials[\"floor\"]", "expected a number or [r, g, b]", "…"});
  expectBadInput(renderEdited([&](json& s) { s["render"]["integrator"] = json::array({huge}); }),
                 {"render.integrator", "expected a string", "…"});
  expectBadInput(renderEdited([&](json& s) { s["camera"]["position"] = huge; }),
                 {"camera.position", "expected [x, y, z]", "…"});
}

// ---- integers ------------------------------------------------------------------------------

TEST_F(HostileScene, IntegersBeyond32BitsAreOutOfRangeAsGiven) {
  // 4294967298 = 2^32 + 2 (was 2 spp), 2^40 (was "spp 0 is out of range").
  expectBadInput(renderEdited([](json& s) { s["render"]["spp"] = 4294967298ull; }),
                 {"render.spp: 4294967298 is out of range (1..1048576)"});
  expectBadInput(renderEdited([](json& s) { s["render"]["spp"] = 1099511627776ull; }),
                 {"render.spp: 1099511627776 is out of range"});
  expectBadInput(renderEdited([](json& s) { s["render"]["width"] = 4294967328ull; }),
                 {"render.width: 4294967328 is out of range (1..16384)"});
  expectBadInput(renderEdited([](json& s) { s["render"]["max_depth"] = 4294967297ull; }),
                 {"render.max_depth: 4294967297 is out of range"});
  expectBadInput(renderEdited([](json& s) { s["render"]["seed"] = 4294967296ull; }),
                 {"render.seed: 4294967296 is out of range (0..4294967295)"});
  expectBadInput(renderEdited([](json& s) { s["render"]["seed"] = -1; }),
                 {"render.seed: -1 is out of range"});
  expectBadInput(
      renderEdited([](json& s) { s["render"]["dicing_max_triangles"] = 18446744073709551615ull; }),
      {"render.dicing_max_triangles: 18446744073709551615 is out of range"});
  // A plugin's integer parameter and a shape's count go through 64 bits too.
  expectBadInput(renderEdited([](json& s) {
                   s["objects"][0]["type"] = "sphere";
                   s["objects"][0].erase("size");
                   s["objects"][0]["segments"] = 4294967300ull;
                 }),
                 {"segments"});
  // The largest seed is fine.
  const ProcessResult r = renderEdited([](json& s) { s["render"]["seed"] = 4294967295ull; });
  EXPECT_EQ(r.exitCode, 0) << r.describe();
}

// ---- render settings ----------------------------------------------------------------------

TEST_F(HostileScene, FilterRadiusOutOfRangeIsRefused) {
  for (double radius : {0.0, -1.0, 0.25, 16.5, 1e6}) {
    SCOPED_TRACE(radius);
    expectBadInput(renderEdited([&](json& s) { s["render"]["filter_radius"] = radius; }),
                   {"render.filter_radius", "is out of range (0.5..16 pixels)"});
  }
  for (double radius : {0.5, 1.5, 16.0}) {
    const ProcessResult r = renderEdited([&](json& s) { s["render"]["filter_radius"] = radius; });
    EXPECT_EQ(r.exitCode, 0) << radius << ": " << r.describe();
  }
}

// ---- unknown keys --------------------------------------------------------------------------

TEST_F(HostileScene, UnknownKeysAnywhereAreWarnedWithTheNearestKnownKey) {
  const ProcessResult r = renderEdited([](json& s) {
    s["render"]["sppp"] = 4;
    s["camera"]["fvo"] = 30;
    s["lights"][0]["intensty"] = 3;
    s["objects"][0]["positon"] = {0, 1, 0};
    s["objects"].push_back({{"type", "sphere"}, {"radius", 0.5}, {"segmnets", 8}});
    s["materials"]["floor"]["colour"] = 0.3;
    s["materials"]["floor"]["relief"] = {{"height", {{"type", "noise"}}}, {"scael", 0.1}};
    s["objectz"] = json::array();
    s["comment"] = "comments are allowed everywhere";
    s["render"]["comment"] = "here too";
  });
  EXPECT_EQ(r.exitCode, 0) << r.describe();
  const std::string file = scenePath();
  for (const std::string& expected :
       {file + ": render: unknown key 'sppp' (did you mean 'spp'?)",
        file + ": camera: unknown key 'fvo' (did you mean 'fov'?)",
        file + ": lights[0]: unknown key 'intensty' (did you mean 'intensity'?)",
        file + ": objects[0]: unknown key 'positon' (did you mean 'position'?)",
        file + ": objects[1]: unknown key 'segmnets' (did you mean 'segments'?)",
        file + ": top level: unknown key 'objectz' (did you mean 'objects'?)",
        std::string("ignores the key 'colour' (did you mean 'color'?)"),
        std::string("unknown key 'scael' (did you mean 'scale'?)")})
    EXPECT_NE(r.err.find(expected), std::string::npos) << expected << "\n" << r.err;
  EXPECT_EQ(r.err.find("comment"), std::string::npos) << r.err;
  // Once each.
  size_t count = 0;
  for (size_t at = 0; (at = r.err.find("'positon'", at)) != std::string::npos; ++at) ++count;
  EXPECT_EQ(count, 1u) << r.err;
}

TEST_F(HostileScene, KnownKeysOfEveryLightAndShapeAreNotWarned) {
  json scene = smallValidScene();
  scene["render"] = {{"width", 16},
                     {"height", 16},
                     {"spp", 1},
                     {"integrator", "path"},
                     {"max_depth", 4},
                     {"filter", "gaussian"},
                     {"filter_radius", 1.5},
                     {"seed", 3},
                     {"dicing_rate", 1.0},
                     {"hybrid_dicing_rate", 4.0},
                     {"dicing_max_depth", 12},
                     {"dicing_max_triangles", 100000},
                     {"shadow_terminator", "hanika"},
                     {"relief", "none"}};
  scene["camera"]["up"] = {0, 1, 0};
  scene["camera"]["fov"] = 40;
  scene["lights"] =
      json::array({{{"type", "point"}, {"position", {0, 3, 0}}, {"intensity", 10}},
                   {{"type", "directional"}, {"direction", {0, -1, 0}}, {"irradiance", 1}},
                   {{"type", "sphere"}, {"center", {0, 3, 0}}, {"radius", 0.2}, {"radiance", 1}},
                   {{"type", "quad"},
                    {"corner", {0, 3, 0}},
                    {"edge1", {1, 0, 0}},
                    {"edge2", {0, 0, 1}},
                    {"radiance", 1},
                    {"two_sided", true}},
                   {{"type", "environment"}, {"radiance", 0.1}, {"scale", 1}, {"rotation", 0}}});
  scene["objects"] =
      json::array({{{"type", "plane"},
                    {"size", 4},
                    {"subdivisions", 2},
                    {"uv_scale", 1},
                    {"material", "floor"},
                    {"position", {0, 0, 0}},
                    {"rotation", {0, 0, 0}},
                    {"scale", 1}},
                   {{"type", "sphere"},
                    {"radius", 0.5},
                    {"segments", 8},
                    {"rings", 4},
                    {"matrix", {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0.5, 0, 1}}}});
  const ProcessResult r = renderScene(scene);
  EXPECT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_EQ(r.err.find("unknown key"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace relief::test
