// `relief study` end to end through the built binary on a tiny study (64×48, two methods, two
// amplitudes, 2 spp): the expected rows with finite values, every render, the charts and
// index.html; a second start renders nothing; a killed study leaves a valid CSV and the next
// start finishes it; a folder holding another study's results is refused.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

json ballScene() {
  return bumpyBallScene(64, 48, 2, "path", 0.06);
}

using Csv = CsvTable;

class StudyCli : public ::testing::Test {
 protected:
  void SetUp() override { writeSceneFile(dir_ / "ball.json", ballScene()); }
  std::string writeStudy(const std::string& name, const json& axes, int refSpp = 4) {
    return writeSceneFile(dir_ / name, {{"name", "tiny"},
                                        {"scene", "ball.json"},
                                        {"reference", {{"spp", refSpp}, {"dicing_rate", 1}}},
                                        {"axes", axes}});
  }
  TempDir dir_{"relief-study"};
  ScopedEnv cacheHome_{"XDG_CACHE_HOME", (dir_ / "cache").string()};
};

const json kTinyAxes = {{"method", {"bump", "displacement"}}, {"amplitude", {1, 3}}};

TEST_F(StudyCli, TinyStudyWritesRowsRendersChartsAndIndex) {
  const std::string study = writeStudy("tiny.json", kTinyAxes);
  const fs::path out = dir_ / "out";
  const ProcessResult r = runRelief({"study", study, "-o", out.string(), "--quiet"}, 180);
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();

  const Csv csv = readCsv(out / "results.csv");
  ASSERT_TRUE(csv.wellFormed);
  for (const char* col : {"method",
                          "spp",
                          "dicing_rate",
                          "amplitude",
                          "elevation_deg",
                          "frequency",
                          "render_s",
                          "total_s",
                          "rays_per_s",
                          "triangles",
                          "peak_memory_bytes",
                          "rmse",
                          "relmse",
                          "flip",
                          "silhouette_pixels",
                          "silhouette_iou",
                          "interior_rmse",
                          "scene",
                          "fix",
                          "black_pixels",
                          "nan_pixels",
                          "energy"})
    EXPECT_NE(std::find(csv.header.begin(), csv.header.end(), col), csv.header.end()) << col;
  ASSERT_EQ(csv.rows.size(), 4u);
  std::set<std::pair<std::string, std::string>> seen;
  for (const auto& row : csv.rows) {
    SCOPED_TRACE(row.at("key"));
    seen.insert({row.at("method"), row.at("amplitude")});
    EXPECT_EQ(row.at("spp"), "2");
    EXPECT_EQ(row.at("elevation_deg"), "") << "not swept: empty";
    EXPECT_EQ(row.at("frequency"), "");
    EXPECT_EQ(row.at("scene"), "ball");
    EXPECT_EQ(row.at("fix"), "");
    EXPECT_EQ(row.at("nan_pixels"), "0");
    EXPECT_GE(std::stod(row.at("black_pixels")), 0);
    EXPECT_NEAR(std::stod(row.at("energy")), 1.0, 0.3) << "same scene, similar energy";
    for (const char* col : {"render_s", "total_s", "rays_per_s", "triangles", "peak_memory_bytes",
                            "rmse", "relmse", "flip", "silhouette_iou", "interior_rmse"}) {
      const double v = std::stod(row.at(col));
      EXPECT_TRUE(std::isfinite(v) && v >= 0) << col << " = " << row.at(col);
    }
    EXPECT_GT(std::stod(row.at("render_s")), 0);
    EXPECT_GE(std::stod(row.at("total_s")), std::stod(row.at("render_s")));
    EXPECT_LE(std::stod(row.at("silhouette_iou")), 1.0);
    EXPECT_TRUE(fs::exists(out / row.at("image"))) << row.at("image");
    EXPECT_TRUE(fs::exists(out / "renders" / (row.at("key") + ".exr")));
  }
  EXPECT_EQ(seen.size(), 4u) << "each method at each amplitude";
  // Bump keeps the base outline, so its silhouette error grows with the amplitude; the
  // displaced runs follow the reference's outline.
  auto find = [&](const std::string& method, const std::string& amp) {
    for (const auto& row : csv.rows)
      if (row.at("method") == method && row.at("amplitude") == amp) return row;
    return csv.rows.front();
  };
  EXPECT_GT(std::stod(find("bump", "3").at("silhouette_pixels")),
            std::stod(find("bump", "1").at("silhouette_pixels")));
  EXPECT_LT(std::stod(find("displacement", "3").at("silhouette_pixels")),
            std::stod(find("bump", "3").at("silhouette_pixels")));

  const json results = json::parse(readFileBytes(out / "results.json"));
  EXPECT_EQ(results.at("runs").size(), 4u);
  EXPECT_TRUE(results["runs"][0]["rmse"].is_number());
  EXPECT_TRUE(results["runs"][0]["elevation_deg"].is_null());

  for (const char* chart : {"time_vs_error", "error_vs_amplitude", "dicing"})
    for (const char* ext : {".png", ".svg"}) {
      const fs::path file = out / (std::string(chart) + ext);
      EXPECT_TRUE(fs::exists(file) && fs::file_size(file) > 1000) << file;
    }
  const std::string png = readFileBytes(out / "time_vs_error.png");
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  const std::string html = readFileBytes(out / "index.html");
  ASSERT_FALSE(html.empty());
  EXPECT_NE(html.find("time_vs_error.png"), std::string::npos);
  for (const auto& row : csv.rows)
    EXPECT_NE(html.find(row.at("image")), std::string::npos) << row.at("image");
}

