// study/runner, called directly on a tiny study (64×48, two methods, two amplitudes, 2 spp):
// every run becomes one row with its settings and figures, each scene variant's reference is
// written; a second run keeps the rows and renders nothing; a folder holding another study's
// results is refused before anything renders; a stop request ends the study without a row;
// two shards write only their own runs and merge into the rows of one run, in plan order, also
// through study/study_job (`--shard I/N`, then `--merge DIR`).
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "core/error.h"
#include "core/stop.h"
#include "study/results_file.h"
#include "study/runner.h"
#include "study/study_job.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

class StudyRunner : public ::testing::Test {
 protected:
  void SetUp() override {
    writeSceneFile(dir_ / "ball.json", bumpyBallScene(64, 48, 2, "path", 0.06));
  }
  void TearDown() override { clearStopRequest(); }
  StudyPlan plan(const json& axes, const std::string& name = "tiny.json", int refSpp = 4) {
    const std::string path =
        writeSceneFile(dir_ / name, {{"name", "tiny"},
                                     {"scene", "ball.json"},
                                     {"reference", {{"spp", refSpp}, {"dicing_rate", 1}}},
                                     {"axes", axes}});
    return loadStudy(path, false);
  }
  StudyOptions options(const std::string& out) const {
    StudyOptions o;
    o.outDir = (dir_ / out).string();
    o.quiet = true;
    o.charts = false;
    return o;
  }
  TempDir dir_{"relief-study-runner"};
  ScopedEnv cacheHome_{"XDG_CACHE_HOME", (dir_ / "cache").string()};
};

const json kAxes = {{"method", {"bump", "none"}}, {"amplitude", {1, 3}}};

TEST_F(StudyRunner, EveryRunBecomesARowAndAResumeKeepsThem) {
  const StudyPlan p = plan(kAxes);
  ASSERT_EQ(p.runs.size(), 4u);
  const StudyOptions o = options("out");
  const StudyOutcome first = runStudy(p, o);
  EXPECT_FALSE(first.interrupted);
  EXPECT_EQ(first.rows, 4u);
  EXPECT_EQ(first.chartStatus, 0);

  const fs::path out = o.outDir;
  std::vector<StudyRow> rows;
  {
    ResultsFile results((out / "results.csv").string());
    rows = results.rows();
  }
  ASSERT_EQ(rows.size(), 4u);
  for (size_t i = 0; i < rows.size(); ++i) {
    const StudyRow& r = rows[i];
    EXPECT_EQ(r.key, p.runs[i].key(p)) << "rows in plan order";
    EXPECT_EQ(r.method, p.runs[i].method);
    EXPECT_EQ(r.spp, 2);
    EXPECT_EQ(r.width, 64);
    EXPECT_EQ(r.height, 48);
    EXPECT_EQ(r.amplitude, p.runs[i].amplitude);
    EXPECT_FALSE(r.dicingRate) << "neither bump nor none dices";
    EXPECT_GT(r.triangles, 0u);
    EXPECT_GT(r.totalSeconds, 0);
    EXPECT_TRUE(std::isfinite(r.rmse) && r.rmse > 0) << r.key;
    EXPECT_EQ(r.scene, "ball");
    EXPECT_TRUE(fs::exists(out / r.image)) << r.image;
    EXPECT_TRUE(fs::exists(out / "renders" / (r.key + ".exr")));
  }
  for (const char* variant : {"amp1", "amp3"})
    EXPECT_TRUE(fs::exists(out / "references" / (std::string(variant) + ".exr"))) << variant;
  const json results = json::parse(readFileBytes(out / "results.json"));
  EXPECT_EQ(results.at("runs").size(), 4u);
  EXPECT_EQ(results.at("runs")[0].at("key"), rows[0].key);

  // Again: nothing to render, the same rows byte for byte.
  const std::string csv = readFileBytes(out / "results.csv");
  fs::remove(out / "renders" / (rows[0].key + ".png"));
  const StudyOutcome second = runStudy(p, o);
  EXPECT_FALSE(second.interrupted);
  EXPECT_EQ(second.rows, 4u);
  EXPECT_EQ(readFileBytes(out / "results.csv"), csv);
  EXPECT_FALSE(fs::exists(out / "renders" / (rows[0].key + ".png")))
      << "a done run is not rendered";
}

