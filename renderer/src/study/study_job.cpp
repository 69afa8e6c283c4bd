// `relief study` (study/study_job.h): a study rendered here, submitted to Slurm in shards, or
// its shards merged.
#include "study/study_job.h"

#include <cstdio>
#include <filesystem>

#include "core/error.h"
#include "core/output_lock.h"
#include "scene/scene.h"
#include "study/charts.h"
#include "study/results_file.h"
#include "study/study_plan.h"
#include "study/viewers.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace relief {

namespace {

int renderStudy(const StudyJobOptions& o) {
  StudyOptions options;
  options.shard = studyShardOf(o);  // a malformed --shard fails before the study is read
  options.outDir = o.outDir;
  options.threads = o.threads;
  options.quiet = o.quiet;
  options.charts = !o.noCharts;
  const StudyOutcome outcome = runStudy(loadStudy(o.study, o.quick), options);
  if (outcome.interrupted) return 130;
  return outcome.chartStatus == 0 ? 0 : 1;
}

// `--slurm`: bad input fails here, not on a node; then a job array of the unfinished shards
// and a merge job after it, or, when every shard is done already, the merge here.
int submitStudy(const StudyJobOptions& options) {
  if (options.slurm.shards < 1) throw InputError("--shards must be at least 1");
  // The shards load the study by its absolute path: so does the fingerprint written here.
  const std::string study = fs::absolute(options.study).lexically_normal().string();
  const StudyPlan plan = loadStudy(study, options.quick);
  const std::string dir = fs::absolute(options.outDir).lexically_normal().string();
  checkWritableFolder(dir);
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "renders", ec);
  fs::create_directories(fs::path(dir) / "references", ec);
  checkOrWriteFingerprint(plan, dir);
  const int n = options.slurm.shards;
  checkNoOtherSplit(dir, n);
  SlurmJob job = studySlurmJob(options, study, dir);
  job.indices = missingShards(dir, n);
  if (job.indices.empty()) {
    std::printf("relief: all %d shards are done; merging here\n", n);
    return mergeStudyFolder(dir, options.quiet, options.noCharts);
  }
  return submitToSlurm(job, options.slurm);
}

}  // namespace

StudyShard studyShardOf(const StudyJobOptions& options) {
  if (options.shard.empty()) return {};
  const Shard shard = parseShard(options.shard);
  return {options.shard, shard.tag(), [shard](size_t i) { return shard.owns(i); },
          [shard, dir = options.outDir] { markShardDone(dir, shard); }};
}

SlurmJob studySlurmJob(const StudyJobOptions& options, const std::string& study,
                       const std::string& dir) {
  const int n = options.slurm.shards;
  SlurmJob job;
  job.name = "relief-study";
  job.dir = dir;
  job.count = n;
  job.shardCommand = {
      selfExecutable(),
      "study",
      study,
      "-o",
      dir,
      "--shard",
      "{I}/" + std::to_string(n),
      "--quiet",
      "--threads",
      options.threads > 0 ? std::to_string(options.threads) : std::string("{CPUS}")};
  if (options.quick) job.shardCommand.push_back("--quick");
  job.mergeCommand = {selfExecutable(), "study", "--merge", dir};
  if (options.noCharts) job.mergeCommand.push_back("--no-charts");
  if (options.quiet) job.mergeCommand.push_back("--quiet");
  return job;
}

int mergeStudyFolder(const std::string& folder, bool quiet, bool noCharts) {
  const fs::path dir = folder;
  const std::string fingerprintPath = (dir / "study.json").string();
  std::error_code ec;
  if (!fs::exists(fingerprintPath, ec))
    throw InputError(dir.string() + ": not a study folder (no study.json)");
  const OutputLock lock((dir / ".relief.lock").string(), dir.string());
  const json info = readSceneJson(fingerprintPath);
  const StudyPlan plan = loadStudy(info.value("study", ""), info.value("quick", false));
  checkOrWriteFingerprint(plan, dir.string());
  const int count = shardCountIn(dir.string(), "relief study");
  requireShardsDone(dir.string(), count);
  std::vector<std::string> parts;
  for (int i = 0; i < count; ++i)
    parts.push_back((dir / "shards" / ("results-" + Shard{i, count}.tag() + ".csv")).string());
  const size_t rows = mergeStudyShards(plan, dir.string(), parts);
  writeStudyViewers(plan, ResultsFile((dir / "results.csv").string()).rows(), dir.string(), quiet);
  if (!quiet)
    std::fprintf(stderr, "relief: merged %d shards: %zu runs in %s/results.csv\n", count, rows,
                 dir.c_str());
  if (noCharts) return 0;
  return runStudyCharts(dir.string(), quiet) == 0 ? 0 : 1;
}

int runStudyJob(const StudyJobOptions& options) {
  if (options.threads < 0) throw InputError("--threads must be >= 0");
  if (!options.merge.empty())
    return mergeStudyFolder(options.merge, options.quiet, options.noCharts);
  if (options.study.empty()) throw InputError("a study file is required (or --merge DIR)");
  if (options.outDir.empty()) throw InputError("-o DIR is required");
  if (options.slurm.enabled) return submitStudy(options);
  return renderStudy(options);
}

}  // namespace relief
