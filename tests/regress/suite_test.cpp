// Suite files: the shipped quick and nightly suites cover every material plugin, both
// integrators, every relief method and the flagship scene, and their references are present
// and current; settings resolve case > suite defaults > scene > relief defaults; patches merge;
// includes, filters and the strict key checks behave.
#include "regress/suite.h"

#include <gtest/gtest.h>

#include <set>

#include "core/error.h"
#include "regress/reference.h"
#include "regress/regress_helpers.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using namespace relief::regress;
using nlohmann::json;
namespace fs = std::filesystem;

// Every "type" inside a material spec: the plugin, wrapped materials, and (harmlessly) height
// field and texture types.
void collectMaterialTypes(const json& j, std::set<std::string>& types) {
  if (j.is_object()) {
    if (j.contains("type") && j["type"].is_string()) types.insert(j["type"].get<std::string>());
    for (const auto& [k, v] : j.items()) collectMaterialTypes(v, types);
  } else if (j.is_array()) {
    for (const auto& v : j) collectMaterialTypes(v, types);
  }
}

TEST(RegressSuite, ShippedQuickSuiteCoversEveryPluginIntegratorAndReliefMethod) {
  const Suite suite = loadSuite(sourcePath("tests/regression/suite.json"));
  EXPECT_EQ(suite.name, "quick");
  std::set<std::string> materials, integrators, reliefs;
  bool flagship = false;
  for (const auto& c : suite.cases) {
    // Bound to a name: items() of the temporary value() returns would dangle in the loop.
    const json caseMaterials = c.scene.value("materials", json::object());
    for (const auto& [name, m] : caseMaterials.items()) collectMaterialTypes(m, materials);
    // The relief methods draw with the wrapper plugins.
    if (c.relief == "bump" || c.relief == "hybrid") materials.insert("bump");
    if (c.relief == "normal") materials.insert("normalmap");
    if (c.relief == "parallax" || c.relief == "pom") materials.insert(c.relief);
    integrators.insert(c.integrator);
    reliefs.insert(c.relief);
    flagship = flagship || c.sceneLabel.find("scenes/flagship.json") != std::string::npos;
    EXPECT_LE(c.width * c.height, 96 * 96) << c.name << ": the quick suite stays small";
  }
  // Every plugin in materials/.
  for (const auto& entry : fs::directory_iterator(sourcePath("materials"))) {
    if (entry.path().extension() != ".cpp") continue;
    EXPECT_TRUE(materials.count(entry.path().stem().string()))
        << "no quick case uses the '" << entry.path().stem().string() << "' plugin";
  }
  EXPECT_EQ(integrators, (std::set<std::string>{"path", "whitted"}));
  std::set<std::string> every;
  for (ReliefMethod m : allReliefMethods()) every.insert(reliefMethodName(m));
  EXPECT_EQ(reliefs, every);
  EXPECT_TRUE(flagship);
  bool absolute = false;
  for (const auto& c : suite.cases) absolute |= c.tolerance.mode == Tolerance::Mode::Absolute;
  EXPECT_TRUE(absolute) << "one case shows the idiff-style mode";
}

TEST(RegressSuite, NightlyIncludesTheQuickSuiteAndAddsLargerRenders) {
  const Suite quick = loadSuite(sourcePath("tests/regression/suite.json"));
  const Suite nightly = loadSuite(sourcePath("tests/regression/nightly.json"));
  EXPECT_EQ(nightly.name, "nightly");
  ASSERT_GT(nightly.cases.size(), quick.cases.size());
  for (size_t i = 0; i < quick.cases.size(); ++i) {
    EXPECT_EQ(nightly.cases[i].name, quick.cases[i].name);
    EXPECT_EQ(nightly.cases[i].hash, quick.cases[i].hash);
  }
  for (size_t i = quick.cases.size(); i < nightly.cases.size(); ++i)
    EXPECT_GT(nightly.cases[i].width * nightly.cases[i].height, 96 * 96) << nightly.cases[i].name;
}

