// `relief regress SUITE.json -o DIR [--refs DIR] [--update] [--filter PATTERN] [--jobs N]`:
// nightly regression renders, judged statistically against stored references (regress/run.h:
// what a run writes and its exit status). `--shard I/N`, `--merge DIR` and `--slurm` split the
// cases across machines (cli/shards.h).
#include <algorithm>
#include <chrono>
#include <filesystem>

#include "cli/commands.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/json_checks.h"
#include "core/output_lock.h"
#include "regress/run.h"
#include "shard/shards.h"

namespace fs = std::filesystem;

namespace relief::cli {

namespace {

using namespace relief::regress;

struct RegressCommand {
  std::string suite, outDir, refsDir, filter;
  bool update = false, quiet = false;
  int jobs = 1, threads = 0;
  std::string shard;  // "I/N": only this shard's cases; verdicts into DIR/shards/
  std::string merge;  // DIR: the shards' verdicts as one report
  SlurmOptions slurm;
};

// The relief executable itself (size and modification time): verdicts of another build are
// stale too.
std::string buildIdentity() {
  std::error_code ec;
  const fs::path exe = selfExecutable();
  return std::string(RELIEF_VERSION) + "/" + std::to_string(fs::file_size(exe, ec)) + "/" +
         std::to_string(fs::last_write_time(exe, ec).time_since_epoch().count());
}

fs::path shardVerdictsFile(const std::string& dir, int i, int count) {
  return fs::path(dir) / "shards" / ("results-" + Shard{i, count}.tag() + ".json");
}

// Shards of DIR whose verdicts are missing or stale for the `selected` cases.
std::vector<int> shardsToRun(const std::string& dir, int count,
                             const std::vector<const RegressionCase*>& selected,
                             const std::string& refsDir) {
  std::vector<int> todo = missingShards(dir, count);
  const std::string build = buildIdentity();
  for (int i = 0; i < count; ++i) {
    if (std::find(todo.begin(), todo.end(), i) != todo.end()) continue;
    std::vector<const RegressionCase*> cases;
    for (size_t k = 0; k < selected.size(); ++k)
      if (Shard{i, count, true}.owns(k)) cases.push_back(selected[k]);
    bool fresh = false;
    try {
      const auto verdicts = parseJsonFileChecked(shardVerdictsFile(dir, i, count).string());
      fresh = shardVerdictsFresh(verdicts, build, cases, refsDir);
    } catch (const std::exception&) {
      // Unreadable verdicts: the shard runs again.
    }
    if (!fresh) todo.push_back(i);
  }
  std::sort(todo.begin(), todo.end());
  return todo;
}

int runLocally(const RegressCommand& cmd) {
  const Shard shard = cmd.shard.empty() ? Shard{} : parseShard(cmd.shard);
  if (shard.active() && cmd.update) throw InputError("--shard does not apply to --update");
  RunOptions o;
  o.suitePath = cmd.suite;
  o.outDir = cmd.outDir;
  o.refsGiven = !cmd.refsDir.empty();
  o.refsDir = o.refsGiven ? cmd.refsDir : defaultReferencesDir(cmd.suite);
  o.filter = cmd.filter;
  o.update = cmd.update;
  o.quiet = cmd.quiet;
  o.jobs = cmd.jobs;
  o.threads = cmd.threads;
  o.updateCommand = "relief regress " + shellQuote(cmd.suite) +
                    (o.refsGiven ? " --refs " + shellQuote(cmd.refsDir) : "");
  o.command = "relief regress " + shellQuote(cmd.suite) + " -o " + shellQuote(cmd.outDir) +
              (cmd.filter.empty() ? "" : " --filter " + shellQuote(cmd.filter)) +
              (cmd.jobs > 1 ? " --jobs " + std::to_string(cmd.jobs) : "");
  if (shard.active())
    o.shard = {cmd.shard, shard.tag(), [shard](size_t i) { return shard.owns(i); },
               [shard, dir = cmd.outDir] { markShardDone(dir, shard); }, buildIdentity()};
  return runSuite(o);
}

// `--merge DIR`: every shard's verdicts, in suite order, as the report, junit.xml and
// results.json one machine writes; exit 1 when any case failed, 2 when a reference was
// missing or unreadable, as a local run.
int mergeRegress(const RegressCommand& cmd) {
  const auto start = std::chrono::steady_clock::now();
  const std::string dir = cmd.merge;
  const int count = shardCountIn(dir, "relief regress");
  requireShardsDone(dir, count);
  const OutputLock lock((fs::path(dir) / ".relief.lock").string(), dir);
  std::vector<nlohmann::json> parts;
  for (int i = 0; i < count; ++i) {
    const fs::path file = shardVerdictsFile(dir, i, count);
    try {
      parts.push_back(parseJsonFileChecked(file.string()));
    } catch (const std::exception& e) {
      throw InputError(file.string() + ": unreadable shard results: " + e.what());
    }
  }
  const nlohmann::json& first = parts.front();
  const Suite suite = loadSuite(first.at("suite"));
  const std::vector<const RegressionCase*> selected = selectCases(suite, first.at("filter"));
  const std::vector<int> stale = shardsToRun(dir, count, selected, first.at("refs"));
  if (!stale.empty())
    throw InputError(dir + ": shards " + shardList(stale) + " of " + std::to_string(count) +
                     " were run with another build, scene or reference; run them again");
  const std::string command = "relief regress " + shellQuote(first.at("suite")) + " -o " +
                              shellQuote(dir) + " (" + std::to_string(count) + " shards, merged)";
  return reportMergedShards(parts, suite, selected, dir, command, start);
}

int submitRegress(const RegressCommand& cmd) {
  if (cmd.update) throw InputError("--slurm does not apply to --update");
  if (cmd.outDir.empty()) throw InputError("-o DIR is required");
  if (cmd.slurm.shards < 1) throw InputError("--shards must be at least 1");
  // Bad input fails here, not on a node.
  const Suite suite = loadSuite(cmd.suite);
  const std::vector<const RegressionCase*> selected = selectCases(suite, cmd.filter);
  for (const RegressionCase* c : selected) c->load(c->seed);
  const std::string dir = fs::absolute(cmd.outDir).lexically_normal().string();
  checkWritableFolder(dir);
  const int n = cmd.slurm.shards;
  checkNoOtherSplit(dir, n);
  const std::string refsDir = cmd.refsDir.empty() ? defaultReferencesDir(cmd.suite) : cmd.refsDir;
  SlurmJob job;
  job.name = "relief-regress";
  job.dir = dir;
  job.count = n;
  job.indices = shardsToRun(dir, n, selected, fs::absolute(refsDir).string());
  job.shardCommand = {
      selfExecutable(),
      "regress",
      fs::absolute(cmd.suite).string(),
      "-o",
      dir,
      "--shard",
      "{I}/" + std::to_string(n),
      "--threads",
      cmd.threads > 0 || cmd.jobs > 1 ? std::to_string(cmd.threads) : std::string("{CPUS}"),
      "--jobs",
      std::to_string(cmd.jobs)};
  if (cmd.quiet) job.shardCommand.push_back("--quiet");
  if (!cmd.refsDir.empty())
    job.shardCommand.insert(job.shardCommand.end(), {"--refs", fs::absolute(cmd.refsDir).string()});
  if (!cmd.filter.empty())
    job.shardCommand.insert(job.shardCommand.end(), {"--filter", cmd.filter});
  job.mergeCommand = {selfExecutable(), "regress", "--merge", dir};
  if (job.indices.empty()) {
    std::printf("relief: all %d shards are done; merging here\n", n);
    RegressCommand merge = cmd;
    merge.merge = dir;
    return mergeRegress(merge);
  }
  return submitToSlurm(job, cmd.slurm);
}

int regressCommand(const RegressCommand& cmd) {
  if (cmd.jobs < 1) throw InputError("--jobs must be at least 1");
  if (cmd.threads < 0) throw InputError("--threads must be >= 0");
  if (!cmd.merge.empty()) return mergeRegress(cmd);
  if (cmd.suite.empty()) throw InputError("a suite file is required (or --merge DIR)");
  if (cmd.slurm.enabled) return submitRegress(cmd);
  return runLocally(cmd);
}

}  // namespace

Command addRegress(CLI::App& app) {
  auto cmd = std::make_shared<RegressCommand>();
  CLI::App* sub = app.add_subcommand(
      "regress", "regression renders checked statistically against stored references");
  sub->add_option("suite", cmd->suite, "suite file (tests/regression/suite.json)");
  sub->add_option("--shard", cmd->shard, "I/N: only shard I of N (verdicts in DIR/shards/)");
  sub->add_option("--merge", cmd->merge, "DIR: merge its shards into one report");
  sub->add_flag("--slurm", cmd->slurm.enabled,
                "submit the shards as a Slurm job array plus a merge job");
  sub->add_option("--shards", cmd->slurm.shards, "--slurm: number of shards (default 4)");
  sub->add_option("--slurm-opts", cmd->slurm.extra, "--slurm: extra sbatch options");
  sub->add_flag("--wait", cmd->slurm.wait, "--slurm: block until merged; exit with its status");
  sub->add_option("-o,--output", cmd->outDir, "output folder: report.html, junit.xml, images");
  sub->add_option("--refs", cmd->refsDir,
                  "references folder (default: references/ next to the suite)");
  sub->add_flag("--update", cmd->update, "re-render the references of the selected cases");
  sub->add_option("--filter", cmd->filter, "cases to run: comma-separated shell patterns");
  sub->add_option("--jobs,-j", cmd->jobs, "cases rendered at the same time (default 1)");
  sub->add_option("--threads", cmd->threads, "threads per render (0 = all cores / jobs)");
  sub->add_flag("--quiet,-q", cmd->quiet, "print only failures and the summary");
  return [cmd] {
    cmd->slurm.quiet = cmd->quiet;
    return regressCommand(*cmd);
  };
}

}  // namespace relief::cli