TEST_F(StudyCli, ResumingRendersNothingNewAndOtherSettingsAreRefused) {
  const std::string study = writeStudy("tiny.json", kTinyAxes);
  const fs::path out = dir_ / "out";
  ProcessResult r = runRelief({"study", study, "-o", out.string(), "--quiet", "--no-charts"}, 180);
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  const std::string before = readFileBytes(out / "results.csv");
  const auto renderTime = fs::last_write_time(out / "renders" / "bump_spp2_amp1.exr");

  r = runRelief({"study", study, "-o", out.string(), "--no-charts"}, 180);
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  EXPECT_NE(r.err.find("0 to render"), std::string::npos) << r.err;
  EXPECT_EQ(readFileBytes(out / "results.csv"), before) << "rows are never rewritten";
  EXPECT_EQ(fs::last_write_time(out / "renders" / "bump_spp2_amp1.exr"), renderTime);

  // A new axis value: only the new runs are rendered.
  json more = kTinyAxes;
  more["amplitude"] = {1, 3, 2};
  const std::string grown = writeStudy("tiny.json", more);
  r = runRelief({"study", grown, "-o", out.string(), "--no-charts"}, 180);
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  EXPECT_NE(r.err.find("2 to render"), std::string::npos) << r.err;
  const std::string after = readFileBytes(out / "results.csv");
  EXPECT_EQ(after.substr(0, before.size()), before) << "appended, not rewritten";
  EXPECT_EQ(readCsv(out / "results.csv").rows.size(), 6u);

  // Another reference: the rows would not be comparable.
  const std::string other = writeStudy("tiny.json", kTinyAxes, 8);
  r = runRelief({"study", other, "-o", out.string(), "--quiet", "--no-charts"}, 60);
  EXPECT_TRUE(r.exited && r.exitCode == 2) << r.describe();
  EXPECT_NE(r.err.find("another output folder"), std::string::npos) << r.err;
  EXPECT_EQ(readFileBytes(out / "results.csv"), after);
}

