// study/study_plan: a study file becomes the right runs (every combination, inapplicable
// settings dropped, duplicates merged, grouped by scene variant), each run's scene variant
// changes exactly what its axes say (amplitude, frequency, camera elevation, bump step), and
// bad study files are refused with a message naming the file and the problem.
#include "study/study_plan.h"

#include <gtest/gtest.h>

#include <cmath>
#include <glm/glm.hpp>
#include <map>
#include <set>

#include "core/error.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;

json reliefScene() {
  return json{
      {"render", {{"width", 320}, {"height", 200}, {"spp", 8}}},
      {"camera", {{"position", {0, 1, 4}}, {"look_at", {0, 0.5, 0}}, {"fov", 40}}},
      {"materials",
       {{"floor", {{"type", "diffuse"}, {"relief", {{"height", "tiles.png"}, {"scale", 0.05}}}}},
        {"ball",
         {{"type", "diffuse"},
          {"relief", {{"height", {{"type", "bumps"}, {"frequency", 10}}}, {"scale", 0.1}}}}}}},
      {"objects",
       {{{"type", "plane"}, {"material", "floor"}},
        {{"type", "sphere"},
         {"material",
          {{"type", "diffuse"},
           {"relief", {{"height", {{"type", "noise"}, {"frequency", 3}}}, {"scale", 0.2}}}}}}}}};
}

class StudyPlanTest : public ::testing::Test {
 protected:
  void SetUp() override { writeSceneFile(dir_ / "scene.json", reliefScene()); }
  std::string writeStudy(const json& study) { return writeSceneFile(dir_ / "study.json", study); }
  std::string message(const json& study) {
    try {
      loadStudy(writeStudy(study), false);
    } catch (const InputError& e) {
      return e.what();
    }
    return "(no error)";
  }
  TempDir dir_{"relief-study-plan"};
};

TEST_F(StudyPlanTest, EveryCombinationOnceWithInapplicableAxesDropped) {
  const std::string path = writeStudy({{"scene", "scene.json"},
                                       {"axes",
                                        {{"method", {"none", "bump", "displacement"}},
                                         {"dicing_rate", {1, 2}},
                                         {"step", {0.001, 0.01}},
                                         {"amplitude", {1, 2}}}}});
  const StudyPlan plan = loadStudy(path, false);
  // Per amplitude: none once, bump once per step, displacement once per rate = 5.
  ASSERT_EQ(plan.runs.size(), 10u);
  std::set<std::string> keys;
  for (const auto& run : plan.runs) {
    keys.insert(run.key(plan));
    EXPECT_EQ(run.spp, 8) << "the scene's spp when spp is not swept";
    EXPECT_EQ(run.dicingRate.has_value(), run.method == "displacement") << run.key(plan);
    EXPECT_EQ(run.step.has_value(), run.method == "bump") << run.key(plan);
  }
  EXPECT_EQ(keys.size(), plan.runs.size()) << "keys are unique";
  // Grouped by scene variant, so each reference is rendered once.
  std::set<std::string> finished;
  std::string current;
  for (const auto& run : plan.runs) {
    if (run.sceneKey(plan) != current) {
      EXPECT_FALSE(finished.count(run.sceneKey(plan))) << run.sceneKey(plan) << " comes back";
      if (!current.empty()) finished.insert(current);
      current = run.sceneKey(plan);
    }
  }
  EXPECT_EQ(plan.sweptAxes,
            (std::vector<std::string>{"method", "dicing_rate", "step", "amplitude"}));
}

