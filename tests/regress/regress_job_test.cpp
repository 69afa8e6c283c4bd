// regress/regress_job, called directly: the run a local `relief regress` makes of its options
// (the references folder, the commands its messages name, its shard), the checks that fail
// before anything renders, the Slurm job a submission writes, and the shard bookkeeping of a
// split run: which shards must run again (missing, unreadable or stale verdicts) and the merge
// of their verdicts into one report.
#include "regress/regress_job.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <thread>

#include "core/error.h"
#include "regress/regress_helpers.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using namespace relief::regress;
using nlohmann::json;
namespace fs = std::filesystem;

void writeFileBytes(const fs::path& file, const std::string& bytes) {
  std::ofstream(file, std::ios::binary | std::ios::trunc) << bytes;
}

TEST(RegressJob, ALocalRunNamesItsCommandsAndTheDefaultReferences) {
  RegressJobOptions options;
  options.suite = "suites/nightly.json";
  options.outDir = "out dir";
  options.filter = "ball-*";
  options.jobs = 2;
  options.threads = 3;
  options.quiet = true;
  const RunOptions o = localRunOptions(options);
  EXPECT_EQ(o.suitePath, "suites/nightly.json");
  EXPECT_EQ(o.outDir, "out dir");
  EXPECT_FALSE(o.refsGiven);
  EXPECT_EQ(o.refsDir, defaultReferencesDir("suites/nightly.json"));
  EXPECT_EQ(o.refsDir, "suites/references");
  EXPECT_EQ(o.jobs, 2);
  EXPECT_EQ(o.threads, 3);
  EXPECT_TRUE(o.quiet);
  EXPECT_FALSE(o.update);
  EXPECT_EQ(o.updateCommand, "relief regress suites/nightly.json");
  EXPECT_EQ(o.command,
            "relief regress suites/nightly.json -o 'out dir' --filter 'ball-*' --jobs 2");
  EXPECT_FALSE(o.shard.active()) << "no --shard: the whole selection";

  options.refsDir = "my refs";
  options.jobs = 1;
  options.filter.clear();
  const RunOptions withRefs = localRunOptions(options);
  EXPECT_TRUE(withRefs.refsGiven);
  EXPECT_EQ(withRefs.refsDir, "my refs");
  EXPECT_EQ(withRefs.updateCommand, "relief regress suites/nightly.json --refs 'my refs'");
  EXPECT_EQ(withRefs.command, "relief regress suites/nightly.json -o 'out dir'");
}

TEST(RegressJob, AShardRunsEveryNthCaseAndMarksItselfDone) {
  TempDir dir("relief-regress-job");
  RegressJobOptions options;
  options.suite = "suite.json";
  options.outDir = dir.path().string();
  options.shard = "1/3";
  const RunOptions o = localRunOptions(options);
  ASSERT_TRUE(o.shard.active());
  EXPECT_EQ(o.shard.name, "1/3");
  EXPECT_EQ(o.shard.tag, "1-of-3");
  EXPECT_EQ(o.shard.build, buildIdentity());
  std::vector<size_t> owned;
  for (size_t i = 0; i < 8; ++i)
    if (o.shard.owns(i)) owned.push_back(i);
  EXPECT_EQ(owned, (std::vector<size_t>{1, 4, 7}));
  EXPECT_FALSE(fs::exists(dir / "shards" / "done-1-of-3"));
  o.shard.markDone();
  EXPECT_TRUE(fs::exists(dir / "shards" / "done-1-of-3"));
}

TEST(RegressJob, BadOptionsFailBeforeAnythingRenders) {
  RegressJobOptions options;
  options.suite = "does-not-matter.json";
  options.shard = "2/2";
  EXPECT_NE(inputErrorOf([&] { localRunOptions(options); }).find("--shard"), std::string::npos);
  options.shard = "0/2";
  options.update = true;
  EXPECT_EQ(inputErrorOf([&] { localRunOptions(options); }), "--shard does not apply to --update");

  RegressJobOptions bad;
  bad.jobs = 0;
  EXPECT_EQ(inputErrorOf([&] { runRegressJob(bad); }), "--jobs must be at least 1");
  bad.jobs = 1;
  bad.threads = -1;
  EXPECT_EQ(inputErrorOf([&] { runRegressJob(bad); }), "--threads must be >= 0");
  bad.threads = 0;
  EXPECT_EQ(inputErrorOf([&] { runRegressJob(bad); }), "a suite file is required (or --merge DIR)");
  bad.suite = "suite.json";
  bad.slurm.enabled = true;
  bad.update = true;
  EXPECT_EQ(inputErrorOf([&] { runRegressJob(bad); }), "--slurm does not apply to --update");
  bad.update = false;
  EXPECT_EQ(inputErrorOf([&] { runRegressJob(bad); }), "-o DIR is required");
  bad.outDir = "out";
  bad.slurm.shards = 0;
  EXPECT_EQ(inputErrorOf([&] { runRegressJob(bad); }), "--shards must be at least 1");
}

TEST(RegressJob, TheBuildIdentityIsThisExecutablesAndStable) {
  const std::string build = buildIdentity();
  EXPECT_EQ(build.rfind(std::string(RELIEF_VERSION) + "/", 0), 0u) << build;
  EXPECT_EQ(std::count(build.begin(), build.end(), '/'), 2) << build;
  EXPECT_EQ(buildIdentity(), build);
  const std::string size =
      build.substr(build.find('/') + 1, build.rfind('/') - build.find('/') - 1);
  EXPECT_EQ(size, std::to_string(fs::file_size(selfExecutable())));
}

