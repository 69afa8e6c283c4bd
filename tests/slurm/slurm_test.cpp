// Studies, regression suites and tiled renders through a real Slurm: the one-node cluster
// scripts/slurm-local.sh starts for these tests (CTest fixture slurm_cluster, SLURM_CONF
// set by CTest). Each result must equal the one-machine run's.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "image/image_io.h"
#include "regress/regress_helpers.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using Rows = std::map<std::string, std::map<std::string, std::string>>;

Rows deterministicRows(const std::filesystem::path& csv) {
  return rowsByKey(readCsv(csv), studyTimingColumns());
}

std::vector<std::string> keysInOrder(const std::filesystem::path& csv) {
  std::vector<std::string> keys;
  for (const auto& row : readCsv(csv).rows) keys.push_back(row.at("key"));
  return keys;
}

bool slurmAvailable() {
  return std::getenv("SLURM_CONF") != nullptr;
}

TEST(Slurm, QuickStudyGivesTheLocalRows) {
  ASSERT_TRUE(slurmAvailable()) << "run through CTest (the slurm_cluster fixture sets SLURM_CONF)";
  TempDir dir("relief-slurm-study");
  const std::string study = sourcePath("scenes/studies/cost.json");
  ProcessResult local = runRelief(
      {"study", study, "--quick", "-o", (dir / "local").string(), "--no-charts", "--quiet"}, 300);
  ASSERT_TRUE(local.exited && local.exitCode == 0) << local.describe();
  ProcessResult slurm = runRelief({"study", study, "--quick", "-o", (dir / "slurm").string(),
                                   "--no-charts", "--slurm", "--shards", "3", "--wait"},
                                  300);
  ASSERT_TRUE(slurm.exited && slurm.exitCode == 0) << slurm.describe();
  EXPECT_NE(slurm.out.find("submitted 3 of 3 shards"), std::string::npos) << slurm.out;
  const auto want = deterministicRows(dir / "local" / "results.csv");
  const auto got = deterministicRows(dir / "slurm" / "results.csv");
  EXPECT_EQ(want.size(), 20u);
  EXPECT_EQ(got, want);
  EXPECT_EQ(keysInOrder(dir / "slurm" / "results.csv"), keysInOrder(dir / "local" / "results.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir / "slurm" / "results.json"));
}

TEST(Slurm, AFailedShardIsReportedAndResubmittedAlone) {
  ASSERT_TRUE(slurmAvailable());
  TempDir dir("relief-slurm-fail");
  const std::string study = sourcePath("scenes/studies/cost.json");
  const std::string out = (dir / "study").string();
  // Shard 1 cannot open its results file: a folder stands where the file goes.
  std::filesystem::create_directories(dir / "study" / "shards" / "results-1-of-3.csv");
  const std::vector<std::string> args = {"study",       study,     "--quick",  "-o", out,
                                         "--no-charts", "--slurm", "--shards", "3",  "--wait"};
  ProcessResult first = runRelief(args, 300);
  ASSERT_TRUE(first.exited) << first.describe();
  EXPECT_EQ(first.exitCode, 1) << first.describe();
  EXPECT_NE(first.err.find("did not run: 1 "), std::string::npos) << first.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "study" / "results.csv"));
  // The merge, run by hand, names what is missing.
  ProcessResult merge = runRelief({"study", "--merge", out, "--no-charts"});
  EXPECT_TRUE(merge.exited && merge.exitCode == 2) << merge.describe();
  EXPECT_NE(merge.err.find("shards not finished: 1 of 3"), std::string::npos) << merge.err;

  std::filesystem::remove_all(dir / "study" / "shards" / "results-1-of-3.csv");
  ProcessResult again = runRelief(args, 300);
  ASSERT_TRUE(again.exited && again.exitCode == 0) << again.describe();
  EXPECT_NE(again.out.find("submitted 1 of 3 shards"), std::string::npos) << again.out;
  ProcessResult local = runRelief(
      {"study", study, "--quick", "-o", (dir / "local").string(), "--no-charts", "--quiet"}, 300);
  ASSERT_TRUE(local.exited && local.exitCode == 0) << local.describe();
  EXPECT_EQ(deterministicRows(dir / "study" / "results.csv"),
            deterministicRows(dir / "local" / "results.csv"));
}