TEST_F(StudyPlanTest, QuickMergesOverTheFullStudyAndListedRunsAreKeptAsListed) {
  const json study = {{"scene", "scene.json"},
                      {"render", {{"res", "200x100"}, {"spp", 32}}},
                      {"reference", {{"spp", 512}}},
                      {"axes", {{"method", {"bump", "normal"}}, {"spp", {16, 64}}}},
                      {"quick", {{"render", {{"res", "32x16"}}}, {"axes", {{"spp", {2}}}}}}};
  const std::string path = writeStudy(study);
  const StudyPlan full = loadStudy(path, false), quick = loadStudy(path, true);
  EXPECT_EQ(full.runs.size(), 4u);
  EXPECT_EQ(quick.runs.size(), 2u);
  EXPECT_EQ(*full.render.width, 200);
  EXPECT_EQ(*quick.render.width, 32);
  EXPECT_EQ(quick.reference.spp, 512) << "keys the quick variant does not name are kept";
  EXPECT_NE(full.fingerprint(), quick.fingerprint());

  json listed = study;
  listed["runs"] = {{{"method", "bump"}, {"spp", 4}}, {{"method", "displacement"}}};
  const StudyPlan plan = loadStudy(writeStudy(listed), false);
  ASSERT_EQ(plan.runs.size(), 2u);
  EXPECT_EQ(plan.runs[0].key(plan), "bump_spp4_base");
  EXPECT_EQ(plan.runs[1].spp, 32) << "the study's render spp";
}

TEST_F(StudyPlanTest, SceneAndFixAxes) {
  json other = reliefScene();
  other["render"]["spp"] = 3;
  writeSceneFile(dir_ / "other.json", other);
  const std::string path =
      writeStudy({{"fixes",
                   {{"off", json::object()},
                    {"flip", {{"relief", {{"bump", {{"flip", true}}}}}, {"methods", {"bump"}}}},
                    {"soft", {{"render", {{"max_depth", 2}}}}}}},
                  {"axes",
                   {{"scene", {"scene.json", "other.json"}},
                    {"method", {"bump", "displacement"}},
                    {"fix", {"off", "flip", "soft"}}}}});
  const StudyPlan plan = loadStudy(path, false);
  ASSERT_EQ(plan.scenes.size(), 2u);
  // Per scene: bump × 3 fixes; displacement × (off, soft) and its "flip" run has no fix (not
  // applicable) = 3 + 3 = 6.
  ASSERT_EQ(plan.runs.size(), 12u);
  int withoutFix = 0;
  for (const auto& run : plan.runs) {
    EXPECT_EQ(run.spp, run.scene == 1 ? 3 : 8) << "each scene's own spp";
    EXPECT_NE(run.key(plan).find(plan.scenes[run.scene].name), std::string::npos);
    if (!run.fix) {
      ++withoutFix;
      EXPECT_EQ(run.method, "displacement");
    }
  }
  EXPECT_EQ(withoutFix, 2);
  for (const auto& run : plan.runs) {
    if (run.fix != std::optional<std::string>("flip") &&
        run.fix != std::optional<std::string>("soft"))
      continue;
    const json s = runScene(plan, run, false), ref = runScene(plan, run, true);
    if (*run.fix == "flip") {
      EXPECT_EQ(s["materials"]["floor"]["relief"]["bump"]["flip"], true);
      EXPECT_EQ(s["objects"][1]["material"]["relief"]["bump"]["flip"], true) << "inline too";
    } else {
      EXPECT_EQ(s["render"]["max_depth"], 2);
    }
    EXPECT_EQ(ref, plan.scenes[run.scene].scene) << "references are rendered without fixes";
  }
  EXPECT_NE(message({{"scene", "scene.json"}, {"axes", {{"fix", {"nope"}}}}}).find("not a fix"),
            std::string::npos);
}