TEST(RegressJob, TheSlurmJobRunsEachShardWithTheSameSettings) {
  RegressJobOptions options;
  options.suite = "suite.json";
  options.slurm.shards = 3;
  SlurmJob job = regressSlurmJob(options, "/shared/out");
  EXPECT_EQ(job.name, "relief-regress");
  EXPECT_EQ(job.dir, "/shared/out");
  EXPECT_EQ(job.count, 3);
  EXPECT_TRUE(job.indices.empty());
  const std::vector<std::string> plain = {selfExecutable(),
                                          "regress",
                                          fs::absolute("suite.json").string(),
                                          "-o",
                                          "/shared/out",
                                          "--shard",
                                          "{I}/3",
                                          "--threads",
                                          "{CPUS}",
                                          "--jobs",
                                          "1"};
  EXPECT_EQ(job.shardCommand, plain) << "one case at a time: every CPU Slurm gives the task";
  EXPECT_EQ(job.mergeCommand,
            (std::vector<std::string>{selfExecutable(), "regress", "--merge", "/shared/out"}));

  options.jobs = 2;
  options.quiet = true;
  options.refsDir = "refs";
  options.filter = "ball-*";
  job = regressSlurmJob(options, "/shared/out");
  std::vector<std::string> full = plain;
  full[8] = "0";  // with --jobs the threads per render are split, not every CPU each
  full[10] = "2";
  full.insert(full.end(),
              {"--quiet", "--refs", fs::absolute("refs").string(), "--filter", "ball-*"});
  EXPECT_EQ(job.shardCommand, full);
}

class RegressShards : public ::testing::Test {
 protected:
  void SetUp() override {
    writeSceneFile(dir_ / "suite.json", tinySuite());
    RegressJobOptions update = options();
    update.outDir = (dir_ / "update").string();
    update.update = true;
    ASSERT_EQ(runRegressJob(update), 0);
    suite_ = loadSuite(suitePath());
    selected_ = selectCases(suite_, "");
  }
  std::string suitePath() const { return (dir_ / "suite.json").string(); }
  std::string outDir() const { return (dir_ / "sharded").string(); }
  std::string refsDir() const { return (dir_ / "references").string(); }
  RegressJobOptions options(const std::string& shard = "") const {
    RegressJobOptions o;
    o.suite = suitePath();
    o.outDir = outDir();
    o.quiet = true;
    o.shard = shard;
    return o;
  }
  std::vector<int> toRun() const { return shardsToRun(outDir(), 2, selected_, refsDir()); }
  TempDir dir_{"relief-regress-shards"};
  Suite suite_;
  std::vector<const RegressionCase*> selected_;
};

TEST_F(RegressShards, OnlyMissingUnreadableOrStaleShardsRunAgain) {
  EXPECT_EQ(toRun(), (std::vector<int>{0, 1})) << "nothing ran yet";
  ASSERT_EQ(runRegressJob(options("0/2")), 0);
  EXPECT_EQ(toRun(), (std::vector<int>{1}));
  ASSERT_EQ(runRegressJob(options("1/2")), 0);
  EXPECT_EQ(toRun(), (std::vector<int>{}));

  // Unreadable verdicts: that shard runs again.
  const fs::path verdicts = fs::path(outDir()) / "shards" / "results-1-of-2.json";
  const std::string saved = readFileBytes(verdicts);
  writeFileBytes(verdicts, "{ not json");
  EXPECT_EQ(toRun(), (std::vector<int>{1}));
  writeFileBytes(verdicts, saved);
  EXPECT_EQ(toRun(), (std::vector<int>{}));

  // Another build made shard 0's verdicts.
  const fs::path zero = fs::path(outDir()) / "shards" / "results-0-of-2.json";
  json j = json::parse(readFileBytes(zero));
  j["build"] = "another-build";
  writeFileBytes(zero, j.dump());
  EXPECT_EQ(toRun(), (std::vector<int>{0}));
  EXPECT_NE(inputErrorOf([&] {
              mergeRegressShards(outDir());
            }).find("shards 0 of 2 were run with another build, scene or reference"),
            std::string::npos);
}

TEST_F(RegressShards, TheMergeReportsEveryShardsVerdictsAsOneRun) {
  EXPECT_NE(inputErrorOf([&] { mergeRegressShards(outDir()); }), "(no InputError)")
      << "no shards yet";
  ASSERT_EQ(runRegressJob(options("0/2")), 0);
  ASSERT_EQ(runRegressJob(options("1/2")), 0);
  EXPECT_EQ(mergeRegressShards(outDir()), 0);
  const json results = json::parse(readFileBytes(fs::path(outDir()) / "results.json"));
  ASSERT_EQ(results["results"].size(), 2u);
  EXPECT_EQ(results["results"][0]["name"], "ball-path") << "suite order, not shard order";
  EXPECT_EQ(results["results"][1]["name"], "ball-whitted");
  EXPECT_EQ(results["failed"], 0);
  EXPECT_TRUE(fs::exists(fs::path(outDir()) / "report.html"));

  // A new reference for a case makes the shard that judged it stale.
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  RegressJobOptions update = options();
  update.outDir = (dir_ / "update").string();
  update.update = true;
  update.filter = "ball-whitted";
  ASSERT_EQ(runRegressJob(update), 0);
  EXPECT_EQ(toRun(), (std::vector<int>{1}));
}

}  // namespace
}  // namespace relief::test
