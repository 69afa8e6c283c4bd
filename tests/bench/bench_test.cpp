// The benchmark (bench/bench.h) called directly on a tiny render: every figure of the report,
// the table made from it, and the dicing rates it parses.
#include "bench/bench.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

TEST(BenchDicingRates, PositiveNumbersOnly) {
  EXPECT_EQ(parseDicingRates("0.5,,2"), (std::vector<float>{0.5f, 2.0f}));
  EXPECT_TRUE(parseDicingRates("").empty());
  for (const char* bad : {"x", "1,-2", "0", "inf", "1e99", "2x"})
    EXPECT_THROW(parseDicingRates(bad), InputError) << bad;
}

TEST(Bench, ReportsEveryFigureOnATinyRender) {
  TempDir dir("relief-bench");
  BenchOptions options;
  options.scene.scene = writeSceneFile(dir / "ball.json", bumpyBallScene(12, 8, 1, "path", 0.05));
  options.scene.spp = 1;
  options.repeats = 1;
  options.noSpeedup = true;
  options.dicingRates = "2";
  const BenchResult r = runBenchmark(options);
  const nlohmann::json& j = r.report;
  EXPECT_EQ(j["spp"], 1);
  EXPECT_EQ(j["width"], 12);
  EXPECT_GT(j["raw_rays_per_s"].get<double>(), 0);
  EXPECT_GT(j["whitted_rays"].get<double>(), 0);
  EXPECT_GT(j["path_rays"].get<double>(), 0);
  ASSERT_TRUE(j.contains("methods"));  // the ball has relief
  EXPECT_EQ(j["methods"].size(), allReliefMethods().size());
  EXPECT_EQ(j["methods"]["none"]["relative_cost"], 1.0);
  EXPECT_FALSE(j["methods"]["bump"].contains("speedup"));  // noSpeedup
  ASSERT_EQ(j["dicing"].size(), 1u);
  EXPECT_EQ(j["dicing"][0]["dicing_rate"], 2.0);
  EXPECT_GT(r.threads, 0);
  const std::string table = benchTable(r);
  EXPECT_NE(table.find("raw Embree (camera rays)"), std::string::npos) << table;
  EXPECT_NE(table.find("relief displacement"), std::string::npos) << table;
  EXPECT_NE(table.find("dicing rate 2 "), std::string::npos) << table;
}

TEST(Bench, BadDicingRatesFailBeforeAnyRender) {
  BenchOptions options;
  options.scene.scene = "/no/such/scene.json";  // never loaded
  options.dicingRates = "1,fast";
  EXPECT_THROW(runBenchmark(options), InputError);
}

}  // namespace
}  // namespace relief::test