TEST(Slurm, QuickRegressionSuiteGivesTheLocalVerdicts) {
  ASSERT_TRUE(slurmAvailable());
  TempDir dir("relief-slurm-regress");
  const std::string suite = sourcePath("tests/regression/suite.json");
  ProcessResult local =
      runRelief({"regress", suite, "-o", (dir / "local").string(), "--quiet"}, 600);
  ASSERT_TRUE(local.exited) << local.describe();
  ProcessResult slurm = runRelief({"regress", suite, "-o", (dir / "slurm").string(), "--quiet",
                                   "--slurm", "--shards", "2", "--wait"},
                                  600);
  ASSERT_TRUE(slurm.exited) << slurm.describe();
  EXPECT_EQ(slurm.exitCode, local.exitCode) << slurm.describe();
  std::ifstream a(dir / "local" / "results.json"), b(dir / "slurm" / "results.json");
  const nlohmann::json ja = nlohmann::json::parse(a), jb = nlohmann::json::parse(b);
  ASSERT_EQ(ja["cases"], jb["cases"]);
  EXPECT_EQ(ja["failed"], jb["failed"]);
  std::map<std::string, nlohmann::json> want, got;
  for (const auto& c : ja["results"])
    want[c["name"]] = {c["passed"], c["error"], c.value("checks", nlohmann::json())};
  for (const auto& c : jb["results"])
    got[c["name"]] = {c["passed"], c["error"], c.value("checks", nlohmann::json())};
  EXPECT_EQ(got, want);
  EXPECT_GE(want.size(), 18u);
  EXPECT_TRUE(std::filesystem::exists(dir / "slurm" / "junit.xml"));
  EXPECT_TRUE(std::filesystem::exists(dir / "slurm" / "report.html"));
}

