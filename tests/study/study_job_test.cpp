// study/study_job, called directly: the shard a `--shard I/N` names, the checks that fail
// before anything renders, and the Slurm job a submission writes (study_runner_test renders a
// study through runStudyJob in two shards and merges them).
#include "study/study_job.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

TEST(StudyJob, AShardRunsEveryNthRunAndMarksItselfDone) {
  TempDir dir("relief-study-job");
  StudyJobOptions options;
  EXPECT_FALSE(studyShardOf(options).active()) << "no --shard: the whole study";
  options.outDir = dir.path().string();
  options.shard = "2/3";
  const StudyShard shard = studyShardOf(options);
  ASSERT_TRUE(shard.active());
  EXPECT_EQ(shard.name, "2/3");
  EXPECT_EQ(shard.tag, "2-of-3");
  std::vector<size_t> owned;
  for (size_t i = 0; i < 7; ++i)
    if (shard.owns(i)) owned.push_back(i);
  EXPECT_EQ(owned, (std::vector<size_t>{2, 5}));
  shard.markDone();
  EXPECT_TRUE(fs::exists(dir / "shards" / "done-2-of-3"));
  options.shard = "3/3";
  EXPECT_NE(inputErrorOf([&] { studyShardOf(options); }).find("--shard"), std::string::npos);
}

TEST(StudyJob, BadOptionsFailBeforeAnythingRenders) {
  StudyJobOptions options;
  options.threads = -1;
  EXPECT_EQ(inputErrorOf([&] { runStudyJob(options); }), "--threads must be >= 0");
  options.threads = 0;
  EXPECT_EQ(inputErrorOf([&] { runStudyJob(options); }),
            "a study file is required (or --merge DIR)");
  options.study = "study.json";
  EXPECT_EQ(inputErrorOf([&] { runStudyJob(options); }), "-o DIR is required");
  options.outDir = "out";
  options.slurm.enabled = true;
  options.slurm.shards = 0;
  EXPECT_EQ(inputErrorOf([&] { runStudyJob(options); }), "--shards must be at least 1");
  TempDir empty("relief-study-job");
  EXPECT_EQ(inputErrorOf([&] { mergeStudyFolder(empty.path().string(), true, true); }),
            empty.path().string() + ": not a study folder (no study.json)");
}

TEST(StudyJob, TheSlurmJobRunsEachShardQuietlyWithTheSameSettings) {
  StudyJobOptions options;
  options.slurm.shards = 4;
  SlurmJob job = studySlurmJob(options, "/shared/study.json", "/shared/out");
  EXPECT_EQ(job.name, "relief-study");
  EXPECT_EQ(job.dir, "/shared/out");
  EXPECT_EQ(job.count, 4);
  EXPECT_TRUE(job.indices.empty());
  const std::vector<std::string> plain = {
      selfExecutable(), "study",   "/shared/study.json", "-o",    "/shared/out", "--shard",
      "{I}/4",          "--quiet", "--threads",          "{CPUS}"};
  EXPECT_EQ(job.shardCommand, plain);
  EXPECT_EQ(job.mergeCommand,
            (std::vector<std::string>{selfExecutable(), "study", "--merge", "/shared/out"}));

  options.threads = 3;
  options.quick = true;
  options.noCharts = true;
  options.quiet = true;
  job = studySlurmJob(options, "/shared/study.json", "/shared/out");
  std::vector<std::string> full = plain;
  full.back() = "3";
  full.push_back("--quick");
  EXPECT_EQ(job.shardCommand, full);
  EXPECT_EQ(job.mergeCommand, (std::vector<std::string>{selfExecutable(), "study", "--merge",
                                                        "/shared/out", "--no-charts", "--quiet"}));
}

}  // namespace
}  // namespace relief::test