TEST(RegressSuite, ShippedReferencesArePresentAndCurrent) {
  // A scene or setting changed without `relief regress SUITE --update --filter NAME`: this
  // names the case (the regression run would fail it too, less directly).
  const std::string refs = sourcePath("tests/regression/references");
  const Suite nightly = loadSuite(sourcePath("tests/regression/nightly.json"));
  uintmax_t bytes = 0;
  for (const auto& c : nightly.cases) {
    const auto ref = loadReference(refs, c.name);
    ASSERT_TRUE(ref.has_value()) << c.name << ": no reference in " << refs;
    EXPECT_EQ(referenceMismatch(c, *ref), "") << c.name;
    EXPECT_EQ(ref->info.value("scene_hash", ""), c.hash)
        << c.name << ": the scene changed since its reference was made";
    // A noise-free case (absolute mode, e.g. Whitted with a point light) has no variance.
    if (c.tolerance.mode != Tolerance::Mode::Absolute)
      EXPECT_GT(ref->data.filmToReplicaVariance, 0) << c.name;
  }
  for (const auto& entry : fs::directory_iterator(refs)) bytes += entry.file_size();
  // 26 references (quick and nightly cases), 3.2 MB in all: a few MB in git.
  EXPECT_LT(bytes, 4u << 20) << "references stay small in git";
}