// While the jobs of a submission are queued or running, submitting into the same folder
// again is refused (two tasks of one shard would write the same files); once they end, the
// same command finds every shard done and only merges.
TEST(Slurm, NoResubmissionOverRunningJobs) {
  ASSERT_TRUE(slurmAvailable());
  TempDir dir("relief-slurm-busy");
  const std::vector<std::string> args = {"study",
                                         sourcePath("scenes/studies/cost.json"),
                                         "--quick",
                                         "-o",
                                         (dir / "study").string(),
                                         "--no-charts",
                                         "--slurm",
                                         "--shards",
                                         "2"};
  ProcessResult first = runRelief(args, 60);
  ASSERT_TRUE(first.exited && first.exitCode == 0) << first.describe();
  ProcessResult second = runRelief(args, 60);
  EXPECT_EQ(second.exitCode, 2) << second.describe();
  EXPECT_NE(second.err.find("still queued or running"), std::string::npos) << second.err;
  // Wait for the first submission's merge, then the same command has nothing left to run.
  for (int i = 0; i < 240 && !std::filesystem::exists(dir / "study" / "slurm" / "merge.exit"); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  ASSERT_EQ(readFileBytes(dir / "study" / "slurm" / "merge.exit"), "0\n");
  for (int i = 0; i < 40; ++i) {  // the merge job may still be completing in Slurm's eyes
    second = runRelief(args, 60);
    if (second.exitCode == 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  EXPECT_EQ(second.exitCode, 0) << second.describe();
  EXPECT_NE(second.out.find("all 2 shards are done"), std::string::npos) << second.out;
}

// A failing case: its shard exits 0 (so the afterok merge runs) and the merge, hence --wait,
// exits 1 as a local run does. One shard (--shards 1) is a split like any other.
TEST(Slurm, AFailingCaseFailsTheMergeNotTheShard) {
  ASSERT_TRUE(slurmAvailable());
  TempDir dir("relief-slurm-fail-case");
  nlohmann::json suite = tinySuite();
  writeSceneFile(dir / "suite.json", suite);
  const std::string path = (dir / "suite.json").string();
  ProcessResult r = runRelief({"regress", path, "--update"}, 120);
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  suite["cases"][1]["patch"] = {{"materials", {{"ball", {{"color", {0.2, 0.3, 0.7}}}}}}};
  writeSceneFile(dir / "suite.json", suite);
  for (const char* shards : {"2", "1"}) {
    const std::string out = (dir / (std::string("out") + shards)).string();
    r = runRelief({"regress", path, "-o", out, "--slurm", "--shards", shards, "--wait"}, 300);
    EXPECT_EQ(r.exitCode, 1) << shards << " shards: " << r.describe();
    EXPECT_NE(r.out.find("1 passed, 1 failed"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("merged from " + std::string(shards) + " shard"), std::string::npos)
        << r.out;
    for (int i = 0; i < std::stoi(shards); ++i)
      EXPECT_EQ(readFileBytes(std::filesystem::path(out) / "slurm" /
                              ("shard-" + std::to_string(i) + ".exit")),
                "0\n")
          << "shard " << i << " must exit 0 whatever its verdicts";
  }
}

TEST(Slurm, TiledRenderMergedFromAJobArrayIsBitIdentical) {
  ASSERT_TRUE(slurmAvailable());
  TempDir dir("relief-slurm-render");
  const std::vector<std::string> scene = {
      "render", sourcePath("scenes/default.json"), "--res", "64x45", "--spp", "4"};
  std::vector<std::string> local = scene, slurm = scene;
  local.insert(local.end(), {"-o", (dir / "local.exr").string(), "--quiet"});
  slurm.insert(slurm.end(),
               {"-o", (dir / "tiled.exr").string(), "--slurm", "--tiles", "4", "--wait"});
  ProcessResult a = runRelief(local, 120);
  ASSERT_TRUE(a.exited && a.exitCode == 0) << a.describe();
  ProcessResult b = runRelief(slurm, 300);
  ASSERT_TRUE(b.exited && b.exitCode == 0) << b.describe();
  EXPECT_NE(b.out.find("submitted 4 of 4 shards"), std::string::npos) << b.out;
  const Image whole = readImage((dir / "local.exr").string());
  const Image merged = readImage((dir / "tiled.exr").string());
  ASSERT_EQ(merged.width, 64);
  ASSERT_EQ(merged.height, 45);  // 45 rows: bands of 11 and 12, off the 16-pixel tile grid
  ASSERT_EQ(merged.channels, whole.channels);
  ASSERT_EQ(merged.pixels.size(), whole.pixels.size());
  EXPECT_TRUE(bitIdentical(merged, whole)) << differingValues(merged, whole) << " values differ";

  // Band 2 "lost" (its done marker gone, as after an interrupted task): only it is submitted
  // again, and the merge is still bit-identical.
  std::filesystem::remove(dir / "tiled.exr.parts" / "shards" / "done-2-of-4");
  std::filesystem::remove(dir / "tiled.exr");
  ProcessResult c = runRelief(slurm, 300);
  ASSERT_TRUE(c.exited && c.exitCode == 0) << c.describe();
  EXPECT_NE(c.out.find("submitted 1 of 4 shards"), std::string::npos) << c.out;
  EXPECT_NE(c.out.find("(tasks 2)"), std::string::npos) << c.out;
  const Image again = readImage((dir / "tiled.exr").string());
  ASSERT_EQ(again.pixels.size(), whole.pixels.size());
  EXPECT_TRUE(bitIdentical(again, whole)) << differingValues(again, whole) << " values differ";
}

}  // namespace
}  // namespace relief::test