TEST_F(StudyPlanTest, AmplitudeAndFrequencyScaleEveryReliefAndNothingElse) {
  const json scene = reliefScene();
  StudyRun run;
  run.method = "bump";
  run.amplitude = 3;
  run.frequency = 2;
  run.step = 0.004f;
  const json v = sceneVariant(scene, run, "test");
  const json& floor = v["materials"]["floor"]["relief"];
  EXPECT_DOUBLE_EQ(floor["scale"].get<double>(), 0.15);
  EXPECT_DOUBLE_EQ(floor["height"]["uv_scale"].get<double>(), 2.0) << "image: uv_scale";
  EXPECT_EQ(floor["height"]["file"], "tiles.png");
  EXPECT_NEAR(floor["bump"]["step"].get<double>(), 0.004, 1e-7);
  const json& ball = v["materials"]["ball"]["relief"];
  EXPECT_NEAR(ball["scale"].get<double>(), 0.3, 1e-12);
  EXPECT_DOUBLE_EQ(ball["height"]["frequency"].get<double>(), 20.0);
  const json& inlineRelief = v["objects"][1]["material"]["relief"];
  EXPECT_NEAR(inlineRelief["scale"].get<double>(), 0.6, 1e-12) << "inline materials too";
  EXPECT_EQ(inlineRelief["height"]["frequency"], 6) << "noise stays periodic: whole numbers";
  EXPECT_EQ(v["camera"], scene["camera"]) << "no elevation axis: the camera is untouched";
  EXPECT_EQ(v["objects"][0], scene["objects"][0]);
}

TEST_F(StudyPlanTest, ElevationKeepsDistanceAzimuthAndTarget) {
  const json scene = reliefScene();
  const glm::vec3 at(0, 0.5f, 0), eye(0, 1, 4);
  for (float e : {0.f, 4.f, 30.f, 89.f, 90.f}) {
    StudyRun run;
    run.method = "none";
    run.elevationDeg = e;
    const json cam = sceneVariant(scene, run, "test")["camera"];
    const glm::vec3 p(cam["position"][0].get<float>(), cam["position"][1].get<float>(),
                      cam["position"][2].get<float>());
    const glm::vec3 up(cam["up"][0].get<float>(), cam["up"][1].get<float>(),
                       cam["up"][2].get<float>());
    const glm::vec3 d = p - at;
    EXPECT_NEAR(glm::length(d), glm::length(eye - at), 1e-5) << e;
    EXPECT_NEAR(glm::degrees(std::asin(d.y / glm::length(d))), e, 1e-3) << e;
    EXPECT_NEAR(d.x, 0, 1e-5) << "azimuth kept";
    EXPECT_GE(d.z, -1e-5) << "azimuth kept";
    EXPECT_NEAR(glm::dot(glm::normalize(d), up), 0, 1e-5) << "up is perpendicular to the view";
    EXPECT_NEAR(glm::length(up), 1, 1e-5);
    EXPECT_GT(up.y, -1e-6) << "up points up (or along -view at 90)";
  }
}

TEST_F(StudyPlanTest, ReferenceUsesTheRunsSceneVariantWithTheReferenceSettings) {
  const std::string path =
      writeStudy({{"scene", "scene.json"},
                  {"render", {{"integrator", "whitted"}}},
                  {"reference", {{"dicing_rate", 0.25}, {"spp", 100}}},
                  {"axes", {{"method", {"bump"}}, {"resolution", {"40x30"}}}}});
  const StudyPlan plan = loadStudy(path, false);
  ASSERT_EQ(plan.runs.size(), 1u);
  const SceneOverrides run = runOverrides(plan, plan.runs[0]);
  const SceneOverrides ref = referenceOverrides(plan, plan.runs[0]);
  EXPECT_EQ(*run.relief, ReliefMethod::Bump);
  EXPECT_EQ(*ref.relief, ReliefMethod::Displacement);
  EXPECT_EQ(*ref.spp, 100);
  EXPECT_FLOAT_EQ(*ref.dicingRate, 0.25f);
  EXPECT_EQ(*run.width, 40);
  EXPECT_EQ(*ref.width, 40);
  EXPECT_EQ(*ref.height, 30);
  EXPECT_EQ(*ref.integrator, "whitted");
}

