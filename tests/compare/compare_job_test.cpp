// The compare job (compare/compare_job.h) called directly: the plan (displacement first, the
// variants' reference first, their checks), file stems, and a small comparison's report.
#include "compare/compare_job.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;

std::vector<std::string> names(const ComparePlan& plan) {
  std::vector<std::string> out;
  for (const auto& run : plan.runs) out.push_back(run.name);
  return out;
}

TEST(ComparePlan, DisplacementIsAlwaysRenderedAndFirst) {
  TempDir dir("relief-compare-job");
  CompareJobOptions options;
  options.scene.scene = writeSceneFile(dir / "ball.json", bumpyBallScene(16, 16, 1, "path", 0.05));
  options.methods = "bump,none";
  ComparePlan plan = planComparison(options);
  EXPECT_FALSE(plan.variants);
  EXPECT_EQ(plan.referenceName, "displacement");
  EXPECT_EQ(names(plan), (std::vector<std::string>{"displacement", "bump", "none"}));
  options.methods = "none,displacement,bump";
  EXPECT_EQ(names(planComparison(options)),
            (std::vector<std::string>{"displacement", "none", "bump"}));
  options.methods = ",";
  EXPECT_THROW(planComparison(options), InputError);
  options.methods = "bump,wobbly";
  EXPECT_THROW(planComparison(options), InputError);
}

TEST(ComparePlan, VariantsPutTheReferenceFirstAndRefuseMethods) {
  TempDir dir("relief-compare-job");
  json scene = bumpyBallScene(16, 16, 1, "path", 0.05);
  const json ball = scene["objects"].back();
  scene["objects"].erase(scene["objects"].size() - 1);
  scene["compare"] = {
      {"reference", "high"},
      {"variants",
       {{{"name", "low + map"}, {"objects", {ball}}}, {{"name", "high"}, {"objects", {ball}}}}}};
  CompareJobOptions options;
  options.scene.scene = writeSceneFile(dir / "variants.json", scene);
  const ComparePlan plan = planComparison(options);
  EXPECT_TRUE(plan.variants);
  EXPECT_EQ(plan.referenceName, "high");
  EXPECT_EQ(names(plan), (std::vector<std::string>{"high", "low + map"}));
  options.methodsGiven = true;
  EXPECT_THROW(planComparison(options), InputError);
  options.methodsGiven = false;
  scene["compare"]["variants"][1]["name"] = "low map";  // the same file stem as "low + map"
  scene["compare"]["reference"] = "low map";
  options.scene.scene = writeSceneFile(dir / "clash.json", scene);
  EXPECT_THROW(planComparison(options), InputError);
}

TEST(CompareFileStem, KeepsLettersDigitsAndUnderscoresJoinedByDashes) {
  EXPECT_EQ(compareFileStem("low + baked map"), "low-baked-map");
  EXPECT_EQ(compareFileStem("  high_poly!  "), "high_poly");
  EXPECT_EQ(compareFileStem("+++"), "run");
}

TEST(CompareJob, WritesEveryFileAndScoresTheReferenceZero) {
  TempDir dir("relief-compare-job");
  CompareJobOptions options;
  options.scene.scene = writeSceneFile(dir / "ball.json", bumpyBallScene(16, 12, 1, "path", 0.05));
  options.scene.quiet = true;
  options.methods = "bump";
  options.outDir = (dir / "out").string();
  compareToFolder(options);
  const json j = json::parse(readFileBytes(dir / "out" / "compare.json"));
  EXPECT_EQ(j["reference"], "displacement");
  EXPECT_EQ(j["width"], 16);
  EXPECT_EQ(j["methods"]["displacement"]["rmse"], 0.0);
  EXPECT_GT(j["methods"]["bump"]["rmse"].get<double>(), 0.0);
  EXPECT_TRUE(j["methods"]["displacement"].contains("dicing_edges_on_screen"));
  EXPECT_FALSE(j["methods"]["bump"].contains("dicing_edges_on_screen"));
  for (const char* f :
       {"displacement.exr", "displacement.png", "bump.exr", "bump.png", "compare.png"})
    EXPECT_TRUE(std::filesystem::exists(dir / "out" / f)) << f;
}

}  // namespace
}  // namespace relief::test