class RegressSuiteFiles : public ::testing::Test {
 protected:
  TempDir dir_{"relief-suite"};
  std::string write(const json& suite, const std::string& name = "suite.json") {
    return writeSceneFile(dir_ / name, suite);
  }
  std::string loadError(const json& suite) {
    try {
      loadSuite(write(suite));
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
};

TEST_F(RegressSuiteFiles, SettingsResolveCaseOverDefaultsOverSceneOverRelief) {
  json suite = tinySuite();
  suite["scenes"]["studio"]["render"] = {{"width", 50}, {"height", 40}, {"spp", 4}, {"seed", 3}};
  suite["defaults"] = {{"spp", 6}, {"replicas", 4}};
  suite["cases"][1]["res"] = "20x10";
  suite["cases"][1]["seed"] = 9;
  const Suite s = loadSuite(write(suite));
  ASSERT_EQ(s.cases.size(), 2u);
  const RegressionCase &a = s.cases[0], &b = s.cases[1];
  EXPECT_EQ(a.width, 50);  // the scene's
  EXPECT_EQ(a.height, 40);
  EXPECT_EQ(a.spp, 6);  // the suite's defaults
  EXPECT_EQ(a.seed, 3u);
  EXPECT_EQ(a.replicas, 4);
  EXPECT_EQ(a.integrator, "path");  // relief's default
  EXPECT_EQ(a.relief, "none");
  EXPECT_EQ(b.width, 20);  // the case's own
  EXPECT_EQ(b.height, 10);
  EXPECT_EQ(b.seed, 9u);
  EXPECT_EQ(b.integrator, "whitted");
  // The seed is not part of what a reference depends on; the settings are.
  EXPECT_EQ(a.settings().count("seed"), 0u);
  EXPECT_NE(a.hash, b.hash);
  const Scene scene = b.load(b.seed);
  EXPECT_EQ(scene.render.width, 20);
  EXPECT_EQ(scene.render.spp, 6);
  EXPECT_EQ(scene.render.integrator, "whitted");
}

TEST_F(RegressSuiteFiles, PatchesMergeAndChangeTheHash) {
  json suite = tinySuite();
  suite["cases"][1]["patch"] = {
      {"materials", {{"ball", {{"type", "plastic"}, {"roughness", 0.2}}}}}};
  const Suite s = loadSuite(write(suite));
  const json& ball = s.cases[1].scene["materials"]["ball"];
  EXPECT_EQ(ball["type"], "plastic");
  EXPECT_EQ(ball["roughness"], 0.2);
  EXPECT_EQ(ball["color"], json({0.7, 0.3, 0.2})) << "merged, not replaced";
  EXPECT_EQ(s.cases[0].scene["materials"]["ball"]["type"], "diffuse");
  // A null deletes a key (RFC 7386).
  suite["cases"][1]["patch"]["materials"]["ball"]["color"] = nullptr;
  const Suite t = loadSuite(write(suite));
  EXPECT_FALSE(t.cases[1].scene["materials"]["ball"].contains("color"));
  EXPECT_NE(t.cases[1].hash, s.cases[1].hash);
}

TEST_F(RegressSuiteFiles, SceneFilesResolveRelativeToTheSuiteAndTheirFilesAreHashed) {
  fs::create_directories(dir_ / "scenes");
  json scene = tinySuite()["scenes"]["studio"];
  scene["materials"]["floor"]["color"] = {{"texture", "floor.png"}};
  writeSceneFile(dir_ / "scenes" / "studio.json", scene);
  writeTextFile(dir_ / "scenes" / "floor.png", "not really a png");
  json suite = tinySuite();
  suite.erase("scenes");
  suite["cases"] = {{{"name", "from-file"}, {"scene", "scenes/studio.json"}}};
  const Suite a = loadSuite(write(suite));
  EXPECT_EQ(a.cases[0].sceneBaseDir, (dir_ / "scenes").string());
  writeTextFile(dir_ / "scenes" / "floor.png", "another texture");
  const Suite b = loadSuite(write(suite));
  EXPECT_NE(a.cases[0].hash, b.cases[0].hash) << "an edited texture is a changed scene";
}

TEST_F(RegressSuiteFiles, IncludesComeFirstAndCyclesAreErrors) {
  write(tinySuite(), "base.json");
  const json top = {{"name", "top"},
                    {"include", {"base.json"}},
                    {"defaults", {{"res", "16x16"}, {"spp", 4}, {"replicas", 4}}},
                    {"scenes", {{"s", tinySuite()["scenes"]["studio"]}}},
                    {"cases", {{{"name", "extra"}, {"scene", "s"}}}}};
  const Suite s = loadSuite(write(top));
  ASSERT_EQ(s.cases.size(), 3u);
  EXPECT_EQ(s.cases[0].name, "ball-path");
  EXPECT_EQ(s.cases[0].spp, 8) << "included cases keep their own suite's defaults";
  EXPECT_EQ(s.cases[2].name, "extra");
  EXPECT_EQ(s.cases[2].spp, 4);

  json loop = {{"include", {"suite.json"}}, {"cases", json::array()}};
  EXPECT_NE(loadError(loop).find("includes itself"), std::string::npos) << loadError(loop);
}

TEST_F(RegressSuiteFiles, StrictKeysAndRanges) {
  json suite = tinySuite();
  suite["defualts"] = json::object();
  EXPECT_NE(loadError(suite).find("unknown key \"defualts\""), std::string::npos);
  suite = tinySuite();
  suite["tolerance"] = {{"mode", "fuzzy"}};
  EXPECT_NE(loadError(suite).find("\"mode\" must be \"statistical\" or \"absolute\""),
            std::string::npos);
  suite = tinySuite();
  suite["cases"][0]["tolerance"] = {{"pass_fraction", 1.5}};
  EXPECT_NE(loadError(suite).find("\"pass_fraction\" must be in [0, 1]"), std::string::npos)
      << loadError(suite);
  suite = tinySuite();
  suite["cases"][0]["spp"] = 1;
  EXPECT_NE(loadError(suite).find("\"spp\" must be in [2,"), std::string::npos) << loadError(suite);
  suite = tinySuite();
  suite["cases"][0]["name"] = "../escape";
  EXPECT_NE(loadError(suite).find("names use letters"), std::string::npos);
  suite = tinySuite();
  suite["cases"][0]["res"] = "96";
  EXPECT_NE(loadError(suite).find("\"res\" must be WxH"), std::string::npos);
  suite = tinySuite();
  suite["cases"][0]["relief"] = "sculpt";
  EXPECT_NE(loadError(suite).find("unknown relief method 'sculpt'"), std::string::npos);

  // Tolerance values reach the case.
  suite = tinySuite();
  suite["tolerance"] = {{"alpha", 1e-3}, {"tiles", 4}};
  suite["cases"][0]["tolerance"] = {{"mode", "absolute"}, {"fail", 0.02}, {"failpercent", 1.5}};
  const Suite s = loadSuite(write(suite));
  EXPECT_EQ(s.cases[0].tolerance.mode, Tolerance::Mode::Absolute);
  EXPECT_EQ(s.cases[0].tolerance.fail, 0.02);
  EXPECT_EQ(s.cases[0].tolerance.failPercent, 1.5);
  EXPECT_EQ(s.cases[0].tolerance.alpha, 1e-3) << "the suite's tolerance under the case's";
  EXPECT_EQ(s.cases[1].tolerance.tiles, 4);
  EXPECT_EQ(s.cases[1].tolerance.mode, Tolerance::Mode::Statistical);
}

TEST(RegressSuite, FiltersAreCommaSeparatedShellPatterns) {
  EXPECT_TRUE(matchesFilter("diffuse-path", ""));
  EXPECT_TRUE(matchesFilter("diffuse-path", "diffuse-*"));
  EXPECT_TRUE(matchesFilter("flagship-bump", "diffuse-*,flagship-b*"));
  EXPECT_FALSE(matchesFilter("flagship-none", "diffuse-*,flagship-b*"));
  EXPECT_TRUE(matchesFilter("plastic-whitted", "*-whitted"));
  EXPECT_FALSE(matchesFilter("plastic-whitted", "plastic"));
}

}  // namespace
}  // namespace relief::test