TEST_F(StudyPlanTest, BadStudiesNameTheFileAndTheProblem) {
  auto expectMessage = [&](const json& study, const std::string& part) {
    const std::string m = message(study);
    EXPECT_NE(m.find(part), std::string::npos) << m;
    EXPECT_NE(m.find("study.json"), std::string::npos) << m;
  };
  expectMessage({{"axes", {{"method", {"bump"}}}}}, "needs \"scene\"");
  expectMessage({{"scene", "scene.json"}, {"axes", {{"colour", {1}}}}}, "unknown axis 'colour'");
  expectMessage({{"scene", "scene.json"}, {"axes", {{"method", {"wobble"}}}}}, "wobble");
  expectMessage({{"scene", "scene.json"}, {"axes", {{"spp", {0}}}}}, "axes.spp[0]");
  expectMessage({{"scene", "scene.json"}, {"axes", {{"amplitude", {}}}}}, "non-empty");
  expectMessage({{"scene", "scene.json"}, {"axes", {{"elevation_deg", {120}}}}}, "out of range");
  expectMessage({{"scene", "scene.json"}, {"axes", {{"resolution", {"big"}}}}}, "WxH");
  expectMessage({{"scene", "scene.json"}, {"render", {{"res", "0x10"}}}}, "render.res");
  expectMessage({{"scene", "missing.json"}}, "no such file");
  writeTextFile(dir_ / "broken.json", "{\"scene\": ");
  try {
    loadStudy((dir_ / "broken.json").string(), false);
    ADD_FAILURE() << "a truncated study loaded";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("broken.json"), std::string::npos) << e.what();
  }
  writeSceneFile(dir_ / "flat.json", json{{"objects", {{{"type", "plane"}}}}});
  const std::string flat = message({{"scene", "flat.json"}});
  EXPECT_NE(flat.find("no material has a \"relief\""), std::string::npos) << flat;
}

// The warm-up that pays a run's one-off costs (a normal map's bake) before it is timed must
// run again when a fix changes the scene: two fixes of normal mapping bake two maps.
TEST(StudyRunKeys, WarmUpKeySeparatesFixesAndScenesButNotSpp) {
  StudyPlan plan;
  plan.scenes.resize(1);
  StudyRun a;
  a.method = "normal";
  a.spp = 4;
  a.fix = "mesh";
  StudyRun b = a;
  b.fix = "image-space";
  StudyRun c = a;
  c.spp = 64;
  StudyRun d = a;
  d.amplitude = 2;
  StudyRun e = a;
  e.fix.reset();
  EXPECT_NE(a.warmUpKey(plan), b.warmUpKey(plan));
  EXPECT_EQ(a.warmUpKey(plan), c.warmUpKey(plan));
  EXPECT_NE(a.warmUpKey(plan), d.warmUpKey(plan));
  EXPECT_NE(a.warmUpKey(plan), e.warmUpKey(plan));
}

// The shipped bump-vs-displacement study runs normal mapping twice, with its per-mesh map and
// with the slides' image-space one, each a series of its own (method "normal", fix "mesh" or
// "image-space"); every other method once, at every amplitude and elevation.
TEST(ShippedStudies, BumpVsDisplacementRunsBothNormalMaps) {
  for (bool quick : {false, true}) {
    const StudyPlan plan = loadStudy(sourcePath("scenes/studies/bump-vs-displacement.json"), quick);
    const size_t settings = quick ? 2 * 2 : 5 * 5;
    std::map<std::string, size_t> series;
    for (const auto& run : plan.runs) {
      ++series[run.method + (run.fix ? " [" + *run.fix + "]" : "")];
      if (!run.fix) continue;
      const json scene = runScene(plan, run, false);
      EXPECT_EQ(scene["materials"]["ball"]["relief"]["normal_map"], *run.fix);
      EXPECT_EQ(scene["materials"]["floor"]["relief"]["normal_map"], *run.fix);
    }
    EXPECT_EQ(series["normal [mesh]"], settings) << quick;
    EXPECT_EQ(series["normal [image-space]"], settings) << quick;
    EXPECT_EQ(series.count("normal"), 0u) << quick;
    EXPECT_EQ(series["bump"], settings) << quick;
    EXPECT_EQ(plan.runs.size(), settings * (quick ? 4 : 8)) << quick;
  }
}

}  // namespace
}  // namespace relief::test
