// `relief study STUDY.json -o DIR`: renders every run of a study (study/study_plan.h), scores
// each against the reference render of its scene variant, and charts speed against accuracy.
// What DIR holds: study/runner.h. `--shard I/N`, `--merge DIR` and `--slurm` split the runs
// across machines (cli/shards.h).
#include <filesystem>

#include "cli/commands.h"
#include "compare/metrics.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/output_lock.h"
#include "shard/shards.h"
#include "study/charts.h"
#include "study/runner.h"
#include "study/study_plan.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace relief::cli {

namespace {

struct StudyCommand {
  std::string study, outDir;
  bool quick = false, quiet = false, noCharts = false;
  int threads = 0;
  std::string shard;  // "I/N": only this shard's runs, into DIR/shards/
  std::string merge;  // DIR: combine its shards into results.csv, charts and index.html
  SlurmOptions slurm;
};

// The runs `--shard I/N` names (all of them without it), and its completion marker.
StudyShard shardOf(const StudyCommand& cmd) {
  if (cmd.shard.empty()) return {};
  const Shard shard = parseShard(cmd.shard);
  return {cmd.shard, shard.tag(), [shard](size_t i) { return shard.owns(i); },
          [shard, dir = cmd.outDir] { markShardDone(dir, shard); }};
}

int renderStudy(const StudyCommand& cmd) {
  StudyOptions options;
  options.shard = shardOf(cmd);  // a malformed --shard fails before the study is read
  options.outDir = cmd.outDir;
  options.threads = cmd.threads;
  options.quiet = cmd.quiet;
  options.charts = !cmd.noCharts;
  const StudyOutcome outcome = runStudy(loadStudy(cmd.study, cmd.quick), options);
  if (outcome.interrupted) return 130;
  return outcome.chartStatus == 0 ? 0 : 1;
}

// `--merge DIR`: the shards' rows, in the plan's order, as the one results.csv a single
// machine writes; then results.json, charts and index.html as usual.
int mergeStudy(const StudyCommand& cmd) {
  const fs::path dir = cmd.merge;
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
  if (!cmd.quiet)
    std::fprintf(stderr, "relief: merged %d shards: %zu runs in %s/results.csv\n", count, rows,
                 dir.c_str());
  if (cmd.noCharts) return 0;
  return runStudyCharts(dir.string(), cmd.quiet) == 0 ? 0 : 1;
}

// `--slurm`: a job array of the unfinished shards and a merge job after it.
int submitStudy(const StudyCommand& cmd) {
  if (cmd.slurm.shards < 1) throw InputError("--shards must be at least 1");
  // The shards load the study by its absolute path: so does the fingerprint written here.
  const std::string study = fs::absolute(cmd.study).lexically_normal().string();
  const StudyPlan plan = loadStudy(study, cmd.quick);  // bad input fails here, not on a node
  const std::string dir = fs::absolute(cmd.outDir).lexically_normal().string();
  checkWritableFolder(dir);
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "renders", ec);
  fs::create_directories(fs::path(dir) / "references", ec);
  checkOrWriteFingerprint(plan, dir);
  const int n = cmd.slurm.shards;
  checkNoOtherSplit(dir, n);
  SlurmJob job;
  job.name = "relief-study";
  job.dir = dir;
  job.count = n;
  job.indices = missingShards(dir, n);
  job.shardCommand = {selfExecutable(),
                      "study",
                      study,
                      "-o",
                      dir,
                      "--shard",
                      "{I}/" + std::to_string(n),
                      "--quiet",
                      "--threads",
                      cmd.threads > 0 ? std::to_string(cmd.threads) : std::string("{CPUS}")};
  if (cmd.quick) job.shardCommand.push_back("--quick");
  job.mergeCommand = {selfExecutable(), "study", "--merge", dir};
  if (cmd.noCharts) job.mergeCommand.push_back("--no-charts");
  if (cmd.quiet) job.mergeCommand.push_back("--quiet");
  if (job.indices.empty()) {
    std::printf("relief: all %d shards are done; merging here\n", n);
    StudyCommand merge = cmd;
    merge.merge = dir;
    return mergeStudy(merge);
  }
  return submitToSlurm(job, cmd.slurm);
}

int studyCommand(const StudyCommand& cmd) {
  if (cmd.threads < 0) throw InputError("--threads must be >= 0");
  if (!cmd.merge.empty()) return mergeStudy(cmd);
  if (cmd.study.empty()) throw InputError("a study file is required (or --merge DIR)");
  if (cmd.outDir.empty()) throw InputError("-o DIR is required");
  if (cmd.slurm.enabled) return submitStudy(cmd);
  return renderStudy(cmd);
}

}  // namespace

Command addStudy(CLI::App& app) {
  auto cmd = std::make_shared<StudyCommand>();
  CLI::App* sub = app.add_subcommand(
      "study", "sweep methods and scene parameters; chart speed against accuracy");
  sub->add_option("study", cmd->study, "study file (see scenes/studies/README.md)");
  sub->add_option("-o,--output", cmd->outDir, "output folder (resumes the runs it holds)");
  sub->add_option("--shard", cmd->shard,
                  "I/N: render only shard I of N (results in DIR/shards/; see --merge)");
  sub->add_option("--merge", cmd->merge,
                  "DIR: combine its shards into results.csv, charts and index.html");
  sub->add_flag("--slurm", cmd->slurm.enabled,
                "submit the shards as a Slurm job array plus a merge job");
  sub->add_option("--shards", cmd->slurm.shards, "--slurm: number of shards (default 4)");
  sub->add_option("--slurm-opts", cmd->slurm.extra,
                  "--slurm: extra sbatch options, e.g. \"--partition=gpu --time=2:00:00\"");
  sub->add_flag("--wait", cmd->slurm.wait, "--slurm: block until merged; exit with its status");
  sub->add_flag("--quick", cmd->quick, "the study's small variant (tests, a first look)");
  sub->add_option("--threads", cmd->threads, "worker threads (0 = all cores)");
  sub->add_flag("--no-charts", cmd->noCharts, "results only; no charts or index.html");
  sub->add_flag("--quiet,-q", cmd->quiet, "no progress");
  return [cmd] {
    cmd->slurm.quiet = cmd->quiet;
    return studyCommand(*cmd);
  };
}

}  // namespace relief::cli