TEST_F(StudyRunner, AFolderOfAnotherStudyIsRefused) {
  const StudyOptions o = options("out");
  ASSERT_FALSE(runStudy(plan({{"method", {"none"}}}), o).interrupted);
  const std::string csv = readFileBytes(fs::path(o.outDir) / "results.csv");
  // Another reference: rows scored against it cannot share a file with these.
  const StudyPlan other = plan({{"method", {"none"}}, {"amplitude", {2}}}, "other.json", 8);
  try {
    runStudy(other, o);
    FAIL() << "another study's folder was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("holds the results of another study"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(checkOrWriteFingerprint(other, o.outDir), InputError);
  EXPECT_EQ(readFileBytes(fs::path(o.outDir) / "results.csv"), csv) << "no row added";
  EXPECT_FALSE(fs::exists(fs::path(o.outDir) / "references" / "amp2.exr"));
}

TEST_F(StudyRunner, AStopRequestEndsTheStudyWithoutARow) {
  const StudyOptions o = options("out");
  requestStop();
  const StudyOutcome outcome = runStudy(plan(kAxes), o);
  clearStopRequest();
  EXPECT_TRUE(outcome.interrupted);
  EXPECT_EQ(outcome.rows, 0u);
  EXPECT_EQ(readCsv(fs::path(o.outDir) / "results.csv").rows.size(), 0u);
  EXPECT_EQ(json::parse(readFileBytes(fs::path(o.outDir) / "results.json")).at("runs").size(), 0u);
  EXPECT_FALSE(fs::exists(fs::path(o.outDir) / ".relief.lock"));
}

TEST_F(StudyRunner, ShardsWriteTheirOwnRunsAndMergeInPlanOrder) {
  const StudyPlan p = plan(kAxes);
  const fs::path out = dir_ / "sharded";
  std::vector<std::string> parts;
  std::set<std::string> seen;
  for (int i = 0; i < 2; ++i) {
    StudyOptions o = options("sharded");
    bool marked = false;
    o.shard.name = std::to_string(i) + "/2";
    o.shard.tag = std::to_string(i) + "-of-2";
    o.shard.owns = [i](size_t run) { return int(run % 2) == i; };
    o.shard.markDone = [&marked] { marked = true; };
    const StudyOutcome outcome = runStudy(p, o);
    EXPECT_FALSE(outcome.interrupted);
    EXPECT_EQ(outcome.rows, 2u);
    EXPECT_TRUE(marked) << "a finished shard is marked done";
    parts.push_back((out / "shards" / ("results-" + o.shard.tag + ".csv")).string());
    ResultsFile part(parts.back());
    for (size_t k = 0; k < part.rows().size(); ++k) {
      EXPECT_EQ(part.rows()[k].key, p.runs[2 * k + size_t(i)].key(p)) << "only its own runs";
      seen.insert(part.rows()[k].key);
    }
  }
  EXPECT_EQ(seen.size(), 4u);
  EXPECT_FALSE(fs::exists(out / "results.csv")) << "shards leave the study's file to the merge";
  EXPECT_EQ(mergeStudyShards(p, out.string(), parts), 4u);
  ResultsFile merged((out / "results.csv").string());
  ASSERT_EQ(merged.rows().size(), 4u);
  for (size_t k = 0; k < 4; ++k) EXPECT_EQ(merged.rows()[k].key, p.runs[k].key(p));
  EXPECT_EQ(json::parse(readFileBytes(out / "results.json")).at("runs").size(), 4u);
  // A shard's file missing: a run is in no shard's results.
  EXPECT_THROW(mergeStudyShards(p, out.string(), {parts[0]}), InputError);
}

TEST_F(StudyRunner, StudyJobShardsMergeIntoTheRowsOfOneRunInPlanOrder) {
  const StudyPlan p = plan(kAxes);
  ASSERT_EQ(p.runs.size(), 4u);
  const fs::path out = dir_ / "sharded";
  auto shard = [&](const std::string& which) {
    StudyJobOptions o;
    o.study = (dir_ / "tiny.json").string();
    o.outDir = out.string();
    o.quiet = true;
    o.noCharts = true;
    o.shard = which;
    return runStudyJob(o);
  };
  ASSERT_EQ(shard("1/2"), 0);
  EXPECT_TRUE(fs::exists(out / "shards" / "done-1-of-2"));
  EXPECT_FALSE(fs::exists(out / "results.csv")) << "a shard writes only its own rows";
  EXPECT_NE(inputErrorOf([&] {
              mergeStudyFolder(out.string(), true, true);
            }).find("shards not finished: 0 of 2"),
            std::string::npos);
  ASSERT_EQ(shard("0/2"), 0);
  StudyJobOptions merge;
  merge.merge = out.string();
  merge.quiet = true;
  merge.noCharts = true;
  EXPECT_EQ(runStudyJob(merge), 0);
  EXPECT_EQ(json::parse(readFileBytes(out / "results.json")).at("runs").size(), 4u);
  const CsvTable csv = readCsv(out / "results.csv");
  ASSERT_TRUE(csv.wellFormed);
  ASSERT_EQ(csv.rows.size(), 4u);
  for (size_t k = 0; k < 4; ++k)
    EXPECT_EQ(csv.rows[k].at("key"), p.runs[k].key(p)) << "row " << k << ": plan order";
}

}  // namespace
}  // namespace relief::test