TEST_F(StudyCli, AKilledStudyLeavesAValidCsvAndTheNextStartFinishesIt) {
  // Enough runs that the study is still going when the first rows are in.
  const std::string study = writeStudy("long.json", {{"method", {"bump", "none", "normal"}},
                                                     {"amplitude", {0.5, 1, 1.5, 2, 2.5, 3}},
                                                     {"spp", {16}}});
  const fs::path out = dir_ / "out";
  {
    ReliefProcess p({"study", study, "-o", out.string(), "--quiet", "--no-charts"});
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (std::chrono::steady_clock::now() < deadline &&
           readCsv(out / "results.csv").rows.size() < 2)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    ASSERT_TRUE(p.sendSignal(SIGKILL));
    const ProcessResult r = p.wait(30);
    EXPECT_FALSE(r.exited) << "it was meant to be killed mid-study: make the study longer";
  }
  const Csv killed = readCsv(out / "results.csv");
  EXPECT_TRUE(killed.wellFormed);
  EXPECT_GE(killed.rows.size(), 2u);
  EXPECT_LT(killed.rows.size(), 18u);

  // A torn row (as a kill in the middle of a write would leave) is dropped and redone.
  {
    std::ofstream torn(out / "results.csv", std::ios::app);
    torn << "normal_spp16_amp3,normal,16,,";
  }
  const ProcessResult r = runRelief({"study", study, "-o", out.string(), "--no-charts"}, 300);
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  const Csv done = readCsv(out / "results.csv");
  EXPECT_TRUE(done.wellFormed);
  ASSERT_EQ(done.rows.size(), 18u);
  std::set<std::string> keys;
  for (const auto& row : done.rows) keys.insert(row.at("key"));
  EXPECT_EQ(keys.size(), 18u) << "no run twice";
}

TEST_F(StudyCli, BadStudyExitsTwoNamingTheFile) {
  const std::string study = writeStudy("bad.json", {{"method", {"bump", "wobble"}}});
  const ProcessResult r = runRelief({"study", study, "-o", (dir_ / "out").string(), "--quiet"}, 60);
  EXPECT_TRUE(r.exited && r.exitCode == 2) << r.describe();
  EXPECT_NE(r.err.find("bad.json"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("wobble"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "out" / "results.csv"));
}

// --shard I/N then --merge: the rows of a one-machine run, in its order; a merge before every
// shard is done names the missing one; a bad --shard is refused.
TEST_F(StudyCli, ShardsMergeIntoTheOneMachineRows) {
  const std::string study = writeStudy("tiny.json", kTinyAxes);
  const fs::path local = dir_ / "local", sharded = dir_ / "sharded";
  ProcessResult r =
      runRelief({"study", study, "-o", local.string(), "--quiet", "--no-charts"}, 180);
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  r = runRelief({"study", study, "-o", sharded.string(), "--quiet", "--shard", "1/3"}, 180);
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  EXPECT_FALSE(fs::exists(sharded / "results.csv")) << "a shard writes only its own rows";
  r = runRelief({"study", "--merge", sharded.string(), "--no-charts"});
  EXPECT_TRUE(r.exited && r.exitCode == 2) << r.describe();
  EXPECT_NE(r.err.find("shards not finished: 0, 2 of 3"), std::string::npos) << r.err;
  for (const char* shard : {"0/3", "2/3"}) {
    r = runRelief({"study", study, "-o", sharded.string(), "--quiet", "--shard", shard}, 180);
    ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  }
  // Shard 1 again: everything is done, nothing renders.
  r = runRelief({"study", study, "-o", sharded.string(), "--shard", "1/3"}, 60);
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  EXPECT_NE(r.err.find("0 to render"), std::string::npos) << r.err;
  r = runRelief({"study", "--merge", sharded.string(), "--no-charts", "--quiet"});
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  const Csv want = readCsv(local / "results.csv"), got = readCsv(sharded / "results.csv");
  ASSERT_TRUE(got.wellFormed);
  EXPECT_EQ(got.header, want.header);
  ASSERT_EQ(got.rows.size(), 4u);
  EXPECT_EQ(rowsByKey(got, studyTimingColumns()), rowsByKey(want, studyTimingColumns()));
  for (size_t i = 0; i < want.rows.size(); ++i)
    EXPECT_EQ(got.rows[i].at("key"), want.rows[i].at("key")) << "row " << i;
  EXPECT_TRUE(fs::exists(sharded / "results.json"));

  for (const char* bad : {"3/3", "x", "1/0", "-1/2"}) {
    r = runRelief({"study", study, "-o", (dir_ / "bad").string(), "--shard", bad});
    EXPECT_TRUE(r.exited && r.exitCode == 2) << bad << ": " << r.describe();
    EXPECT_NE(r.err.find("--shard"), std::string::npos) << r.err;
  }
}

}  // namespace
}  // namespace relief::test
